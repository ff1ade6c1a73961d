//! What both levels share: the constant model, the state between periods, what a period
//! reads, and the phases every period goes through (insertion shaping, the stopping cap,
//! the narrowed solve, the report).

use nalgebra::{Point3, Vector3, Vector6};
use pivot_sns::{synchronized, JointLimits, TaskReport, TriggerPoints};
use pivot_tasks::RcmState;

use crate::error::start_within;
use crate::period_solve::{Form, InsertionHold, Solved};
use crate::report::StepReport;
use crate::stack::TaskStack;
use crate::tip_stop::{restated, StopCap};
use crate::{ControllerConfig, ControllerError, InsertionRange, Level, TipInfeasible};

/// What does not change after set-up.
#[derive(Debug)]
pub(crate) struct Model {
    pub config: ControllerConfig,
    pub limits: Vec<JointLimits>,
    /// The acceleration box's deceleration trigger points, per joint.
    pub triggers: Vec<TriggerPoints>,
}

/// What a period reads: joint readings, the registered trocar, the input twist.
pub(crate) struct Readings<'a> {
    pub q: &'a [f64],
    pub dq: &'a [f64],
    pub trocar: &'a Point3<f64>,
    pub input: &'a Vector6<f64>,
}

/// The controller's memory between periods.
#[derive(Clone, Debug)]
pub(crate) struct State {
    /// The last period's report: its command is the commanded joint state, its tasks the
    /// last period's outcome.
    pub report: StepReport,
    /// The previous period's input, for the feed-forward of its rate of change.
    pub input_prev: Vector6<f64>,
    /// The RCM error the K_p term feeds back, filtered (base frame).
    pub rcm_error_filtered: Option<Vector3<f64>>,
    pub started: bool,
    /// Asked from outside (an RCM loss): brake to rest every period from now on.
    pub stopping: bool,
}

impl State {
    pub fn new(n: usize) -> Self {
        Self {
            report: StepReport::at_rest(n),
            input_prev: Vector6::zeros(),
            rcm_error_filtered: None,
            started: false,
            stopping: false,
        }
    }

    pub fn reset(&mut self, limits: &[JointLimits], q: &[f64]) {
        start_within(limits, q, &mut self.report.q_command);
        self.report.dq_command.fill(0.0);
        self.report.ddq_command.fill(0.0);
        self.input_prev = Vector6::zeros();
        self.rcm_error_filtered = None;
        self.started = true;
    }

    /// Starts the look-ahead from `real`'s command (its own last outcome kept).
    pub fn follow(&mut self, real: &State) {
        let (to, from) = (&mut self.report, &real.report);
        to.q_command.copy_from_slice(&from.q_command);
        to.dq_command.copy_from_slice(&from.dq_command);
        to.ddq_command.copy_from_slice(&from.ddq_command);
        self.input_prev = real.input_prev;
        self.started = true;
    }
}

/// Limits the insertion part of the input twist (scaled by K'_p into the tip twist) to
/// the insertion range at the port's depth `rcm` this period: along the command (the
/// whole twist slowed, [`InsertionRange::shape_along`]) when the tip stops on
/// infeasibility, else its insertion part alone. True when it held the input back.
pub(crate) fn shape_insertion(
    m: &Model,
    range: &InsertionRange,
    rcm: &RcmState,
    input: &mut Vector6<f64>,
) -> bool {
    let tip_gain = m.config.tip_gain;
    if tip_gain <= 0.0 {
        return false;
    }
    let mut tip = *input * tip_gain;
    let period_s = m.config.period_s;
    let limited = if m.config.tip_infeasible == TipInfeasible::Stop {
        range.shape_along(rcm.depth, &rcm.axis, period_s, &mut tip)
    } else {
        range.shape(rcm.depth, &rcm.axis, period_s, &mut tip)
    };
    if limited {
        *input = tip / tip_gain;
    }
    limited
}

/// The tip's stopping distance kept within `tip_stop_distance_m` from the commanded
/// state (when `kept`): the tip target is scaled by the cap's command factor.
pub(crate) fn stop_cap(
    m: &Model,
    ws: &mut TaskStack,
    (q, dq): (&[f64], &[f64]),
    input: &Vector6<f64>,
    kept: bool,
) -> StopCap {
    if !kept {
        return StopCap::NONE;
    }
    let c = &m.config;
    let commanded_m_s = c.tip_gain * input.fixed_rows::<3>(0).norm();
    ws.cap_tip_stop(
        &m.limits,
        (q, dq),
        c.period_s,
        commanded_m_s,
        c.tip_stop_distance_m,
    )
}

/// The period's stack solved in the box narrowed by the synchronized stop (when in force)
/// and the insertion hold; the tip's report restated against its full command.
pub(crate) fn solve_narrowed(
    m: &Model,
    ws: &mut TaskStack,
    (q, dq): (&[f64], &[f64]),
    cap: StopCap,
    hold: Option<InsertionHold>,
    tasks: &mut Vec<TaskReport>,
) -> Result<Solved, ControllerError> {
    let (limits, t, horizon) = (&m.limits[..], m.config.period_s, cap.horizon_cap_s);
    let level = m.config.level;
    let narrow = |lo: &mut [f64], hi: &mut [f64]| match level {
        Level::Velocity => synchronized::velocity_bounds(limits, q, dq, t, horizon, lo, hi),
        Level::Acceleration => synchronized::acceleration_bounds(limits, q, dq, t, horizon, lo, hi),
    };
    let form = match level {
        Level::Velocity => Form::Velocity,
        Level::Acceleration => Form::Acceleration,
    };
    let sync = m.config.synchronized();
    let slide = m.config.tip_infeasible == TipInfeasible::Closest;
    let solved = ws.solve_period(form, slide, sync.then_some(narrow), hold, tasks)?;
    tasks[1] = restated(tasks[1], solved.tip_factor(cap.command_factor));
    Ok(solved)
}

/// The report's parts read from the workspace at the period's end: the box in force, the
/// saturated joints, the tip's commanded and achieved twists.
pub(crate) fn report_workspace(ws: &TaskStack, input: &Vector6<f64>, report: &mut StepReport) {
    report.lo.copy_from_slice(&ws.boxes.lo);
    report.hi.copy_from_slice(&ws.boxes.hi);
    report.saturated.clear();
    report
        .saturated
        .extend_from_slice(&ws.solver.last().saturated);
    report.tip_command = ws.tip.commanded(input);
    report.tip_twist = ws.tip.achieved(&report.dq_command);
}
