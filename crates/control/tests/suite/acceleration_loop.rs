//! The acceleration-level controller in closed loop with an ideal plant: the RCM holds and
//! the tip follows; with the extended box no command passes a position, velocity or
//! acceleration limit (the original box asks for more than A_max near a limit); an
//! infeasible RCM task triggers the e-stop, which brakes every joint within its box.

use crate::common::{acceleration_config, chain, port_at_q0, tight_joint_1, urdf_limits, Q0, T};
use pivot_control::{Controller, ControllerConfig, EstopKind};
use pivot_sns::{AccelerationBoxKind, JointLimits, TaskStatus};

#[derive(Default, Debug)]
struct Run {
    max_rcm_error: f64,
    max_tip_error_after_1s: f64,
    beyond_amax: usize,
    beyond_limits: usize,
    estop_periods: usize,
    /// A period without e-stop came after one with it.
    estop_cleared: bool,
    saturated_periods: usize,
    /// The largest model RCM error in an e-stop period (m).
    estop_rcm_max: f64,
    /// The largest angle (deg) between the commanded joint velocity during an e-stop and
    /// the one at its start: how far the stop leaves its joint-space direction.
    estop_turn_deg: f64,
}

/// `seconds` of a lateral circle (radius r, `hz` laps per second) with the trocar 0.1 m up
/// the shaft.
fn run(limits: Vec<JointLimits>, kind: AccelerationBoxKind, seconds: f64, r: f64, hz: f64) -> Run {
    run_with(limits, acceleration_config(kind, 0), seconds, r, hz)
}

/// [`run`] with any settings.
fn run_with(
    limits: Vec<JointLimits>,
    config: ControllerConfig,
    seconds: f64,
    r: f64,
    hz: f64,
) -> Run {
    let chain = chain();
    let (trocar, u, w) = port_at_q0(&chain);
    let check = limits.clone();
    let mut ctl = Controller::new(chain, limits, config).unwrap();
    let (mut q, mut dq) = (Q0.to_vec(), vec![0.0; 9]);
    let mut out = Run::default();
    let mut stop_start: Option<Vec<f64>> = None;
    for k in 0..(seconds / T).round() as usize {
        let t = k as f64 * T;
        let twist = crate::common::lateral_circle(&u, &w, t, r, hz);
        let rep = ctl.step(&q, &dq, &trocar, &twist).unwrap();
        for i in 0..9 {
            let l = &check[i];
            out.beyond_amax += usize::from(rep.ddq_command[i].abs() > l.acceleration_max + 1e-9);
            out.beyond_limits += usize::from(
                rep.dq_command[i].abs() > l.velocity_max + 1e-9
                    || rep.q_command[i] > l.position_max + 1e-9
                    || rep.q_command[i] < l.position_min - 1e-9,
            );
            if rep.estop {
                assert!(
                    rep.ddq_command[i] >= rep.lo[i] - 1e-12
                        && rep.ddq_command[i] <= rep.hi[i] + 1e-12
                );
                assert!(
                    rep.dq_command[i].abs() <= dq[i].abs() + 1e-12,
                    "an e-stop never speeds a joint up: joint {i} at t = {t} s, {} -> {} rad/s",
                    dq[i],
                    rep.dq_command[i]
                );
            }
        }
        if rep.estop {
            out.estop_rcm_max = out.estop_rcm_max.max(rep.rcm.error.norm());
            let start = stop_start.get_or_insert_with(|| dq.clone());
            let (a, b) = (
                nalgebra::DVector::from_column_slice(start),
                nalgebra::DVector::from_column_slice(&rep.dq_command),
            );
            if b.norm() > 1e-3 * a.norm() {
                out.estop_turn_deg = out.estop_turn_deg.max(a.angle(&b).to_degrees());
            }
        } else {
            stop_start = None;
        }
        out.estop_cleared |= out.estop_periods > 0 && !rep.estop;
        out.estop_periods += usize::from(rep.estop);
        out.saturated_periods += usize::from(!rep.saturated.is_empty());
        out.max_rcm_error = out.max_rcm_error.max(rep.rcm.error.norm());
        if t > 1.0 && rep.tasks.iter().all(|r| r.status == TaskStatus::Met) {
            out.max_tip_error_after_1s = out
                .max_tip_error_after_1s
                .max((rep.tip_twist - twist).amax());
        }
        q.copy_from_slice(&rep.q_command);
        dq.copy_from_slice(&rep.dq_command);
    }
    out
}

