//! The acceleration level (the paper's Section III, docs/SNS.md §4–5): the acceleration
//! box (original or extended) at the commanded state, the RCM and tip tasks as time
//! derivatives of the velocity tasks (with their −J̇ q̇ bias), SNS on q̈, the software
//! e-stop when the RCM task is infeasible, and exact integration of the command.

use nalgebra::Vector6;
use pivot_sns::{acceleration_box, AccelerationBoxConfig, Task, TaskStatus};
use pivot_tasks::{BiasedRows, RcmState};

use crate::braking::{abandoned, on_path_stop_box};
use crate::error::check_finite;
use crate::period_solve::InsertionHold;
use crate::phases::{
    report_workspace, shape_insertion, solve_narrowed, stop_cap, Model, Readings, State,
};
use crate::stack::{TaskStack, INSERTION_WEIGHT};
use crate::{ControllerError, EstopKind, InsertionRange, RcmOutlook, TipInfeasible};
use crate::{StepReport, VelocityFeedback};

/// The longest tip lag 1/K_a counted ahead along the shaft (s).
const MAX_LAG_S: f64 = 1e3;
/// How far (m/s) the insertion speed may pass the range's envelope, while the tasks fall
/// short, before it counts as a runaway: the tip's lag behind its command, not a drive.
const RUNAWAY_SLACK_M_S: f64 = 0.01;

/// What the insertion range did to the input this period.
#[derive(Clone, Copy, Debug, Default)]
struct Insertion {
    /// The range the command was shaped with, and the answer is held to.
    shaping: Option<InsertionRange>,
    /// It held the input back.
    limited: bool,
    /// The shaft moved along its axis faster than the range's envelope allows while the
    /// tasks fell short: braked as an e-stop.
    runaway: bool,
}

/// One period at acceleration level; `held`: the look-ahead holds the robot.
pub(crate) fn period(
    m: &Model,
    ws: &mut TaskStack,
    s: &mut State,
    r: &Readings,
    held: bool,
) -> Result<(), ControllerError> {
    let (c, t) = (&m.config, m.config.period_s);
    let rcm = tasks(m, ws, s, r)?;
    let mut input = *r.input;
    let ins = shape_ahead(m, ws, s, r, &rcm, &mut input);
    feed_forward(m, ws, s, r, &input);
    let report = &mut s.report;
    let command = (&report.q_command[..], &report.dq_command[..]);
    let kept = c.synchronized_stop && c.tip_infeasible != TipInfeasible::Release;
    let cap = stop_cap(m, ws, command, &input, kept);
    let box_cfg = AccelerationBoxConfig {
        period_s: t,
        kind: c.acceleration_box,
    };
    let (lo, hi) = (&mut ws.boxes.lo, &mut ws.boxes.hi);
    let (q, dq) = command;
    report.crossed = acceleration_box(&m.limits, &m.triggers, q, dq, &box_cfg, lo, hi);
    if ins.limited {
        ws.weigh_insertion(&rcm.axis, INSERTION_WEIGHT);
    }
    let rate_m_s = ws.rcm.insertion_rate(&rcm.axis, dq);
    let hold = ins
        .shaping
        .map(|g| InsertionHold::acceleration(&g, &rcm, t, rate_m_s));
    if let Some(rest) = ws.rest_target.as_mut() {
        // Internal motion brakes at the damping rate: q̈ = −K q̇.
        let k = c.null_space_damping_per_s;
        for (x, v) in rest.iter_mut().zip(dq) {
            *x = -k * v;
        }
        ws.weigh_rest(&m.limits, q, dq);
    }
    solve_narrowed(m, ws, command, cap, hold, &mut report.tasks)?;
    report.estop = report.tasks[0].status == TaskStatus::Infeasible || ins.runaway;
    report.held = held;
    let braking = report.estop || held || s.stopping;
    command_acceleration(m, ws, report, braking)?;
    if ins.limited {
        ws.weigh_insertion(&rcm.axis, 1.0 / INSERTION_WEIGHT);
    }
    if braking {
        // The tip is not tracked while braking: report what the command does to it.
        report.tasks[1] = abandoned(&ws.j_tip, &ws.b_tip, &report.ddq_command);
    }
    integrate(m, ws, report, rcm.error.norm())?;
    report.rcm = rcm;
    report.insertion_limited = ins.limited;
    report_workspace(ws, r.input, report);
    Ok(())
}

