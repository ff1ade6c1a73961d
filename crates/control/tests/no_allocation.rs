//! A controller step allocates nothing after construction, saturating or not, at either
//! level (the acceleration level with its look-ahead on).

mod common;

use common::{acceleration_config, chain, config, tight_joint_1, urdf_limits, Q0};
use nalgebra::{Point3, Vector6};
use pivot_control::{AccelerationController, VelocityController};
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
    let mut ctl = VelocityController::new(chain, limits, config(0.1)).unwrap();
    assert_steps_allocate_nothing(|q, dq, twist| {
        let report = ctl.step(q, dq, &TROCAR, twist).unwrap();
        q.copy_from_slice(report.q_command);
        dq.copy_from_slice(report.dq);
        !report.saturated.is_empty()
    });
}

#[test]
fn acceleration_steps_allocate_nothing() {
    let (chain, limits) = tight_limits();
    let config = acceleration_config(AccelerationBoxKind::Extended, 5);
    let mut ctl = AccelerationController::new(chain, limits, config).unwrap();
    assert_steps_allocate_nothing(|q, dq, twist| {
        let report = ctl.step(q, dq, &TROCAR, twist).unwrap();
        q.copy_from_slice(report.q_command);
        dq.copy_from_slice(report.dq);
        !report.saturated.is_empty()
    });
}