#[test]
fn rcm_holds_and_the_tip_follows_within_all_limits() {
    let chain = chain();
    let r = run(
        urdf_limits(&chain),
        AccelerationBoxKind::Extended,
        4.0,
        0.02,
        0.5,
    );
    assert_eq!(
        (r.beyond_amax, r.beyond_limits, r.estop_periods),
        (0, 0, 0),
        "{r:?}"
    );
    assert!(r.max_rcm_error < 1e-4, "{r:?}");
    assert!(r.max_tip_error_after_1s < 2e-3, "{r:?}");
}

#[test]
fn near_a_tight_limit_the_extended_box_keeps_every_limit_the_original_does_not() {
    let chain = chain();
    let mut limits = urdf_limits(&chain);
    tight_joint_1(&mut limits);
    let ext = run(
        limits.clone(),
        AccelerationBoxKind::Extended,
        4.0,
        0.02,
        0.5,
    );
    assert!(ext.saturated_periods > 500, "{ext:?}");
    assert_eq!((ext.beyond_amax, ext.beyond_limits), (0, 0), "{ext:?}");
    let orig = run(limits, AccelerationBoxKind::Original, 4.0, 0.02, 0.5);
    assert!(orig.beyond_amax + orig.beyond_limits > 0, "{orig:?}");
}

#[test]
fn an_infeasible_rcm_task_triggers_an_e_stop_that_brakes_within_the_box() {
    let chain = chain();
    let mut limits = urdf_limits(&chain);
    // Narrow position ranges on the arm's joints and a fast input: several joints are
    // made to brake at once and the rest cannot keep the shaft on the port.
    let w = 0.3;
    for (i, l) in limits.iter_mut().enumerate().take(7) {
        l.position_min = Q0[i] - w;
        l.position_max = Q0[i] + w;
    }
    let r = run(limits, AccelerationBoxKind::Extended, 3.0, 0.05, 1.0);
    assert!(r.estop_periods > 0 && r.estop_cleared, "{r:?}");
    assert_eq!((r.beyond_amax, r.beyond_limits), (0, 0), "{r:?}");
}

/// The on-path e-stop (issue 13) on the scene of the test above: the joints brake together,
/// turning the joint-space direction less than per-joint braking does (near rest the RCM
/// correction dominates what is left), the shaft stays far closer to the port, no joint
/// speeds up and no limit is crossed.
#[test]
fn the_on_path_estop_brakes_along_the_joint_direction_and_holds_the_rcm() {
    let chain = chain();
    let mut limits = urdf_limits(&chain);
    for (i, l) in limits.iter_mut().enumerate().take(7) {
        l.position_min = Q0[i] - 0.3;
        l.position_max = Q0[i] + 0.3;
    }
    let with = |estop| ControllerConfig {
        estop,
        ..acceleration_config(AccelerationBoxKind::Extended, 0)
    };
    let per_joint = run_with(limits.clone(), with(EstopKind::PerJoint), 3.0, 0.05, 1.0);
    let on_path = run_with(limits, with(EstopKind::OnPath), 3.0, 0.05, 1.0);
    assert!(on_path.estop_periods > 0, "{on_path:?}");
    assert_eq!(
        (on_path.beyond_amax, on_path.beyond_limits),
        (0, 0),
        "{on_path:?}"
    );
    assert!(
        per_joint.estop_turn_deg > on_path.estop_turn_deg,
        "per-joint {per_joint:?}, on-path {on_path:?}"
    );
    // About 0.04 mm against 3 mm when written.
    assert!(
        10.0 * on_path.estop_rcm_max < per_joint.estop_rcm_max,
        "per-joint {per_joint:?}, on-path {on_path:?}"
    );
}
