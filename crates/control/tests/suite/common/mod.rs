//! The robot, limits and controller settings shared by the controller tests.
#![allow(dead_code)]

use pivot_control::{ControllerConfig, EstopKind, TipInfeasible, VelocityFeedback};
use pivot_kinematics::Chain;
use pivot_sns::{AccelerationBoxKind, JointLimits};

pub const T: f64 = 1e-3;

/// A bent, working posture with the instrument pointing forward and down.
pub const Q0: [f64; 9] = [0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0];

pub fn chain() -> Chain {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/gen3_7dof_instrument.urdf"
    );
    Chain::from_urdf_file(urdf, "base_link", "tool_tip_link").unwrap()
}

/// The URDF's position and speed limits, with 5 rad/s² on the large joints, 10 on the rest.
pub fn urdf_limits(chain: &Chain) -> Vec<JointLimits> {
    chain
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| JointLimits {
            position_min: j.lower,
            position_max: j.upper,
            velocity_max: j.velocity,
            acceleration_max: if i < 4 { 5.0 } else { 10.0 },
        })
        .collect()
}

/// Joint 1 held within ±0.01 rad at 0.05 rad/s: the paper's kind of user-defined limit.
pub fn tight_joint_1(limits: &mut [JointLimits]) {
    limits[0].position_min = -0.01;
    limits[0].position_max = 0.01;
    limits[0].velocity_max = 0.05;
}

/// The paper's velocity level on pivot's defaults: K_p = 50/s, no error filter, the
/// braking terms but no acceleration window, no synchronized stop, no damping level, and
/// an infeasible tip dropped.
pub fn config(rcm_kv: f64) -> ControllerConfig {
    ControllerConfig {
        rcm_kp: 50.0,
        rcm_kv,
        rcm_error_filter_s: Some(0.0),
        tip_stop_distance_m: 0.0,
        acceleration_window: false,
        synchronized_stop: false,
        tip_infeasible: TipInfeasible::Release,
        null_space_damping_per_s: 0.0,
        ..ControllerConfig::default()
    }
}

/// The paper's acceleration level on pivot's defaults: K_a = 30/s on the measured
/// velocity, the per-joint e-stop, no synchronized stop, no damping level, an infeasible
/// tip dropped.
pub fn acceleration_config(box_kind: AccelerationBoxKind, look_ahead: usize) -> ControllerConfig {
    ControllerConfig {
        tip_accel_gain: Some(30.0),
        tip_stop_distance_m: 0.0,
        acceleration_box: box_kind,
        look_ahead,
        estop: EstopKind::PerJoint,
        synchronized_stop: false,
        tip_infeasible: TipInfeasible::Release,
        velocity_feedback: VelocityFeedback::Measured,
        null_space_damping_per_s: 0.0,
        ..ControllerConfig::acceleration()
    }
}

/// The trocar 0.1 m up the shaft from its end at `Q0`, and two unit vectors across the
/// shaft (for lateral circles).
#[allow(dead_code)]
pub fn port_at_q0(
    chain: &Chain,
) -> (
    nalgebra::Point3<f64>,
    nalgebra::Vector3<f64>,
    nalgebra::Vector3<f64>,
) {
    let mut data = chain.new_data();
    chain.forward_kinematics(&Q0, &mut data).unwrap();
    let origin = |name: &str| data.link_pose(chain.link(name).unwrap()).translation.vector;
    let (ps, pe) = (origin("shaft_start_link"), origin("shaft_end_link"));
    let axis = (pe - ps).normalize();
    let u = axis.cross(&nalgebra::Vector3::z()).normalize();
    let w = axis.cross(&u);
    (nalgebra::Point3::from(pe - axis * 0.1), u, w)
}

/// The tip twist (linear only) at `t_s` of a lateral circle of radius `r_m` in the plane of
/// `u` and `w`, `hz` laps per second, its speed ramped up over the first 0.5 s.
#[allow(dead_code)]
pub fn lateral_circle(
    u: &nalgebra::Vector3<f64>,
    w: &nalgebra::Vector3<f64>,
    t_s: f64,
    r_m: f64,
    hz: f64,
) -> nalgebra::Vector6<f64> {
    let phase = std::f64::consts::TAU * hz * t_s;
    let ramp = (t_s / 0.5).min(1.0);
    let v = (u * -phase.sin() + w * phase.cos()) * (std::f64::consts::TAU * hz * r_m * ramp);
    nalgebra::Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0)
}
