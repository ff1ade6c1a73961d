//! The velocity level (the paper's Section II): the velocity box at the commanded state
//! (braking terms, the acceleration window), the RCM task with its error filtered, SNS on
//! q̇, and the command integrated into the joint positions the robot receives.

use pivot_sns::{velocity_box, VelocityBoxConfig};
use pivot_tasks::RcmState;

use crate::error::check_finite;
use crate::period_solve::InsertionHold;
use crate::phases::{
    report_workspace, shape_insertion, solve_narrowed, stop_cap, Model, Readings, State,
};
use crate::stack::{TaskStack, INSERTION_WEIGHT};
use crate::{ControllerError, RcmOutlook};

/// One period at velocity level.
pub(crate) fn period(
    m: &Model,
    ws: &mut TaskStack,
    s: &mut State,
    r: &Readings,
) -> Result<(), ControllerError> {
    let c = &m.config;
    let rcm = rcm_task(m, ws, s, r)?;
    let mut input = *r.input;
    let sync = c.synchronized();
    let report = &mut s.report;
    // With the synchronized stop, the insertion bound is one more limit the motion
    // stops before; the same envelope shapes the input and holds the answer.
    let range = c
        .insertion
        .map(|range| ws.insertion_shaping(range, sync, &rcm.axis, &report.dq_command, &m.limits));
    let insertion_limited = range.is_some_and(|g| shape_insertion(m, &g, &rcm, &mut input));
    ws.tip
        .evaluate(&ws.chain, &ws.data, &input, &mut ws.j_tip, &mut ws.x_tip);
    let command = (&report.q_command[..], &report.dq_command[..]);
    let cap = stop_cap(m, ws, command, &input, sync);
    // The box is formed at the commanded state: it is the command that must never pass
    // a limit, whatever the plant does.
    let box_cfg = VelocityBoxConfig {
        period_s: c.period_s,
        braking: c.braking,
        acceleration_aware: c.acceleration_window,
    };
    let (lo, hi) = (&mut ws.boxes.lo, &mut ws.boxes.hi);
    report.crossed = velocity_box(&m.limits, command.0, command.1, &box_cfg, lo, hi);
    if insertion_limited {
        ws.weigh_insertion(&rcm.axis, INSERTION_WEIGHT);
    }
    let hold = range.map(|g| InsertionHold::velocity(&g, &rcm, c.period_s));
    if ws.rest_target.is_some() {
        ws.weigh_rest(&m.limits, command.0, command.1);
    }
    solve_narrowed(m, ws, command, cap, hold, &mut report.tasks)?;
    integrate(m, ws, report, rcm.error.norm())?;
    report.rcm = rcm;
    report.insertion_limited = insertion_limited;
    report_workspace(ws, r.input, report);
    Ok(())
}

/// The RCM task at the measured configuration, its K_p term fed the filtered error.
fn rcm_task(
    m: &Model,
    ws: &mut TaskStack,
    s: &mut State,
    r: &Readings,
) -> Result<RcmState, ControllerError> {
    ws.chain.forward_kinematics(r.q, &mut ws.data)?;
    let (j, x) = (&mut ws.j_rcm, &mut ws.x_rcm);
    let rcm = ws.rcm.evaluate(&ws.chain, &ws.data, r.trocar, r.dq, j, x);
    let filter_s = m.config.rcm_error_filter_in_force_s();
    if filter_s > 0.0 {
        let t = m.config.period_s;
        let alpha = t / (filter_s + t);
        let e = s.rcm_error_filtered.get_or_insert(rcm.error);
        *e += (rcm.error - *e) * alpha;
        // The K_p term on the filtered error; the K_v term is unchanged.
        for (row, dir) in [rcm.i, rcm.m].iter().enumerate() {
            ws.x_rcm[row] += m.config.rcm_kp * dir.dot(&(*e - rcm.error));
        }
    }
    Ok(rcm)
}

/// The solved q̇ becomes the command: integrated into the position command, its change
/// the commanded acceleration, and the RCM's outlook from it.
fn integrate(
    m: &Model,
    ws: &TaskStack,
    report: &mut crate::StepReport,
    rcm_error_m: f64,
) -> Result<(), ControllerError> {
    let t = m.config.period_s;
    let solution = ws.solver.last();
    for i in 0..report.q_command.len() {
        report.ddq_command[i] = (solution.dq[i] - report.dq_command[i]) / t;
        report.dq_command[i] = solution.dq[i];
        report.q_command[i] += solution.dq[i] * t;
    }
    check_finite("q_command", report.q_command.iter().copied())?;
    report.rcm_outlook = RcmOutlook::new(
        &m.limits,
        &report.dq_command,
        t,
        rcm_error_m,
        ws.rcm_shortfall(&report.dq_command),
        false,
    );
    Ok(())
}