/// The joint velocity the tasks' feedback reads (`config.velocity_feedback`).
fn feedback<'a>(m: &Model, s: &'a State, r: &Readings<'a>) -> &'a [f64] {
    match m.config.velocity_feedback {
        VelocityFeedback::Command => &s.report.dq_command,
        VelocityFeedback::Measured => r.dq,
    }
}

/// Both tasks at the measured configuration, in their acceleration form.
fn tasks(
    m: &Model,
    ws: &mut TaskStack,
    s: &State,
    r: &Readings,
) -> Result<RcmState, ControllerError> {
    ws.chain.forward_kinematics(r.q, &mut ws.data)?;
    let dq_fb = feedback(m, s, r);
    let gains = m.config.rcm_accel_gains();
    let (chain, data) = (&ws.chain, &ws.data);
    let rows = BiasedRows {
        jacobian: &mut ws.j_rcm,
        target: &mut ws.x_rcm,
        bias: &mut ws.b_rcm,
    };
    let rcm = ws
        .rcm
        .evaluate_acceleration(chain, data, r.trocar, dq_fb, gains, rows)?;
    let rows = BiasedRows {
        jacobian: &mut ws.j_tip,
        target: &mut ws.x_tip,
        bias: &mut ws.b_tip,
    };
    let k_a = m.config.tip_accel_gain_in_force();
    ws.tip
        .evaluate_acceleration(chain, data, r.input, dq_fb, k_a, rows)?;
    Ok(rcm)
}

/// Shapes the input to the insertion range as it will be once the tip has caught up with
/// its command: the tip follows with the lag 1/K_a, so what it will still travel along
/// the shaft is counted as travelled and it stops at the bound, not beyond it. (A lag
/// beyond any run, from a near-zero K_a, is capped so the depth stays finite.) Braked no
/// harder than the joints can give (with the synchronized stop, together along their
/// motion); the runaway is judged against the range's own envelope.
fn shape_ahead(
    m: &Model,
    ws: &mut TaskStack,
    s: &State,
    r: &Readings,
    rcm: &RcmState,
    input: &mut Vector6<f64>,
) -> Insertion {
    let c = &m.config;
    let Some(range) = c.insertion else {
        return Insertion::default();
    };
    let dq = &s.report.dq_command;
    let shaping = ws.insertion_shaping(range, c.synchronized_stop, &rcm.axis, dq, &m.limits);
    // The last period's tasks fell short (RCM not met, or the tip fitting at no scale):
    // the shaping of the tip command may not hold the insertion then.
    let last = &s.report.tasks;
    let short = last.first().is_some_and(|t| t.status != TaskStatus::Met)
        || last
            .get(1)
            .is_some_and(|t| t.status == TaskStatus::Infeasible);
    let k_a = m.config.tip_accel_gain_in_force();
    let lag_s = if k_a > 0.0 {
        (1.0 / k_a).min(MAX_LAG_S)
    } else {
        0.0
    };
    let now = ws.tip.achieved(feedback(m, s, r));
    let speed = now.fixed_rows::<3>(0).dot(&rcm.axis);
    let (lo, hi) = range.rate_bounds(rcm.depth, c.period_s);
    let slack = RUNAWAY_SLACK_M_S;
    let runaway = short && (speed > hi + slack || speed < lo - slack);
    let ahead = RcmState {
        depth: rcm.depth + now.fixed_rows::<3>(0).dot(&rcm.axis) * lag_s,
        ..*rcm
    };
    let limited = shape_insertion(m, &shaping, &ahead, input);
    // The target is K_a (K'_p input − J q̇): linear in the input.
    for k in 0..ws.x_tip.len() {
        ws.x_tip[k] += k_a * c.tip_gain * (input[k] - r.input[k]);
    }
    Insertion {
        shaping: Some(shaping),
        limited,
        runaway,
    }
}

