//! A controller step allocates nothing after construction, saturating or not.

mod common;

use common::{chain, config, tight_joint_1, urdf_limits, Q0};
use nalgebra::{Point3, Vector6};
use pivot_control::VelocityController;
use pivot_testkit::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn controller_steps_allocate_nothing() {
    let chain = chain();
    let mut limits = urdf_limits(&chain);
    // Saturation and scaling must be among the steps counted.
    tight_joint_1(&mut limits);
    let mut ctl = VelocityController::new(chain, limits, config(0.1)).unwrap();
    let mut q = Q0.to_vec();
    let mut dq = vec![0.0; 9];
    let trocar = Point3::new(0.45, 0.0, 0.35);
    let (saturated, allocations) = CountingAllocator::count(|| {
        let mut saturated = 0;
        for k in 0..3000 {
            let s = (k as f64 * 1e-3).sin() * 0.05;
            let twist = Vector6::new(s, 0.03, -s, 0.0, 0.0, 0.0);
            let report = ctl.step(&q, &dq, &trocar, &twist).unwrap();
            saturated += usize::from(!report.saturated.is_empty());
            q.copy_from_slice(report.q_command);
            dq.copy_from_slice(report.dq);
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
fn acceleration_steps_allocate_nothing() {
    use pivot_control::{AccelerationConfig, AccelerationController};
    use pivot_sns::{AccelerationBoxKind, SolverConfig};
    use pivot_tasks::RcmAccelerationGains;
    let chain = chain();
    let mut limits = urdf_limits(&chain);
    tight_joint_1(&mut limits);
    let config = AccelerationConfig {
        period_s: 1e-3,
        rcm: RcmAccelerationGains {
            kp: 400.0,
            kd: 40.0,
        },
        tip_gain: 1.0,
        tip_accel_gain: 30.0,
        translation_only: false,
        box_kind: AccelerationBoxKind::Extended,
        look_ahead: 5,
        solver: SolverConfig::default(),
        shaft_start: "shaft_start_link".into(),
        shaft_end: "shaft_end_link".into(),
        tip: "tool_tip_link".into(),
    };
    let mut ctl = AccelerationController::new(chain, limits, config).unwrap();
    let mut q = Q0.to_vec();
    let mut dq = vec![0.0; 9];
    let trocar = Point3::new(0.45, 0.0, 0.35);
    let (saturated, allocations) = CountingAllocator::count(|| {
        let mut saturated = 0;
        for k in 0..3000 {
            let s = (k as f64 * 1e-3).sin() * 0.05;
            let twist = Vector6::new(s, 0.03, -s, 0.0, 0.0, 0.0);
            let report = ctl.step(&q, &dq, &trocar, &twist).unwrap();
            saturated += usize::from(!report.saturated.is_empty());
            q.copy_from_slice(report.q_command);
            dq.copy_from_slice(report.dq);
        }
        saturated
    });
    assert_eq!(allocations, 0, "{allocations} allocations in 3000 steps");
    assert!(saturated > 0);
}
