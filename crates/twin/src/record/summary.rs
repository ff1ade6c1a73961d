//! summary.json: the run in numbers. Every field is documented in scenes/README.md.

use serde::Serialize;

use crate::record::path_summary::PathKeeping;
use crate::record::safety_summary::{rcm_lost_events, Insertion, RcmLostEvent};
use crate::record::tally::Spread;
use crate::record::trace::{Trace, TASK_NAMES};
use crate::run::rcm_watch::{OnRcmLost, RcmWatch, StopKind};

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
    /// Controller step wall times (µs): median, p99 (each to 1 %, see `tally::Histogram`),
    /// max.
    pub solver_us: Spread,
    /// Periods with a commanded joint acceleration beyond its limit (by more than 1e-9).
    pub acceleration_beyond_amax: usize,
    /// Software e-stops (acceleration level): each braking episode, start and end (s).
    pub estop: Estop,
    /// Drop-and-recover cycles of a task scale (`tally::Oscillations`: from ≥ 0.9 to ≤ 0.1 and back to ≥ 0.9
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
    /// What the scene's load adjusted on its own (a default fitted to a value the scene
    /// set), and what the run showed that the scene did not (`pinned_note`).
    pub notes: Vec<String>,
}

/// One assertion's verdict on a summary (`assertions.rs` judges).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    pub name: String,
    /// `"<= 2e-5"`, `">= 0.5"` or both joined by `" and "`.
    pub bound: String,
    pub value: f64,
    /// When the value was reached (s), if it belongs to one period.
    pub at_s: Option<f64>,
    pub passed: bool,
    /// How far beyond the bound (0 when passed).
    pub excess: f64,
    /// Not judged: the metric is measured on the physics plant and this run used the ideal
    /// one (e.g. `--set plant="ideal"`).
    pub skipped: bool,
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
    /// The plant's largest true joint speed as a share of its limit (above 1: the servo
    /// overshot the commanded speed limit), when, and the joint's index.
    pub max_speed_share: f64,
    pub max_speed_share_at_s: f64,
    pub max_speed_share_joint: usize,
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
    /// The start's model error (m) and when the watch's threshold has come down to the
    /// alarm (s; see `RcmWatch::threshold_m`).
    pub initial_error_m: f64,
    pub converged_by_s: f64,
    /// Episodes in which the RCM was lost (the error above the watch's threshold, or
    /// predicted to pass it within a stop), and the periods they cover.
    pub lost: Vec<RcmLostEvent>,
    pub lost_periods: usize,
    /// Periods whose RCM task was short without being a loss, and the largest error one
    /// of them predicted within a stop (m).
    pub short_periods: usize,
    pub short_worst_predicted_m: f64,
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
    /// The share of periods (0 to 1) whose tip task fit at no scale (what the tip got
    /// then is the `tip_infeasible` policy's).
    pub infeasible_share: f64,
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
    /// Per task: periods whose status differs from the period before, and the longest
    /// run of consecutive such periods (chatter between box corners).
    pub status_flips: Vec<usize>,
    pub longest_flip_run: Vec<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Saturation {
    pub periods_with_saturation: usize,
    pub joints_saturated: Vec<usize>,
    /// Per joint, the number of periods it was saturated.
    pub periods_per_joint: Vec<usize>,
}

/// The facts of a run before assertions are judged.
pub struct RunFacts<'a> {
    pub scene: &'a str,
    pub scene_file: &'a str,
    pub joints: Vec<String>,
    pub planned_steps: usize,
    pub wall_s: f64,
    pub stopped: Option<(StopKind, String)>,
    pub level: &'static str,
    pub rcm_watch: RcmWatch,
    pub insertion: Option<pivot_control::InsertionRange>,
    /// The angle (deg) beyond which a moving period is off direction.
    pub off_direction_deg: f64,
    pub notes: Vec<String>,
}

/// Above this share of periods, a tip task that fits at no scale is a note of the run.
const PINNED_SHARE: f64 = 0.5;

/// When the tip task fit at no scale in most periods: which joints were held at a bound
/// in most of them (the free joints left too few to hold the tip and the RCM together).
fn pinned_note(
    infeasible_share: f64,
    saturated_per_joint: &[usize],
    joints: &[String],
    steps: usize,
) -> Option<String> {
    if infeasible_share <= PINNED_SHARE {
        return None;
    }
    let share = |c: usize| c as f64 / steps.max(1) as f64;
    let pinned: Vec<String> = saturated_per_joint
        .iter()
        .zip(joints)
        .filter(|(&c, _)| share(c) > PINNED_SHARE)
        .map(|(&c, name)| format!("{name} ({:.0} %)", 100.0 * share(c)))
        .collect();
    let head = format!(
        "the tip task fit at no scale in {:.0} % of periods",
        100.0 * infeasible_share
    );
    Some(if pinned.is_empty() {
        format!(
            "{head}, with no joint held at a bound in most periods: the joints' speed or \
             acceleration limits are too low for the command, or the chain too short for \
             the tasks"
        )
    } else {
        format!(
            "{head}; joints held at a bound in most periods: {} — too few joints are left \
             free to hold the tip and the RCM together (widen their ranges or command fewer \
             tip directions)",
            pinned.join(", ")
        )
    })
}

