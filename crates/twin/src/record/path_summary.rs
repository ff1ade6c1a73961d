//! Does the tip keep to the commanded direction? The path-keeping part of summary.json
//! (docs/STOPPING.md, "What is measured"), from the commanded and achieved tip linear
//! velocities of each period (base frame, m/s).

use nalgebra::{Vector3, Vector6};
use serde::Serialize;

/// The tip moves when its achieved linear speed exceeds this (m/s).
pub const MOVING_SPEED_M_S: f64 = 1e-3;
/// A command slower than this (m/s) is a zero command: any motion is off direction.
pub const ZERO_COMMAND_M_S: f64 = 1e-9;
/// Frozen: more than [`MOVING_SPEED_M_S`] commanded and less than this share of it achieved
/// along the command.
pub const FROZEN_SHARE: f64 = 0.1;
/// The default angle (deg) beyond which a moving period is off direction.
pub const DEFAULT_OFF_DIRECTION_DEG: f64 = 10.0;

/// How well the tip kept to the commanded direction over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PathKeeping {
    /// The threshold angle (deg) used.
    pub off_direction_deg: f64,
    /// Periods in which the tip moved (|v_ach| > 1 mm/s).
    pub moving_periods: usize,
    /// Moving periods more than `off_direction_deg` from the command (a zero command
    /// counts as 180°).
    pub off_direction_periods: usize,
    /// The largest sideways drift (m) of one run of consecutive off-direction periods:
    /// T Σ (|v_ach ⊥ v_cmd| + max(0, −v_ach · v̂_cmd)).
    pub max_off_path_m: f64,
    /// When that episode began (s).
    pub max_off_path_at_s: Option<f64>,
    /// Periods with more than 1 mm/s commanded and less than 10 % of it achieved.
    pub frozen_periods: usize,
    /// The open episode: its drift so far (m) and when it began (s).
    #[serde(skip)]
    drift_m: f64,
    #[serde(skip)]
    began_s: Option<f64>,
}

/// The linear part of a twist.
fn linear(tw: &Vector6<f64>) -> Vector3<f64> {
    tw.fixed_rows::<3>(0).into_owned()
}

/// One period judged: (moving, off direction, sideways speed (m/s), frozen).
pub fn judge_period(
    commanded: &Vector6<f64>,
    achieved: &Vector6<f64>,
    cos_threshold: f64,
) -> (bool, bool, f64, bool) {
    let (v_cmd, v_ach) = (linear(commanded), linear(achieved));
    let (cmd_speed, ach_speed) = (v_cmd.norm(), v_ach.norm());
    let moving = ach_speed > MOVING_SPEED_M_S;
    let (along, sideways) = if cmd_speed > ZERO_COMMAND_M_S {
        let along = v_ach.dot(&v_cmd) / cmd_speed;
        let perp = (v_ach - v_cmd * (along / cmd_speed)).norm();
        (along, perp + (-along).max(0.0))
    } else {
        (0.0, ach_speed)
    };
    let off = moving && (cmd_speed <= ZERO_COMMAND_M_S || along < cos_threshold * ach_speed);
    let frozen = cmd_speed > MOVING_SPEED_M_S && along < FROZEN_SHARE * cmd_speed;
    (moving, off, sideways, frozen)
}

impl PathKeeping {
    /// Nothing judged yet, with the threshold angle (deg).
    pub fn start(off_direction_deg: f64) -> Self {
        Self {
            off_direction_deg,
            ..Default::default()
        }
    }

    /// Judges every period of a run with period `period_s` (s).
    pub fn new(
        commanded: &[Vector6<f64>],
        achieved: &[Vector6<f64>],
        t_s: &[f64],
        period_s: f64,
        off_direction_deg: f64,
    ) -> Self {
        let cos_threshold = off_direction_deg.to_radians().cos();
        let mut out = Self::start(off_direction_deg);
        for ((c, a), &t) in commanded.iter().zip(achieved).zip(t_s) {
            out.add(c, a, t, period_s, cos_threshold);
        }
        out
    }

    /// Judges the period starting at `t_s` (s), after those before it.
    pub fn add(
        &mut self,
        commanded: &Vector6<f64>,
        achieved: &Vector6<f64>,
        t_s: f64,
        period_s: f64,
        cos_threshold: f64,
    ) {
        let (moving, off, sideways, frozen) = judge_period(commanded, achieved, cos_threshold);
        self.moving_periods += usize::from(moving);
        self.frozen_periods += usize::from(frozen);
        if off {
            self.off_direction_periods += 1;
            let start = *self.began_s.get_or_insert(t_s);
            self.drift_m += sideways * period_s;
            if self.drift_m > self.max_off_path_m {
                self.max_off_path_m = self.drift_m;
                self.max_off_path_at_s = Some(start);
            }
        } else {
            self.drift_m = 0.0;
            self.began_s = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tw(x: f64, y: f64) -> Vector6<f64> {
        Vector6::new(x, y, 0.0, 0.0, 0.0, 0.0)
    }

    #[test]
    fn angles_episodes_and_frozen_periods() {
        let t = 1e-3;
        let cmd = vec![tw(0.01, 0.0); 6];
        // On direction; 20° off (an episode of two); on; stopped (frozen); backwards.
        let (c20, s20) = (20f64.to_radians().cos(), 20f64.to_radians().sin());
        let ach = vec![
            tw(0.01, 0.0),
            tw(0.01 * c20, 0.01 * s20),
            tw(0.01 * c20, -0.01 * s20),
            tw(0.009, 0.0),
            tw(0.0, 0.0),
            tw(-0.005, 0.0),
        ];
        let times: Vec<f64> = (0..6).map(|k| k as f64 * t).collect();
        let p = PathKeeping::new(&cmd, &ach, &times, t, 10.0);
        assert_eq!(p.moving_periods, 5);
        assert_eq!(p.off_direction_periods, 3);
        // Two sideways periods of 0.01 sin 20° each; the backward period alone is 5 µm.
        let expected = 2.0 * 0.01 * s20 * t;
        assert!((p.max_off_path_m - expected).abs() < 1e-15, "{p:?}");
        assert_eq!(p.max_off_path_at_s, Some(t));
        assert_eq!(p.frozen_periods, 2);
        // A zero command: any motion is off direction and all of it sideways.
        let (m, off, side, frozen) = judge_period(&tw(0.0, 0.0), &tw(0.0, 0.002), 0.9);
        assert!(m && off && !frozen);
        assert!((side - 0.002).abs() < 1e-15);
        // A wider threshold lets the 20° periods pass.
        let wide = PathKeeping::new(&cmd, &ach, &times, t, 25.0);
        assert_eq!(wide.off_direction_periods, 1);
    }
}
