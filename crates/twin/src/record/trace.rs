//! Everything the loop decided and measured, one row per control period, kept in memory
//! for the plots (capacity reserved up front, so recording allocates nothing), and the
//! summary's figures of every period kept as they come ([`RunTally`]). A live run of hours
//! keeps a bounded number of rows ([`Retention::Bounded`]); its summary still counts every
//! period.

use nalgebra::Vector6;
use pivot_control::StepReport;
use pivot_physics::PortMeasurement;
use pivot_sns::{JointLimits, TaskStatus};

pub use crate::record::run_tally::RunTally;
use crate::record::run_tally::TallyRow;
use crate::run::plant::Truth;
use crate::run::rcm_watch::Verdict;

/// The tasks of the stack, in priority order, as they are named in metrics and logs.
pub const TASK_NAMES: [&str; 2] = ["rcm", "tip"];

/// A commanded value counts as beyond its limit when past it by more than this.
pub const VIOLATION_TOLERANCE: f64 = 1e-9;
/// Below this commanded tip speed (m/s) the deviation angle is taken as 0 (undefined).
pub const DEVIATION_MIN_SPEED: f64 = 1e-6;

/// Per-period series; joint quantities are row-major (period × joint).
#[derive(Clone, Debug)]
pub struct Trace {
    pub joints: usize,
    pub t_s: Vec<f64>,
    pub q_cmd: Vec<f64>,
    pub dq_cmd: Vec<f64>,
    /// The velocity box in force that period.
    pub dq_lo: Vec<f64>,
    pub dq_hi: Vec<f64>,
    pub scale: Vec<[f64; 2]>,
    pub status: Vec<[TaskStatus; 2]>,
    /// Bit i set: joint i saturated.
    pub saturated: Vec<u64>,
    pub rcm_error_m: Vec<f64>,
    pub insertion_depth_m: Vec<f64>,
    /// Commanded (K'_p × input) and achieved (J q̇) tip twists.
    pub twist_cmd: Vec<Vector6<f64>>,
    pub twist_ach: Vec<Vector6<f64>>,
    pub deviation_rad: Vec<f64>,
    pub estop: Vec<bool>,
    pub held: Vec<bool>,
    /// The RCM was lost this period (see `rcm_watch`).
    pub rcm_lost: Vec<bool>,
    /// The insertion range held back the insertion part of the input.
    pub insertion_limited: Vec<bool>,
    /// Periods with a commanded value beyond its limit, and the first such time.
    pub violations: [Count; 3],
    /// The plant's truth (physics plant only; empty otherwise): joint state after the
    /// period and the port measurement.
    pub q_true: Vec<f64>,
    pub dq_true: Vec<f64>,
    pub port: Vec<PortMeasurement>,
    /// Largest |q_true − q_cmd| and when.
    pub tracking_error_rad: (f64, f64),
    /// The plant's largest true joint speed as a share of that joint's limit, when, and
    /// which joint (the tracking overshoot of the speed limits).
    pub speed_share: (f64, f64, usize),
    /// Periods with a plant joint beyond its position or velocity limit (with tolerance).
    pub measured_violations: [Count; 2],
    /// The summary's figures over every period, kept or not.
    pub tally: RunTally,
    retention: Retention,
    /// The rows kept are those of every `stride`-th period.
    stride: usize,
    limits: Vec<JointLimits>,
    tolerances: Option<Tolerances>,
    period_s: f64,
    /// The previous period's velocity command (zeros at the start), for the commanded
    /// acceleration.
    dq_prev: Vec<f64>,
}

/// Which periods keep their row in memory (the log and the tally see every period).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Retention {
    /// Every period: the run's plots, tests and campaigns read every row.
    #[default]
    Every,
    /// At most `rows` rows: every period until full, then every other one kept and half
    /// as many taken from then on, so any length of run fits.
    Bounded { rows: usize },
}

