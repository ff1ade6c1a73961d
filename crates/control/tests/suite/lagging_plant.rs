//! The acceleration level on a plant that lags its command, as a joint-position servo
//! does: closing the tip's twist gap on the measured joint velocity makes the command
//! chase the lag and leave the command's direction; closing it on the controller's own
//! commanded velocity (the default) keeps the commanded twist on the command.

use crate::common::{acceleration_config, chain, port_at_q0, urdf_limits, Q0, T};
use pivot_control::{Controller, VelocityFeedback};
use pivot_sns::AccelerationBoxKind;

/// The servo's time constant (s): the plant's joint velocity follows the command's as a
/// first-order lag.
const LAG_S: f64 = 0.02;

/// 95th percentile over the run's last 2 s of the angle (deg) between the commanded tip
/// velocity and the tip velocity the command gives (J q̇ command), on a lateral circle of
/// 2 cm at 0.25 laps per second.
fn commanded_off_angle_deg(feedback: VelocityFeedback) -> f64 {
    let chain = chain();
    let (trocar, u, w) = port_at_q0(&chain);
    let config = pivot_control::ControllerConfig {
        velocity_feedback: feedback,
        ..acceleration_config(AccelerationBoxKind::Extended, 0)
    };
    let mut ctl = Controller::new(chain, urdf_limits(&crate::common::chain()), config)
        .expect("a valid controller");
    let (mut q, mut dq) = (Q0.to_vec(), vec![0.0; 9]);
    let mut angles = Vec::new();
    let (r, hz, seconds) = (0.02, 0.25, 3.0);
    for k in 0..(seconds / T).round() as usize {
        let t = k as f64 * T;
        let twist = crate::common::lateral_circle(&u, &w, t, r, hz);
        let rep = ctl.step(&q, &dq, &trocar, &twist).expect("a period");
        if t >= 1.0 {
            let (c, a) = (
                rep.tip_command.fixed_rows::<3>(0).into_owned(),
                rep.tip_twist.fixed_rows::<3>(0).into_owned(),
            );
            angles.push(c.angle(&a).to_degrees());
        }
        for i in 0..9 {
            dq[i] += (rep.dq_command[i] - dq[i]) * (T / LAG_S);
            q[i] += dq[i] * T;
        }
    }
    angles.sort_by(f64::total_cmp);
    angles[angles.len() * 95 / 100]
}

/// Measured: 0.22° on the command, 4.8° on the measurement (a 20 ms lag).
#[test]
fn a_lagging_plant_does_not_turn_the_commanded_tip_velocity() {
    let command = commanded_off_angle_deg(VelocityFeedback::Command);
    let measured = commanded_off_angle_deg(VelocityFeedback::Measured);
    assert!(
        command < 1.0 && measured > 3.0 && measured > 10.0 * command,
        "off the command: {command}° closing on the command, {measured}° on the measurement"
    );
}