impl Summary {
    /// The summary of a run from its trace's tally (every period, whether or not the
    /// trace kept its row).
    pub fn new(facts: RunFacts, trace: &Trace) -> Summary {
        let tally = &trace.tally;
        let n = trace.joints;
        let steps = tally.periods;
        let duration_s = steps as f64 * trace.period_s();
        let (min_scale, min_scale_at_s): (Vec<f64>, Vec<f64>) =
            (0..2).map(|task| tally.min_scale(task)).unzip();
        let scaling = Scaling {
            tasks: TASK_NAMES.to_vec(),
            min_scale,
            min_scale_at_s,
            scaled_periods: tally.scaled_periods.to_vec(),
            infeasible_periods: tally.infeasible_periods.to_vec(),
            conflict_periods: tally.conflict_periods.to_vec(),
            status_flips: tally.status_flips.iter().map(|f| f.flips).collect(),
            longest_flip_run: tally.status_flips.iter().map(|f| f.longest_run).collect(),
        };
        let infeasible_share = tally.infeasible_periods[1] as f64 / steps.max(1) as f64;
        let mut notes = facts.notes;
        notes.extend(pinned_note(
            infeasible_share,
            &tally.saturated_per_joint,
            &facts.joints,
            steps,
        ));
        let per_joint = tally.saturated_per_joint.clone();
        let measured = trace.measured();
        let estop: Vec<EstopEvent> = tally
            .estop
            .list
            .iter()
            .map(|e| EstopEvent {
                start_s: e.start_s,
                end_s: e.end_s,
                duration_s: e.periods as f64 * trace.period_s(),
                rcm_max_m: e.max,
            })
            .collect();
        let estop_rcm_max = estop.iter().fold(0.0f64, |m, e| m.max(e.rcm_max_m));
        let v = &trace.violations;
        Summary {
            notes,
            scene: facts.scene.to_string(),
            scene_file: facts.scene_file.to_string(),
            completed: facts.stopped.is_none() && steps == facts.planned_steps,
            stop_kind: facts.stopped.as_ref().map(|s| s.0),
            stopped: facts.stopped.map(|s| s.1),
            level: facts.level,
            duration_s,
            period_s: trace.period_s(),
            steps,
            wall_s: facts.wall_s,
            realtime_factor: if facts.wall_s > 0.0 {
                duration_s / facts.wall_s
            } else {
                0.0
            },
            joints: facts.joints,
            limits: Limits {
                position_min: trace.limits().iter().map(|l| l.position_min).collect(),
                position_max: trace.limits().iter().map(|l| l.position_max).collect(),
                velocity_max: trace.limits().iter().map(|l| l.velocity_max).collect(),
                acceleration_max: trace.limits().iter().map(|l| l.acceleration_max).collect(),
            },
            violations: Violations {
                position: v[0].periods,
                velocity: v[1].periods,
                acceleration: v[2].periods,
                first_s: [v[0].first_s, v[1].first_s, v[2].first_s],
            },
            rcm: Rcm {
                model_max_m: tally.rcm.value,
                model_max_at_s: tally.rcm.at_s,
                model_rms_m: tally.rcm_square.rms(),
                measured_max_m: measured.then_some(tally.offset.value),
                measured_max_at_s: measured.then_some(tally.offset.at_s),
                measured_rms_m: measured.then(|| tally.offset_square.rms()),
                alarm_m: facts.rcm_watch.alarm_m,
                settling_s: facts.rcm_watch.settling_s,
                on_lost: facts.rcm_watch.on_lost,
                initial_error_m: facts.rcm_watch.start.initial_error_m,
                converged_by_s: facts.rcm_watch.converged_by_s(),
                lost: rcm_lost_events(tally),
                lost_periods: tally.rcm_lost.periods(),
                short_periods: tally.rcm_short_periods,
                short_worst_predicted_m: tally.rcm_short_worst_predicted_m,
                after_settling_max_m: tally.rcm_after_settling_max_m,
            },
            insertion: Insertion::new(tally, facts.insertion),
            tip: Tip {
                deviation_max_rad: tally.deviation.value,
                deviation_max_at_s: tally.deviation.at_s,
                deviation_rms_rad: tally.deviation_square.rms(),
                commanded_path_m: tally.commanded_path_m,
                achieved_path_m: tally.achieved_path_m,
                infeasible_share,
                path: tally.path,
            },
            scaling,
            saturation: Saturation {
                periods_with_saturation: tally.periods_with_saturation,
                joints_saturated: (0..n).filter(|&j| per_joint[j] > 0).collect(),
                periods_per_joint: per_joint,
            },
            solver_us: tally.solve_us.spread(),
            acceleration_beyond_amax: v[2].periods,
            estop: Estop {
                periods: tally.estop.periods(),
                events: estop,
                rcm_max_m: estop_rcm_max,
            },
            scale_oscillations: tally.oscillations.iter().map(|o| o.count).sum(),
            look_ahead_held_periods: tally.held_periods,
            trocar: measured.then_some(TrocarSummary {
                max_force_n: tally.force.value,
                max_force_at_s: tally.force.at_s,
                max_displacement_m: tally.displacement.value,
                max_displacement_at_s: tally.displacement.at_s,
            }),
            tracking: measured.then_some(Tracking {
                max_joint_error_rad: trace.tracking_error_rad.0,
                max_joint_error_at_s: trace.tracking_error_rad.1,
            }),
            measured_violations: match (measured, trace.tolerances()) {
                (true, Some(tol)) => Some(MeasuredViolations {
                    position: trace.measured_violations[0].periods,
                    velocity: trace.measured_violations[1].periods,
                    first_s: [
                        trace.measured_violations[0].first_s,
                        trace.measured_violations[1].first_s,
                    ],
                    position_tolerance_rad: tol.position_rad,
                    velocity_tolerance: tol.velocity,
                    max_speed_share: trace.speed_share.0,
                    max_speed_share_at_s: trace.speed_share.1,
                    max_speed_share_joint: trace.speed_share.2,
                }),
                _ => None,
            },
            teleop: None,
            assertions: Vec::new(),
        }
    }

    pub fn passed(&self) -> bool {
        self.completed && self.assertions.iter().all(|a| a.passed)
    }
}