/// What the trace needs to know of the run, given once: the limits a period is judged
/// against, the period, and the plant's tolerances.
#[derive(Clone, Debug)]
pub struct TraceConfig {
    /// The limits in force, chain order (at most 64 joints).
    pub limits: Vec<JointLimits>,
    /// Periods planned: room is reserved for them, or for the bounded rows.
    pub steps: usize,
    /// The plant reports its truth, to be judged with these tolerances (physics plant).
    pub tolerances: Option<Tolerances>,
    /// The control period (s).
    pub period_s: f64,
    /// The RCM error counts for `after_settling_max_m` from this time (s).
    pub settling_s: f64,
    /// The angle (deg) beyond which a moving period is off direction.
    pub off_direction_deg: f64,
    pub retention: Retention,
}

/// How far plant joint values may pass a limit before it counts: rad, fraction of speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    pub position_rad: f64,
    pub velocity: f64,
}

/// A count of offending periods and when the first happened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Count {
    pub periods: usize,
    pub first_s: Option<f64>,
}

impl Count {
    fn add(&mut self, hit: bool, t: f64) {
        if hit {
            self.periods += 1;
            self.first_s.get_or_insert(t);
        }
    }
}

/// Angle between the linear parts of two twists (rad); 0 when the first is ~zero.
pub fn deviation_angle(commanded: &Vector6<f64>, achieved: &Vector6<f64>) -> f64 {
    let a = commanded.fixed_rows::<3>(0);
    let b = achieved.fixed_rows::<3>(0);
    if a.norm() < DEVIATION_MIN_SPEED {
        return 0.0;
    }
    a.cross(&b).norm().atan2(a.dot(&b))
}

/// How the rows of every series change: the first so many kept (cheap, no row moves), or
/// those a predicate of the row index keeps, in order (once per halving).
enum RowEdit<'a> {
    Prefix(usize),
    Where(&'a dyn Fn(usize) -> bool),
}

impl RowEdit<'_> {
    /// On a series of `width` values per row (an empty series stays empty).
    fn apply<T: Copy>(&self, v: &mut Vec<T>, width: usize) {
        match self {
            RowEdit::Prefix(rows) => v.truncate(rows * width),
            RowEdit::Where(keep) => {
                if width == 0 {
                    return;
                }
                let mut at = 0;
                for k in 0..v.len() / width {
                    if keep(k) {
                        v.copy_within(k * width..(k + 1) * width, at);
                        at += width;
                    }
                }
                v.truncate(at);
            }
        }
    }
}

impl Trace {
    /// Room for the rows `config.retention` keeps, and for the plant's truth when it has
    /// tolerances to be judged by.
    pub fn new(config: TraceConfig) -> Self {
        let joints = config.limits.len();
        let measured = config.tolerances.is_some();
        assert!(joints <= 64, "saturation masks hold 64 joints");
        let steps = match config.retention {
            Retention::Every => config.steps,
            Retention::Bounded { rows } => config.steps.min(rows + 1),
        };
        let truth = if measured { joints * steps } else { 0 };
        let per_joint = joints * steps;
        Self {
            joints,
            t_s: Vec::with_capacity(steps),
            q_cmd: Vec::with_capacity(per_joint),
            dq_cmd: Vec::with_capacity(per_joint),
            dq_lo: Vec::with_capacity(per_joint),
            dq_hi: Vec::with_capacity(per_joint),
            scale: Vec::with_capacity(steps),
            status: Vec::with_capacity(steps),
            saturated: Vec::with_capacity(steps),
            rcm_error_m: Vec::with_capacity(steps),
            insertion_depth_m: Vec::with_capacity(steps),
            twist_cmd: Vec::with_capacity(steps),
            twist_ach: Vec::with_capacity(steps),
            deviation_rad: Vec::with_capacity(steps),
            estop: Vec::with_capacity(steps),
            held: Vec::with_capacity(steps),
            rcm_lost: Vec::with_capacity(steps),
            insertion_limited: Vec::with_capacity(steps),
            violations: [Count::default(); 3],
            q_true: Vec::with_capacity(truth),
            dq_true: Vec::with_capacity(truth),
            port: Vec::with_capacity(if measured { steps } else { 0 }),
            tracking_error_rad: (0.0, 0.0),
            speed_share: (0.0, 0.0, 0),
            measured_violations: [Count::default(); 2],
            tally: RunTally::new(
                joints,
                config.period_s,
                config.settling_s,
                config.off_direction_deg,
            ),
            retention: config.retention,
            stride: 1,
            dq_prev: vec![0.0; joints],
            limits: config.limits,
            tolerances: config.tolerances,
            period_s: config.period_s,
        }
    }

