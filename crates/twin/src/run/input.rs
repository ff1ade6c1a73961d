//! The surgeon's input: a commanded tip twist `[v; ω]` (base frame) every period, from an
//! analytic path or a recorded CSV. As in the paper, a path is only used to make a
//! velocity: the twist is its time derivative, and the controller tracks the twist, not
//! the path.

use std::f64::consts::TAU;

use nalgebra::{Rotation3, Vector3, Vector6};

/// Analytic path shapes, all starting at the tip's initial position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// p(θ) = r((cos θ − 1) u + sin θ w).
    Circle,
    /// Lemniscate of Gerono through the start: p(θ) = r(sin θ u + ½ sin 2θ w).
    FigureEight,
    /// Circle advancing `pitch_m` along the normal per lap.
    Helix { pitch_m: f64 },
}

/// A path traversed with a smooth start and stop.
#[derive(Clone, Debug, PartialEq)]
pub struct PathMotion {
    pub shape: Shape,
    pub radius_m: f64,
    /// One lap at full speed (s).
    pub lap_s: f64,
    /// Unit vectors: the path plane (u, w) and its normal n = u × w.
    pub u: Vector3<f64>,
    pub w: Vector3<f64>,
    pub normal: Vector3<f64>,
    pub timing: Timing,
    pub angular_rad_s: Vector3<f64>,
}

/// When the motion runs: from `start_s` for `duration_s`, with smoothstep speed ramps of
/// `ramp_s` at both ends (2 ramp_s ≤ duration_s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    pub start_s: f64,
    pub duration_s: f64,
    pub ramp_s: f64,
}

impl Timing {
    /// Speed factor g(t) ∈ [0, 1] and path time τ(t) = ∫ g.
    pub fn warp(&self, t: f64) -> (f64, f64) {
        let s = t - self.start_s;
        let (d, r) = (self.duration_s, self.ramp_s);
        if s <= 0.0 {
            return (0.0, 0.0);
        }
        let full = d - r; // τ at the end
        if s >= d {
            return (0.0, full);
        }
        // F(x) = ∫₀ˣ (3y² − 2y³) dy = x³ − x⁴/2
        let smooth = |x: f64| x * x * (3.0 - 2.0 * x);
        let integral = |x: f64| x * x * x * (1.0 - 0.5 * x);
        if r > 0.0 && s < r {
            let x = s / r;
            (smooth(x), r * integral(x))
        } else if r > 0.0 && s > d - r {
            let x = (d - s) / r;
            (smooth(x), full - r * integral(x))
        } else {
            (1.0, s - 0.5 * r)
        }
    }
}

impl PathMotion {
    /// Tip position relative to the start (m) at path time τ (s).
    pub fn position(&self, tau: f64) -> Vector3<f64> {
        let th = TAU * tau / self.lap_s;
        let r = self.radius_m;
        match self.shape {
            Shape::Circle => (self.u * (th.cos() - 1.0) + self.w * th.sin()) * r,
            Shape::FigureEight => (self.u * th.sin() + self.w * (0.5 * (2.0 * th).sin())) * r,
            Shape::Helix { pitch_m } => {
                (self.u * (th.cos() - 1.0) + self.w * th.sin()) * r
                    + self.normal * (pitch_m * th / TAU)
            }
        }
    }

    /// The commanded twist at time t: d/dt position(τ(t)), and the angular rate.
    pub fn twist(&self, t: f64) -> Vector6<f64> {
        let (g, tau) = self.timing.warp(t);
        let rate = TAU / self.lap_s; // dθ/dτ
        let th = rate * tau;
        let r = self.radius_m;
        let dp_dth = match self.shape {
            Shape::Circle => (self.u * -th.sin() + self.w * th.cos()) * r,
            Shape::FigureEight => (self.u * th.cos() + self.w * (2.0 * th).cos()) * r,
            Shape::Helix { pitch_m } => {
                (self.u * -th.sin() + self.w * th.cos()) * r + self.normal * (pitch_m / TAU)
            }
        };
        let v = dp_dth * (rate * g);
        let w = self.angular_rad_s * g;
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }
}

