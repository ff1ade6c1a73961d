//! Both levels' step reports mean the same thing by `tip_command` and `tip_twist`: the
//! twist asked of the tip (K'_p × input, angular part dropped when only translation is
//! tracked) and the twist the velocity command gives it at the measured q, checked
//! against a central finite difference of the tip's position along that command.

use crate::common::{acceleration_config, chain, config, port_at_q0, urdf_limits, Q0};
use nalgebra::{Vector3, Vector6};
use pivot_control::Controller;
use pivot_kinematics::Chain;
use pivot_sns::AccelerationBoxKind;

/// d/dh of the tip's position at q + h·dq, by central differences (m/s).
fn tip_velocity_by_differences(chain: &Chain, q: &[f64], dq: &[f64]) -> Vector3<f64> {
    let tip = chain.link("tool_tip_link").unwrap();
    let mut data = chain.new_data();
    let h = 1e-6;
    let mut at = |sign: f64| {
        let x: Vec<f64> = q.iter().zip(dq).map(|(q, v)| q + sign * h * v).collect();
        chain.forward_kinematics(&x, &mut data).unwrap();
        data.link_pose(tip).translation.vector
    };
    (at(1.0) - at(-1.0)) / (2.0 * h)
}

fn input(k: usize) -> Vector6<f64> {
    let t = k as f64 * 1e-3;
    Vector6::new(0.01 * t.cos(), 0.005, -0.004 * t, 0.2, -0.1, 0.05)
}

/// K'_p = 0.7 times the input, without its angular part when only translation is tracked.
fn gained(x: Vector6<f64>, translation_only: bool) -> Vector6<f64> {
    let mut expected = x * 0.7;
    if translation_only {
        expected.fixed_rows_mut::<3>(3).fill(0.0);
    }
    expected
}

fn check(tip_command: Vector6<f64>, expected: Vector6<f64>, twist: Vector6<f64>, fd: Vector3<f64>) {
    assert!(
        (tip_command - expected).amax() < 1e-15,
        "{tip_command} vs {expected}"
    );
    let err = (twist.fixed_rows::<3>(0) - fd).amax();
    // Central differences with h = 1e-6 carry about 1e-10 of rounding.
    assert!(
        err < 1e-9 + 1e-6 * fd.amax(),
        "tip twist {twist} vs differences {fd}"
    );
}

#[test]
fn velocity_level_reports_the_gained_command_and_the_commands_tip_twist() {
    let chain = chain();
    let (trocar, _, _) = port_at_q0(&chain);
    for translation_only in [false, true] {
        let mut cfg = config(0.0);
        cfg.tip_gain = 0.7;
        cfg.translation_only = translation_only;
        let mut ctl = Controller::new(chain.clone(), urdf_limits(&chain), cfg).unwrap();
        let (mut q, dq) = (Q0.to_vec(), vec![0.0; 9]);
        for k in 0..50 {
            let x = input(k);
            let r = ctl.step(&q, &dq, &trocar, &x).unwrap();
            let expected = gained(x, translation_only);
            let fd = tip_velocity_by_differences(&chain, &q, &r.dq_command);
            check(r.tip_command, expected, r.tip_twist, fd);
            // Measured a little off the command, so "at the measured q" is what is checked.
            q = r.q_command.iter().map(|v| v + 1e-4).collect();
        }
    }
}

#[test]
fn acceleration_level_reports_the_same_two_twists() {
    let chain = chain();
    let (trocar, _, _) = port_at_q0(&chain);
    for translation_only in [false, true] {
        let mut cfg = acceleration_config(AccelerationBoxKind::Extended, 0);
        cfg.tip_gain = 0.7;
        cfg.translation_only = translation_only;
        let mut ctl = Controller::new(chain.clone(), urdf_limits(&chain), cfg).unwrap();
        let (mut q, mut dq) = (Q0.to_vec(), vec![0.0; 9]);
        for k in 0..50 {
            let x = input(k);
            let r = ctl.step(&q, &dq, &trocar, &x).unwrap();
            let expected = gained(x, translation_only);
            // The velocity the period's acceleration reaches, not the measured one.
            let fd = tip_velocity_by_differences(&chain, &q, &r.dq_command);
            check(r.tip_command, expected, r.tip_twist, fd);
            assert!(k == 0 || r.dq_command.iter().zip(&dq).any(|(a, b)| a != b));
            q = r.q_command.iter().map(|v| v + 1e-4).collect();
            dq = r.dq_command.to_vec();
        }
    }
}