    /// The limits every period is judged against (chain order).
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// The control period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The physics plant's tolerances for its truth; `None` without a measured truth.
    pub fn tolerances(&self) -> Option<Tolerances> {
        self.tolerances
    }

    /// Every how many periods a row is kept (1 unless the retention is bounded and full).
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// After the period just pushed has been logged: under a bounded retention, drops its
    /// row unless it falls on the stride, and halves the rows kept when they are full.
    pub fn settle(&mut self) {
        let Retention::Bounded { rows } = self.retention else {
            return;
        };
        let period = self.tally.periods - 1;
        if !period.is_multiple_of(self.stride) {
            self.edit_rows(RowEdit::Prefix(self.len() - 1));
        } else if self.len() > rows {
            self.edit_rows(RowEdit::Where(&|k| k % 2 == 0));
            self.stride *= 2;
        }
    }

    /// Applies one edit to the rows of every series (the one list of them).
    fn edit_rows(&mut self, edit: RowEdit) {
        let n = self.joints;
        edit.apply(&mut self.t_s, 1);
        for series in [
            &mut self.q_cmd,
            &mut self.dq_cmd,
            &mut self.dq_lo,
            &mut self.dq_hi,
            &mut self.q_true,
            &mut self.dq_true,
        ] {
            edit.apply(series, n);
        }
        edit.apply(&mut self.scale, 1);
        edit.apply(&mut self.status, 1);
        edit.apply(&mut self.saturated, 1);
        edit.apply(&mut self.rcm_error_m, 1);
        edit.apply(&mut self.insertion_depth_m, 1);
        edit.apply(&mut self.twist_cmd, 1);
        edit.apply(&mut self.twist_ach, 1);
        edit.apply(&mut self.deviation_rad, 1);
        edit.apply(&mut self.estop, 1);
        edit.apply(&mut self.held, 1);
        edit.apply(&mut self.rcm_lost, 1);
        edit.apply(&mut self.insertion_limited, 1);
        edit.apply(&mut self.port, 1);
    }

    /// Whether the plant's truth is recorded.
    pub fn measured(&self) -> bool {
        !self.port.is_empty()
    }

    /// Records the plant's truth for the period just pushed (ignored when the trace was
    /// not made for a measured truth).
    pub fn push_truth(&mut self, truth: &Truth) {
        let Some(tol) = self.tolerances else {
            return;
        };
        let k = self.len() - 1;
        let t = self.t_s[k];
        self.q_true.extend_from_slice(truth.q);
        self.dq_true.extend_from_slice(truth.dq);
        self.port.push(truth.port);
        self.tally.add_port(t, &truth.port);
        let (mut pos, mut vel) = (false, false);
        for (j, l) in self.limits.iter().enumerate() {
            let (q, dq) = (truth.q[j], truth.dq[j]);
            pos |= q < l.position_min - tol.position_rad || q > l.position_max + tol.position_rad;
            vel |= dq.abs() > l.velocity_max * (1.0 + tol.velocity);
            let e = (q - self.q_cmd[k * self.joints + j]).abs();
            if e > self.tracking_error_rad.0 {
                self.tracking_error_rad = (e, t);
            }
            let share = dq.abs() / l.velocity_max;
            if share > self.speed_share.0 {
                self.speed_share = (share, t, j);
            }
        }
        self.measured_violations[0].add(pos, t);
        self.measured_violations[1].add(vel, t);
    }

    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Joint `j` of series `s` at period `k`.
    pub fn at(&self, s: &[f64], k: usize, j: usize) -> f64 {
        s[k * self.joints + j]
    }

