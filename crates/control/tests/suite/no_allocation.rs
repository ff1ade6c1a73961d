//! A controller step allocates nothing after construction, saturating or not, at either
//! level (the acceleration level with its look-ahead on).

use crate::common::{acceleration_config, chain, config, tight_joint_1, urdf_limits, Q0};
use nalgebra::{Point3, Vector6};
use pivot_control::Controller;
use pivot_sns::{AccelerationBoxKind, JointLimits};
use pivot_testkit::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const TROCAR: Point3<f64> = Point3::new(0.45, 0.0, 0.35);

/// Saturation and scaling must be among the steps counted.
fn tight_limits() -> (pivot_kinematics::Chain, Vec<JointLimits>) {
    let chain = chain();
    let mut limits = urdf_limits(&chain);
    tight_joint_1(&mut limits);
    (chain, limits)
}

/// 3,000 closed-loop steps; `step` takes the readings and the input, writes the command
/// back into the readings and says whether a joint saturated.
fn assert_steps_allocate_nothing(
    mut step: impl FnMut(&mut [f64], &mut [f64], &Vector6<f64>) -> bool,
) {
    let mut q = Q0.to_vec();
    let mut dq = vec![0.0; 9];
    let (saturated, allocations) = CountingAllocator::count(|| {
        let mut saturated = 0;
        for k in 0..3000 {
            let s = (k as f64 * 1e-3).sin() * 0.05;
            let twist = Vector6::new(s, 0.03, -s, 0.0, 0.0, 0.0);
            saturated += usize::from(step(&mut q, &mut dq, &twist));
        }
        saturated
    });
    assert_eq!(allocations, 0, "{allocations} allocations in 3000 steps");
    assert!(
        saturated > 0,
        "saturating steps must be among those counted"
    );
}

#[test]
fn controller_steps_allocate_nothing() {
    let (chain, limits) = tight_limits();
    let mut ctl = Controller::new(chain, limits, config(0.1)).unwrap();
    assert_steps_allocate_nothing(|q, dq, twist| {
        let report = ctl.step(q, dq, &TROCAR, twist).unwrap();
        q.copy_from_slice(&report.q_command);
        dq.copy_from_slice(&report.dq_command);
        !report.saturated.is_empty()
    });
}

#[test]
fn acceleration_steps_allocate_nothing() {
    let (chain, limits) = tight_limits();
    let config = acceleration_config(AccelerationBoxKind::Extended, 5);
    let mut ctl = Controller::new(chain, limits, config).unwrap();
    assert_steps_allocate_nothing(|q, dq, twist| {
        let report = ctl.step(q, dq, &TROCAR, twist).unwrap();
        q.copy_from_slice(&report.q_command);
        dq.copy_from_slice(&report.dq_command);
        !report.saturated.is_empty()
    });
}

/// The stop on the path (issue 13) allocates nothing either: the synchronized bounds, the
/// cap on the tip's stopping distance, the closest command of an infeasible or sliding tip
/// task, and the on-path e-stop.
#[test]
fn the_stop_on_the_path_allocates_nothing() {
    use pivot_control::{EstopKind, TipInfeasible};
    for policy in [TipInfeasible::Stop, TipInfeasible::Closest] {
        let (chain, limits) = tight_limits();
        let cfg = pivot_control::ControllerConfig {
            acceleration_window: true,
            synchronized_stop: true,
            tip_infeasible: policy,
            // Small enough to bind: the cap on the tip's stopping distance too.
            tip_stop_distance_m: 1e-4,
            null_space_damping_per_s: 20.0,
            ..config(0.1)
        };
        let mut ctl = Controller::new(chain, limits, cfg).unwrap();
        assert_steps_allocate_nothing(|q, dq, twist| {
            let report = ctl.step(q, dq, &TROCAR, twist).unwrap();
            q.copy_from_slice(&report.q_command);
            dq.copy_from_slice(&report.dq_command);
            !report.saturated.is_empty()
        });
    }
    // Narrow ranges on the arm's joints (as in acceleration_loop's e-stop test), the tip
    // released so that the RCM becomes infeasible and the on-path e-stop brakes.
    let chain = chain();
    let mut limits = urdf_limits(&chain);
    for (i, l) in limits.iter_mut().enumerate().take(7) {
        l.position_min = Q0[i] - 0.3;
        l.position_max = Q0[i] + 0.3;
    }
    let cfg = pivot_control::ControllerConfig {
        estop: EstopKind::OnPath,
        synchronized_stop: true,
        tip_infeasible: TipInfeasible::Release,
        null_space_damping_per_s: 20.0,
        ..acceleration_config(AccelerationBoxKind::Extended, 0)
    };
    let (trocar, u, w) = crate::common::port_at_q0(&chain);
    let mut ctl = Controller::new(chain, limits, cfg).unwrap();
    let (mut estops, mut k) = (0, 0);
    assert_steps_allocate_nothing(|q, dq, _| {
        // acceleration_loop's lateral circle: 5 cm, one lap a second.
        let t = k as f64 * 1e-3;
        k += 1;
        let phase = std::f64::consts::TAU * t;
        let v = (u * -phase.sin() + w * phase.cos())
            * (std::f64::consts::TAU * 0.05 * (t / 0.5).min(1.0));
        let twist = Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0);
        let report = ctl.step(q, dq, &trocar, &twist).unwrap();
        estops += usize::from(report.estop);
        q.copy_from_slice(&report.q_command);
        dq.copy_from_slice(&report.dq_command);
        !report.saturated.is_empty()
    });
    assert!(
        estops > 0,
        "the on-path e-stop must be among the steps counted"
    );
}
