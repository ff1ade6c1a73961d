//! summary.json: the run in numbers. Every field is documented in scenes/README.md.

use pivot_sns::{JointLimits, TaskStatus};
use serde::Serialize;

use crate::assertions::{Assertion, Verdict, TASK_NAMES};
use crate::path_summary::PathKeeping;
use crate::rcm_watch::{OnRcmLost, RcmWatch, StopKind};
use crate::safety_summary::{episodes, rcm_lost_events, Insertion, RcmLostEvent};
use crate::trace::Trace;

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub scene_file: String,
    /// False when the run stopped early; `stopped` says why.
    pub completed: bool,
    pub stopped: Option<String>,
    /// Why it stopped, as a code: `interrupted`, `controller`, `non-finite`, `rcm-lost`,
    /// `observer`; `null` when it ran to the end.
    pub stop_kind: Option<StopKind>,
    /// `"velocity"` or `"acceleration"`.
    pub level: &'static str,
    pub duration_s: f64,
    pub period_s: f64,
    pub steps: usize,
    pub wall_s: f64,
    pub realtime_factor: f64,
    pub joints: Vec<String>,
    pub limits: Limits,
    pub violations: Violations,
    pub rcm: Rcm,
    pub insertion: Insertion,
    pub tip: Tip,
    pub scaling: Scaling,
    pub saturation: Saturation,
    pub solver_us: Timing,
    /// Periods with a commanded joint acceleration beyond its limit (by more than 1e-9).
    pub acceleration_beyond_amax: usize,
    /// Software e-stops (acceleration level): each braking episode, start and end (s).
    pub estop: Estop,
    /// Drop-and-recover cycles of a task scale (from ≥ 0.9 to ≤ 0.1 and back to ≥ 0.9
    /// within 0.2 s), summed over the tasks.
    pub scale_oscillations: usize,
    /// Periods the look-ahead held the robot (acceleration level; 0 when it is off).
    pub look_ahead_held_periods: usize,
    /// Physics plant only (null otherwise).
    pub trocar: Option<TrocarSummary>,
    pub tracking: Option<Tracking>,
    pub measured_violations: Option<MeasuredViolations>,
    /// Live tele-operation only (null otherwise): what arrived, the watchdog, and the
    /// wall-clock timing of the paced loop.
    pub teleop: Option<serde_json::Value>,
    pub assertions: Vec<Verdict>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Estop {
    pub periods: usize,
    pub events: Vec<EstopEvent>,
    /// The largest model RCM error (m) in any e-stop period.
    pub rcm_max_m: f64,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct EstopEvent {
    pub start_s: f64,
    /// The last braking period; `null` if the run ended braking.
    pub end_s: Option<f64>,
    /// How long the stop braked (s), to the end of its last period or of the run.
    pub duration_s: f64,
    /// The largest model RCM error (m) while it braked.
    pub rcm_max_m: f64,
}

/// E-stop episodes from the per-period flags, with the model RCM error of each period.
fn estop_events(flags: &[bool], t: &[f64], rcm_m: &[f64], period_s: f64) -> Vec<EstopEvent> {
    episodes(flags)
        .into_iter()
        .map(|(a, b)| {
            let last = b.unwrap_or(flags.len() - 1);
            EstopEvent {
                start_s: t[a],
                end_s: b.map(|b| t[b]),
                duration_s: (last + 1 - a) as f64 * period_s,
                rcm_max_m: rcm_m[a..=last].iter().fold(0.0, |m, &e| m.max(e)),
            }
        })
        .collect()
}

/// Drop-and-recover cycles of one scale series (see [`Summary::scale_oscillations`]).
fn oscillations(scale: impl Iterator<Item = f64>, t: &[f64], window_s: f64) -> usize {
    let (mut high_at, mut dropped_at, mut count) = (None::<f64>, None::<f64>, 0);
    for (s, &tk) in scale.zip(t) {
        if s >= 0.9 {
            if let Some(d) = dropped_at.take() {
                if tk - d <= window_s {
                    count += 1;
                }
            }
            high_at = Some(tk);
        } else if s <= 0.1 && dropped_at.is_none() {
            if let Some(h) = high_at {
                if tk - h <= window_s {
                    dropped_at = Some(tk);
                }
            }
        }
    }
    count
}

#[derive(Clone, Debug, Serialize)]
pub struct TrocarSummary {
    pub max_force_n: f64,
    pub max_force_at_s: f64,
    pub max_displacement_m: f64,
    pub max_displacement_at_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Tracking {
    pub max_joint_error_rad: f64,
    pub max_joint_error_at_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct MeasuredViolations {
    pub position: usize,
    pub velocity: usize,
    pub first_s: [Option<f64>; 2],
    /// The tolerances used: rad, and a fraction of each speed limit.
    pub position_tolerance_rad: f64,
    pub velocity_tolerance: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Limits {
    pub position_min: Vec<f64>,
    pub position_max: Vec<f64>,
    pub velocity_max: Vec<f64>,
    pub acceleration_max: Vec<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Violations {
    pub position: usize,
    pub velocity: usize,
    pub acceleration: usize,
    pub first_s: [Option<f64>; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct Rcm {
    pub model_max_m: f64,
    pub model_max_at_s: f64,
    pub model_rms_m: f64,
    /// Parry-measured offset of the shaft from the cannula's actual centre (physics plant).
    pub measured_max_m: Option<f64>,
    pub measured_max_at_s: Option<f64>,
    pub measured_rms_m: Option<f64>,
    /// The alarm in force: error threshold (m), settling time (s), the reaction.
    pub alarm_m: f64,
    pub settling_s: f64,
    pub on_lost: OnRcmLost,
    /// Episodes in which the RCM was lost (task not met, or error above the alarm after
    /// the settling time), and the periods they cover.
    pub lost: Vec<RcmLostEvent>,
    pub lost_periods: usize,
    /// The largest model error from the settling time on (m).
    pub after_settling_max_m: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Tip {
    pub deviation_max_rad: f64,
    pub deviation_max_at_s: f64,
    pub deviation_rms_rad: f64,
    pub commanded_path_m: f64,
    pub achieved_path_m: f64,
    /// Direction kept, off-direction episodes, frozen periods (see `path_summary`).
    #[serde(flatten)]
    pub path: PathKeeping,
}

#[derive(Clone, Debug, Serialize)]
pub struct Scaling {
    pub tasks: Vec<&'static str>,
    pub min_scale: Vec<f64>,
    pub min_scale_at_s: Vec<f64>,
    pub scaled_periods: Vec<usize>,
    pub infeasible_periods: Vec<usize>,
    pub conflict_periods: Vec<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Saturation {
    pub periods_with_saturation: usize,
    pub joints_saturated: Vec<usize>,
    /// Per joint, the number of periods it was saturated.
    pub periods_per_joint: Vec<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    pub median: f64,
    pub p99: f64,
    pub max: f64,
}

/// Where in the run something peaked: the value and its time.
fn peak(values: &[f64], times: &[f64]) -> (f64, f64) {
    values.iter().zip(times).fold(
        (0.0, 0.0),
        |(v, at), (&x, &t)| if x > v { (x, t) } else { (v, at) },
    )
}

fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|x| x * x).sum::<f64>() / values.len() as f64).sqrt()
}

/// The nearest-rank percentile of unsorted samples.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// The facts of a run before assertions are judged.
pub struct RunFacts<'a> {
    pub scene: &'a str,
    pub scene_file: &'a str,
    pub joints: Vec<String>,
    pub limits: &'a [JointLimits],
    pub period_s: f64,
    pub planned_steps: usize,
    pub wall_s: f64,
    pub stopped: Option<(StopKind, String)>,
    /// Physics plant tolerances for `measured_violations`.
    pub tolerances: Option<crate::trace::Tolerances>,
    pub level: &'static str,
    pub rcm_watch: RcmWatch,
    pub insertion: Option<pivot_control::InsertionRange>,
    /// The angle (deg) beyond which a moving period is off direction.
    pub off_direction_deg: f64,
}

impl Summary {
    pub fn new(facts: RunFacts, trace: &Trace, assertions: &[Assertion]) -> Summary {
        let n = trace.joints;
        let steps = trace.len();
        let duration_s = steps as f64 * facts.period_s;
        let (rcm_max, rcm_at) = peak(&trace.rcm_error_m, &trace.t_s);
        let (dev_max, dev_at) = peak(&trace.deviation_rad, &trace.t_s);
        let path = |tw: &[nalgebra::Vector6<f64>]| {
            tw.iter()
                .map(|v| v.fixed_rows::<3>(0).norm() * facts.period_s)
                .sum::<f64>()
        };
        let mut scaling = Scaling {
            tasks: TASK_NAMES.to_vec(),
            min_scale: vec![1.0; 2],
            min_scale_at_s: vec![0.0; 2],
            scaled_periods: vec![0; 2],
            infeasible_periods: vec![0; 2],
            conflict_periods: vec![0; 2],
        };
        for k in 0..steps {
            for task in 0..2 {
                let s = trace.scale[k][task];
                if s < scaling.min_scale[task] {
                    scaling.min_scale[task] = s;
                    scaling.min_scale_at_s[task] = trace.t_s[k];
                }
                match trace.status[k][task] {
                    TaskStatus::Scaled(_) => scaling.scaled_periods[task] += 1,
                    TaskStatus::Infeasible => {
                        scaling.scaled_periods[task] += 1;
                        scaling.infeasible_periods[task] += 1;
                    }
                    TaskStatus::Conflict => scaling.conflict_periods[task] += 1,
                    TaskStatus::Met => {}
                }
            }
        }
        let mut per_joint = vec![0; n];
        for mask in &trace.saturated {
            for (j, c) in per_joint.iter_mut().enumerate() {
                *c += ((mask >> j) & 1) as usize;
            }
        }
        let measured = trace.measured().then(|| {
            let series = |f: fn(&pivot_physics::PortMeasurement) -> f64| -> Vec<f64> {
                trace.port.iter().map(f).collect()
            };
            let offset = series(|p| p.lateral_offset_m);
            let force = series(|p| p.contact_force_n);
            let shift = series(|p| p.trocar_displacement_m);
            (
                peak(&offset, &trace.t_s),
                rms(&offset),
                peak(&force, &trace.t_s),
                peak(&shift, &trace.t_s),
            )
        });
        let estop = estop_events(&trace.estop, &trace.t_s, &trace.rcm_error_m, facts.period_s);
        let estop_rcm_max = estop.iter().fold(0.0f64, |m, e| m.max(e.rcm_max_m));
        let mut times = trace.solve_us.clone();
        times.sort_unstable_by(f64::total_cmp);
        let v = &trace.violations;
        let mut summary = Summary {
            scene: facts.scene.to_string(),
            scene_file: facts.scene_file.to_string(),
            completed: facts.stopped.is_none() && steps == facts.planned_steps,
            stop_kind: facts.stopped.as_ref().map(|s| s.0),
            stopped: facts.stopped.map(|s| s.1),
            level: facts.level,
            duration_s,
            period_s: facts.period_s,
            steps,
            wall_s: facts.wall_s,
            realtime_factor: if facts.wall_s > 0.0 {
                duration_s / facts.wall_s
            } else {
                0.0
            },
            joints: facts.joints,
            limits: Limits {
                position_min: facts.limits.iter().map(|l| l.position_min).collect(),
                position_max: facts.limits.iter().map(|l| l.position_max).collect(),
                velocity_max: facts.limits.iter().map(|l| l.velocity_max).collect(),
                acceleration_max: facts.limits.iter().map(|l| l.acceleration_max).collect(),
            },
            violations: Violations {
                position: v[0].periods,
                velocity: v[1].periods,
                acceleration: v[2].periods,
                first_s: [v[0].first_s, v[1].first_s, v[2].first_s],
            },
            rcm: Rcm {
                model_max_m: rcm_max,
                model_max_at_s: rcm_at,
                model_rms_m: rms(&trace.rcm_error_m),
                measured_max_m: measured.map(|m| m.0 .0),
                measured_max_at_s: measured.map(|m| m.0 .1),
                measured_rms_m: measured.map(|m| m.1),
                alarm_m: facts.rcm_watch.alarm_m,
                settling_s: facts.rcm_watch.settling_s,
                on_lost: facts.rcm_watch.on_lost,
                lost: rcm_lost_events(trace),
                lost_periods: trace.rcm_lost.iter().filter(|&&l| l).count(),
                after_settling_max_m: trace
                    .t_s
                    .iter()
                    .zip(&trace.rcm_error_m)
                    .filter(|(&t, _)| t >= facts.rcm_watch.settling_s)
                    .fold(0.0, |m, (_, &e)| m.max(e)),
            },
            insertion: Insertion::new(trace, facts.insertion),
            tip: Tip {
                deviation_max_rad: dev_max,
                deviation_max_at_s: dev_at,
                deviation_rms_rad: rms(&trace.deviation_rad),
                commanded_path_m: path(&trace.twist_cmd),
                achieved_path_m: path(&trace.twist_ach),
                path: PathKeeping::new(
                    &trace.twist_cmd,
                    &trace.twist_ach,
                    &trace.t_s,
                    facts.period_s,
                    facts.off_direction_deg,
                ),
            },
            scaling,
            saturation: Saturation {
                periods_with_saturation: trace.saturated.iter().filter(|&&m| m != 0).count(),
                joints_saturated: (0..n).filter(|&j| per_joint[j] > 0).collect(),
                periods_per_joint: per_joint,
            },
            solver_us: Timing {
                median: percentile(&times, 50.0),
                p99: percentile(&times, 99.0),
                max: times.last().copied().unwrap_or(0.0),
            },
            acceleration_beyond_amax: v[2].periods,
            estop: Estop {
                periods: trace.estop.iter().filter(|&&e| e).count(),
                events: estop,
                rcm_max_m: estop_rcm_max,
            },
            scale_oscillations: (0..2)
                .map(|task| oscillations(trace.scale.iter().map(|s| s[task]), &trace.t_s, 0.2))
                .sum(),
            look_ahead_held_periods: trace.held.iter().filter(|&&h| h).count(),
            trocar: measured.map(|m| TrocarSummary {
                max_force_n: m.2 .0,
                max_force_at_s: m.2 .1,
                max_displacement_m: m.3 .0,
                max_displacement_at_s: m.3 .1,
            }),
            tracking: measured.map(|_| Tracking {
                max_joint_error_rad: trace.tracking_error_rad.0,
                max_joint_error_at_s: trace.tracking_error_rad.1,
            }),
            measured_violations: match (measured, facts.tolerances) {
                (Some(_), Some(tol)) => Some(MeasuredViolations {
                    position: trace.measured_violations[0].periods,
                    velocity: trace.measured_violations[1].periods,
                    first_s: [
                        trace.measured_violations[0].first_s,
                        trace.measured_violations[1].first_s,
                    ],
                    position_tolerance_rad: tol.position_rad,
                    velocity_tolerance: tol.velocity,
                }),
                _ => None,
            },
            teleop: None,
            assertions: Vec::new(),
        };
        summary.assertions = assertions
            .iter()
            .map(|a| a.judge(summary.reading(a.metric), trace.measured()))
            .collect();
        summary
    }

    pub fn passed(&self) -> bool {
        self.completed && self.assertions.iter().all(|a| a.passed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estop_episodes_and_scale_oscillations() {
        let t: Vec<f64> = (0..8).map(|k| k as f64 * 0.01).collect();
        let flags = [false, true, true, false, false, true, false, true];
        let rcm = [0.0, 1e-3, 3e-3, 0.0, 0.0, 2e-3, 0.0, 5e-4];
        let ev = estop_events(&flags, &t, &rcm, 0.01);
        assert_eq!(ev.len(), 3);
        assert_eq!((ev[0].start_s, ev[0].end_s), (0.01, Some(0.02)));
        assert_eq!((ev[1].start_s, ev[1].end_s), (0.05, Some(0.05)));
        assert_eq!(ev[2].end_s, None);
        assert_eq!(ev[0].rcm_max_m, 3e-3);
        assert_eq!(ev[1].rcm_max_m, 2e-3);
        assert_eq!((ev[0].duration_s, ev[2].duration_s), (0.02, 0.01));
        let scale = [1.0, 0.05, 1.0, 0.5, 0.0, 0.95, 1.0, 0.0];
        assert_eq!(oscillations(scale.into_iter(), &t, 0.2), 2);
        assert_eq!(oscillations(scale.into_iter(), &t, 0.005), 0);
    }

    #[test]
    fn percentiles_by_nearest_rank() {
        let s: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&s, 50.0), 50.0);
        assert_eq!(percentile(&s, 99.0), 99.0);
        assert_eq!(percentile(&s, 100.0), 100.0);
        assert_eq!(percentile(&[3.0], 99.0), 3.0);
        assert_eq!(rms(&[3.0, 4.0]), (12.5f64).sqrt());
        assert_eq!(peak(&[1.0, 3.0, 2.0], &[0.0, 0.1, 0.2]), (3.0, 0.1));
    }
}