/// Timestamped twists, interpolated linearly between samples; zero before the first
/// sample and after the last (no console input), played back through [`Playback`].
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTwists {
    pub times_s: Vec<f64>,
    pub twists: Vec<Vector6<f64>>,
    pub playback: Playback,
}

/// How a recording is replayed, so that one recorded hand motion yields many: from
/// `offset_s` into the recording, `speed` times as fast (the same path in less time, so
/// every velocity is `speed` times larger), with the path `scale` times as large (linear
/// velocity only: a turn of the wrist does not grow with the hand's sweep) and turned by
/// `turn` (both velocities, base frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    /// Recording time at run time 0 (s).
    pub offset_s: f64,
    /// Recording seconds per run second.
    pub speed: f64,
    /// Path size factor.
    pub scale: f64,
    /// Recorded frame → base frame.
    pub turn: Rotation3<f64>,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            offset_s: 0.0,
            speed: 1.0,
            scale: 1.0,
            turn: Rotation3::identity(),
        }
    }
}

impl Playback {
    /// The recording time at run time t (s).
    fn recording_time(&self, t: f64) -> f64 {
        self.offset_s + self.speed * t
    }

    /// The run's twist from the recorded one (the recorded one itself, bit for bit, when
    /// the playback is plain).
    fn apply(&self, recorded: &Vector6<f64>) -> Vector6<f64> {
        if *self == Self::default() {
            return *recorded;
        }
        let v = self.turn * recorded.fixed_rows::<3>(0) * (self.speed * self.scale);
        let w = self.turn * recorded.fixed_rows::<3>(3) * self.speed;
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }
}

pub const CSV_COLUMNS: [&str; 7] = ["t_s", "vx", "vy", "vz", "wx", "wy", "wz"];

impl RecordedTwists {
    /// Samples (time-increasing, checked by the reader, `scene/twist_csv.rs`) played back
    /// as recorded.
    pub fn new(times_s: Vec<f64>, twists: Vec<Vector6<f64>>) -> Self {
        Self {
            times_s,
            twists,
            playback: Playback::default(),
        }
    }
}

/// Any input source, evaluated with a monotone cursor (no search, no allocation).
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    Path(PathMotion),
    Recorded(RecordedTwists),
}

/// Per-run reading state of an [`Input`].
#[derive(Clone, Debug, Default)]
pub struct InputCursor {
    next: usize,
}

