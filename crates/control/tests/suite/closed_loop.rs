//! The controller in closed loop with an ideal plant (measured = commanded): the RCM holds,
//! the tip follows the input, and no command ever passes a limit — also when a tight
//! user-defined limit forces saturation.

use crate::common::{chain, config, tight_joint_1, urdf_limits, Q0, T};
use nalgebra::{Point3, Vector3, Vector6};
use pivot_control::Controller;
use pivot_sns::{JointLimits, TaskStatus};

struct Run {
    max_rcm_error: f64,
    max_tip_error: f64,
    saturated_periods: usize,
    scaled_periods: usize,
}

/// Runs `seconds` of a circle of `radius` (m) at `hz` in the plane orthogonal to the
/// shaft, with the trocar 0.1 m up the shaft from its end.
fn run(limits: Vec<JointLimits>, seconds: f64, radius: f64, hz: f64) -> Run {
    let chain = chain();
    let mut data = chain.new_data();
    chain.forward_kinematics(&Q0, &mut data).unwrap();
    let ps = data
        .link_pose(chain.link("shaft_start_link").unwrap())
        .translation
        .vector;
    let pe = data
        .link_pose(chain.link("shaft_end_link").unwrap())
        .translation
        .vector;
    let axis = (pe - ps).normalize();
    let trocar = Point3::from(pe - axis * 0.1);
    let u = axis.cross(&Vector3::z()).normalize();
    let w = axis.cross(&u);
    let check = limits.clone();
    let mut ctl = Controller::new(chain, limits, config(0.0)).unwrap();
    let (mut q, mut dq) = (Q0.to_vec(), vec![0.0; 9]);
    let mut out = Run {
        max_rcm_error: 0.0,
        max_tip_error: 0.0,
        saturated_periods: 0,
        scaled_periods: 0,
    };
    let steps = (seconds / T).round() as usize;
    for k in 0..steps {
        let t = k as f64 * T;
        let phase = std::f64::consts::TAU * hz * t;
        let speed = std::f64::consts::TAU * hz * radius;
        let v = (u * -phase.sin() + w * phase.cos()) * speed;
        let twist = Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0);
        let report = ctl.step(&q, &dq, &trocar, &twist).unwrap();
        for (i, l) in check.iter().enumerate().take(9) {
            assert!(
                report.q_command[i] >= l.position_min - 1e-9
                    && report.q_command[i] <= l.position_max + 1e-9,
                "t = {t}: joint {i} commanded to {} beyond [{}, {}]",
                report.q_command[i],
                l.position_min,
                l.position_max
            );
            assert!(
                report.dq_command[i].abs() <= l.velocity_max + 1e-12,
                "t = {t}: joint {i} speed {}",
                report.dq_command[i]
            );
        }
        assert_eq!(report.crossed, 0);
        out.max_rcm_error = out.max_rcm_error.max(report.rcm.error.norm());
        out.saturated_periods += usize::from(!report.saturated.is_empty());
        out.scaled_periods += usize::from(matches!(report.tasks[1].status, TaskStatus::Scaled(_)));
        let met = report.tasks.iter().all(|r| r.status == TaskStatus::Met);
        q.copy_from_slice(&report.q_command);
        dq.copy_from_slice(&report.dq_command);
        if met {
            out.max_tip_error = out.max_tip_error.max((report.tip_twist - twist).amax());
        }
    }
    out
}

#[test]
fn rcm_holds_and_the_tip_tracks_a_circle() {
    let limits = urdf_limits(&chain());
    let r = run(limits, 4.0, 0.02, 0.25);
    println!(
        "free: max RCM error {:e} m, max tip twist error {:e}, saturated periods {}",
        r.max_rcm_error, r.max_tip_error, r.saturated_periods
    );
    assert!(
        r.max_rcm_error < 1e-5,
        "RCM error reached {:e} m",
        r.max_rcm_error
    );
    assert!(
        r.max_tip_error < 1e-9,
        "tip twist error {:e}",
        r.max_tip_error
    );
    assert_eq!(
        r.saturated_periods, 0,
        "the free run must not touch a limit"
    );
}

#[test]
fn a_tight_user_limit_saturates_a_joint_but_no_limit_is_crossed() {
    let mut limits = urdf_limits(&chain());
    tight_joint_1(&mut limits);
    let r = run(limits, 4.0, 0.03, 0.25);
    println!(
        "limited: max RCM error {:e} m, saturated periods {}, tip scaled periods {}",
        r.max_rcm_error, r.saturated_periods, r.scaled_periods
    );
    assert!(
        r.saturated_periods > 1000,
        "only {} saturated periods",
        r.saturated_periods
    );
    assert!(
        r.scaled_periods > 0,
        "the limit should force the tip task to scale at times"
    );
    // The RCM task keeps priority while the tip task gives way.
    assert!(
        r.max_rcm_error < 1e-4,
        "RCM error reached {:e} m",
        r.max_rcm_error
    );
}
