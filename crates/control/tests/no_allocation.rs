//! A controller step allocates nothing after construction, saturating or not.

use nalgebra::{Point3, Vector6};
use pivot_control::{ControllerConfig, VelocityController};
use pivot_kinematics::Chain;
use pivot_sns::{JointLimits, SolverConfig};
use pivot_testkit::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn controller_steps_allocate_nothing() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/gen3_7dof_instrument.urdf"
    );
    let chain = Chain::from_urdf_file(urdf, "base_link", "tool_tip_link").unwrap();
    let mut limits: Vec<JointLimits> = chain
        .joints()
        .iter()
        .map(|j| JointLimits {
            position_min: j.lower,
            position_max: j.upper,
            velocity_max: j.velocity,
            acceleration_max: 5.0,
        })
        .collect();
    // A tight limit on joint 1 so that saturation and scaling are among the steps counted.
    limits[0].position_min = -0.01;
    limits[0].position_max = 0.01;
    limits[0].velocity_max = 0.05;
    let config = ControllerConfig {
        period_s: 1e-3,
        rcm_kp: 50.0,
        rcm_kv: 0.1,
        tip_gain: 1.0,
        translation_only: false,
        braking: true,
        solver: SolverConfig::default(),
        shaft_start: "shaft_start_link".into(),
        shaft_end: "shaft_end_link".into(),
        tip: "tool_tip_link".into(),
    };
    let mut ctl = VelocityController::new(chain, limits, config).unwrap();
    let mut q = vec![0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0];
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