/// The input's own rate of change (backward difference, K'_p scaled) fed forward; and,
/// unless the tip is released, the twist gap's −K_a J q̇ moved into the bias so that the
/// scale applies to the commanded twist alone.
fn feed_forward(m: &Model, ws: &mut TaskStack, s: &mut State, r: &Readings, input: &Vector6<f64>) {
    let c = &m.config;
    let rate = (input - s.input_prev) * (c.tip_gain / c.period_s);
    s.input_prev = *input;
    for k in 0..ws.x_tip.len() {
        ws.x_tip[k] += rate[k];
    }
    if c.tip_infeasible != TipInfeasible::Release {
        // Scale 0 then brakes the tip to rest at the rate K_a (the paper's form, kept by
        // "release", coasts at scale 0 instead).
        let now = ws.tip.achieved(feedback(m, s, r));
        let k_a = m.config.tip_accel_gain_in_force();
        for k in 0..ws.x_tip.len() {
            ws.x_tip[k] += k_a * now[k];
            ws.b_tip[k] -= k_a * now[k];
        }
    }
}

/// The period's q̈: the solved one, or, braking, each joint as hard as its box allows
/// towards rest (per-joint e-stop) or every joint together along its direction with the
/// RCM first (on-path).
fn command_acceleration(
    m: &Model,
    ws: &mut TaskStack,
    report: &mut StepReport,
    braking: bool,
) -> Result<(), ControllerError> {
    let t = m.config.period_s;
    let (dq, ddq) = (&report.dq_command, &mut report.ddq_command);
    if !braking {
        ddq.copy_from_slice(ws.solver.last().dq.as_slice());
    } else if m.config.estop == EstopKind::PerJoint {
        for i in 0..ddq.len() {
            ddq[i] = (-dq[i] / t).clamp(ws.boxes.lo[i], ws.boxes.hi[i]);
        }
    } else {
        let (lo, hi) = (&mut ws.boxes.lo, &mut ws.boxes.hi);
        on_path_stop_box(&m.limits, &report.q_command, dq, t, lo, hi, &mut ws.x_stop);
        let tasks = [
            Task::with_bias(&ws.j_rcm, &ws.x_rcm, &ws.b_rcm),
            Task::new(&ws.j_stop, &ws.x_stop),
        ];
        let stop = ws.solver.solve(&tasks, &ws.boxes.lo, &ws.boxes.hi)?;
        ddq.copy_from_slice(stop.dq.as_slice());
        report.tasks[0] = stop.tasks[0];
    }
    Ok(())
}

/// Exact integration of q̈ over the period, and the RCM's outlook from it.
fn integrate(
    m: &Model,
    ws: &TaskStack,
    report: &mut StepReport,
    rcm_error_m: f64,
) -> Result<(), ControllerError> {
    let t = m.config.period_s;
    let shortfall = ws.rcm_shortfall(&report.ddq_command);
    let (q, dq, ddq) = (
        &mut report.q_command,
        &mut report.dq_command,
        &report.ddq_command,
    );
    for i in 0..q.len() {
        q[i] += dq[i] * t + 0.5 * ddq[i] * t * t;
        dq[i] += ddq[i] * t;
    }
    report.rcm_outlook = RcmOutlook::new(&m.limits, dq, t, rcm_error_m, shortfall, true);
    check_finite("q_command", report.q_command.iter().copied())?;
    check_finite("dq_command", report.dq_command.iter().copied())
}