    /// Records one period at time `t` (s): what the controller decided, what the loop's
    /// RCM watch made of it, and the controller's wall-clock time `solve_us`.
    pub fn push(&mut self, t: f64, report: &StepReport, verdict: Verdict, solve_us: f64) {
        let rcm_lost = verdict == Verdict::Lost;
        let (twist_cmd, twist_ach) = (report.tip_command, report.tip_twist);
        self.t_s.push(t);
        self.q_cmd.extend_from_slice(&report.q_command);
        self.dq_cmd.extend_from_slice(&report.dq_command);
        self.dq_lo.extend_from_slice(&report.lo);
        self.dq_hi.extend_from_slice(&report.hi);
        let task = |i: usize| {
            report
                .tasks
                .get(i)
                .map_or((1.0, TaskStatus::Met), |r| (r.scale, r.status))
        };
        let (s0, st0) = task(0);
        let (s1, st1) = task(1);
        self.scale.push([s0, s1]);
        self.status.push([st0, st1]);
        let saturated = report.saturated.iter().fold(0u64, |m, &j| m | (1 << j));
        let deviation = deviation_angle(&twist_cmd, &twist_ach);
        self.tally.add(TallyRow {
            t,
            scale: [s0, s1],
            status: [st0, st1],
            saturated,
            rcm_m: report.rcm.error.norm(),
            depth_m: report.rcm.depth,
            twists: (&twist_cmd, &twist_ach),
            deviation,
            flags: [
                report.estop,
                report.held,
                rcm_lost,
                report.insertion_limited,
            ],
            solve_us,
        });
        if verdict == Verdict::Short {
            let predicted = report.rcm_outlook.predicted_error_m;
            self.tally.add_rcm_short(predicted);
        }
        self.saturated.push(saturated);
        self.rcm_error_m.push(report.rcm.error.norm());
        self.insertion_depth_m.push(report.rcm.depth);
        self.deviation_rad.push(deviation);
        self.twist_cmd.push(twist_cmd);
        self.twist_ach.push(twist_ach);
        self.estop.push(report.estop);
        self.held.push(report.held);
        self.rcm_lost.push(rcm_lost);
        self.insertion_limited.push(report.insertion_limited);
        let (mut pos, mut vel, mut acc) = (false, false, false);
        for (j, l) in self.limits.iter().enumerate() {
            let q = report.q_command[j];
            let dq = report.dq_command[j];
            pos |= q < l.position_min - VIOLATION_TOLERANCE
                || q > l.position_max + VIOLATION_TOLERANCE;
            vel |= dq.abs() > l.velocity_max + VIOLATION_TOLERANCE;
            acc |= ((dq - self.dq_prev[j]) / self.period_s).abs()
                > l.acceleration_max + VIOLATION_TOLERANCE;
        }
        self.dq_prev.copy_from_slice(&report.dq_command);
        self.violations[0].add(pos, t);
        self.violations[1].add(vel, t);
        self.violations[2].add(acc, t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviation_is_the_angle_between_linear_velocities() {
        let a = Vector6::new(1.0, 0.0, 0.0, 5.0, 0.0, 0.0);
        let b = Vector6::new(1.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        assert!((deviation_angle(&a, &b) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert_eq!(deviation_angle(&a, &(a * 3.0)), 0.0);
        assert!((deviation_angle(&a, &-a) - std::f64::consts::PI).abs() < 1e-15);
        assert_eq!(deviation_angle(&Vector6::zeros(), &b), 0.0);
    }
}