impl Input {
    /// The twist commanded at time t (s); calls must come with non-decreasing t.
    pub fn twist(&self, t: f64, cursor: &mut InputCursor) -> Vector6<f64> {
        match self {
            Input::Path(p) => p.twist(t),
            Input::Recorded(r) => {
                let times = &r.times_s;
                let t = r.playback.recording_time(t);
                while cursor.next < times.len() && times[cursor.next] <= t {
                    cursor.next += 1;
                }
                let recorded = match cursor.next {
                    0 => Vector6::zeros(),
                    k if k == times.len() => {
                        if t == times[k - 1] {
                            r.twists[k - 1]
                        } else {
                            Vector6::zeros()
                        }
                    }
                    k => {
                        let a = (t - times[k - 1]) / (times[k] - times[k - 1]);
                        r.twists[k - 1] * (1.0 - a) + r.twists[k] * a
                    }
                };
                r.playback.apply(&recorded)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(shape: Shape) -> PathMotion {
        PathMotion {
            shape,
            radius_m: 0.02,
            lap_s: 3.0,
            u: Vector3::x(),
            w: Vector3::y(),
            normal: Vector3::z(),
            timing: Timing {
                start_s: 0.5,
                duration_s: 6.0,
                ramp_s: 1.0,
            },
            angular_rad_s: Vector3::new(0.0, 0.0, 0.1),
        }
    }

    /// The twist is the derivative of the path (central differences of position(τ(t))).
    #[test]
    fn twist_is_the_time_derivative_of_the_path() {
        for shape in [
            Shape::Circle,
            Shape::FigureEight,
            Shape::Helix { pitch_m: 0.01 },
        ] {
            let m = motion(shape);
            let h = 1e-6;
            for k in 0..800 {
                let t = k as f64 * 0.01;
                let p = |t: f64| m.position(m.timing.warp(t).1);
                let fd = (p(t + h) - p(t - h)) / (2.0 * h);
                let v = m.twist(t).fixed_rows::<3>(0).into_owned();
                assert!((fd - v).amax() < 1e-8, "{shape:?} t={t}: {fd} vs {v}");
            }
        }
    }

    #[test]
    fn warp_starts_and_ends_at_rest_and_is_continuous() {
        let timing = motion(Shape::Circle).timing;
        assert_eq!(timing.warp(0.5), (0.0, 0.0));
        assert_eq!(timing.warp(6.5).0, 0.0);
        assert!((timing.warp(7.0).1 - 5.0).abs() < 1e-12);
        let mut prev = timing.warp(0.0).1;
        for k in 1..=8000 {
            let (g, tau) = timing.warp(k as f64 * 1e-3);
            assert!((0.0..=1.0).contains(&g));
            assert!(tau >= prev && tau - prev <= 1e-3 + 1e-15);
            prev = tau;
        }
    }

    #[test]
    fn circle_closes_after_a_lap() {
        let m = motion(Shape::Circle);
        assert!(m.position(0.0).norm() < 1e-15);
        assert!(m.position(3.0).norm() < 1e-15);
        assert!((m.position(1.5).norm() - 0.04).abs() < 1e-15);
    }

    /// A played-back recording moves the tip along the recorded path from the offset,
    /// scaled and turned, in 1/speed of the time: the displacement over a run time T equals
    /// scale · turn · (the recorded displacement over [offset, offset + speed T]).
    #[test]
    fn playback_replays_the_recorded_path_scaled_turned_and_faster() {
        let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.01).collect();
        let twists = times
            .iter()
            .map(|&t| {
                Vector6::new(
                    (3.0 * t).sin(),
                    (1.7 * t).cos(),
                    0.2 * t,
                    0.0,
                    0.0,
                    (2.0 * t).cos(),
                )
            })
            .collect();
        let recording = RecordedTwists::new(times, twists);
        let plain = Input::Recorded(recording.clone());
        let mut played = recording;
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.7);
        played.playback = Playback {
            offset_s: 0.55,
            speed: 1.6,
            scale: 0.8,
            turn,
        };
        let played = Input::Recorded(played);
        // Midpoint sums on a fine grid, each over its own time span.
        let displacement = |input: &Input, from: f64, to: f64| {
            let (mut c, steps) = (InputCursor::default(), 200_000);
            let h = (to - from) / steps as f64;
            (0..steps).fold(Vector6::zeros(), |acc, k| {
                acc + input.twist(from + (k as f64 + 0.5) * h, &mut c) * h
            })
        };
        let run_s = 1.5;
        let got = displacement(&played, 0.0, run_s);
        let rec = displacement(&plain, 0.55, 0.55 + 1.6 * run_s);
        let v = turn * rec.fixed_rows::<3>(0) * 0.8;
        let w = turn * rec.fixed_rows::<3>(3);
        assert!((got.fixed_rows::<3>(0) - v).amax() < 1e-6, "{got} vs {v}");
        assert!((got.fixed_rows::<3>(3) - w).amax() < 1e-6, "{got} vs {w}");
        // Past the recording's end the console is still.
        assert_eq!(
            played.twist(3.0, &mut InputCursor::default()),
            Vector6::zeros()
        );
    }

    #[test]
    fn recorded_twists_interpolate_between_samples() {
        let input = Input::Recorded(RecordedTwists::new(
            vec![0.1, 0.2],
            vec![
                Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
                Vector6::new(2.0, 0.0, 0.0, 0.0, 0.0, -4.0),
            ],
        ));
        let mut c = InputCursor::default();
        let got: Vec<(f64, f64)> = [0.0, 0.1, 0.125, 0.15, 0.2, 0.2001, 5.0]
            .iter()
            .map(|&t| {
                let v = input.twist(t, &mut c);
                (v[0], v[5])
            })
            .collect();
        let want = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.25, -1.0),
            (1.5, -2.0),
            (2.0, -4.0),
            (0.0, 0.0),
            (0.0, 0.0),
        ];
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g.0 - w.0).abs() < 1e-12 && (g.1 - w.1).abs() < 1e-12,
                "{got:?}"
            );
        }
    }
}
