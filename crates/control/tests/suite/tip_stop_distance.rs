//! The cap on the tip's stopping distance (`tip_stop_distance_m`, issue 13), both levels, in
//! closed loop with an ideal plant on joints with small acceleration limits: a fast lateral
//! circle asks for more speed than the joints can stop within the cap. Recomputed each
//! period from the command (independently of the controller's own estimate): the distance
//! the tip travels in the synchronized stop of the command, |J q̇| · maxᵢ(|q̇ᵢ|/Aᵢ) / 2.

use crate::common::{acceleration_config, chain, config, port_at_q0, urdf_limits, Q0, T};
use nalgebra::Vector6;
use pivot_control::{Controller, EstopKind, TipInfeasible};
use pivot_sns::{AccelerationBoxKind, JointLimits, TaskStatus};

const CAP_M: f64 = 1e-3;
const SECONDS: f64 = 3.0;

/// The URDF's limits with every joint at 0.5 rad/s².
fn gentle_limits() -> Vec<JointLimits> {
    let mut l = urdf_limits(&chain());
    l.iter_mut().for_each(|l| l.acceleration_max = 0.5);
    l
}

/// The circle's input twist at time `t`: 2 cm radius, one lap in 2 s (63 mm/s).
fn circle(t: f64, u: &nalgebra::Vector3<f64>, w: &nalgebra::Vector3<f64>) -> Vector6<f64> {
    let hz = 0.5;
    let phase = std::f64::consts::TAU * hz * t;
    let v = (u * -phase.sin() + w * phase.cos()) * (std::f64::consts::TAU * hz * 0.02);
    Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0)
}

/// The synchronized stopping distance (m) of a command with tip twist `tip` and joint
/// velocity `dq`.
fn stop_distance(limits: &[JointLimits], dq: &[f64], tip: &Vector6<f64>) -> f64 {
    let stop_s = limits
        .iter()
        .zip(dq)
        .map(|(l, v)| v.abs() / l.acceleration_max)
        .fold(0.0, f64::max);
    tip.fixed_rows::<3>(0).norm() * stop_s / 2.0
}

#[derive(Debug, Default)]
struct Run {
    max_distance_m: f64,
    /// Periods whose tip task is scaled (or met) with the tip moving off its command's
    /// direction by more than 10°.
    off_direction: usize,
    scaled: usize,
    fastest_m_s: f64,
    estops: usize,
}

impl Run {
    fn add(&mut self, d: f64, status: TaskStatus, cmd: &Vector6<f64>, ach: &Vector6<f64>) {
        self.max_distance_m = self.max_distance_m.max(d);
        let (c, a) = (cmd.fixed_rows::<3>(0), ach.fixed_rows::<3>(0));
        self.fastest_m_s = self.fastest_m_s.max(a.norm());
        if a.norm() > 1e-3 && c.angle(&a).to_degrees() > 10.0 {
            self.off_direction += 1;
        }
        self.scaled += usize::from(matches!(status, TaskStatus::Scaled(_)));
    }
}

/// What one closed-loop period reports, owned so both levels' reports fit.
struct Period {
    q_command: Vec<f64>,
    dq: Vec<f64>,
    tip_status: TaskStatus,
    tip_command: Vector6<f64>,
    tip_twist: Vector6<f64>,
    estop: bool,
}

/// [`SECONDS`] of the circle with an ideal plant (measured = commanded) through `step`
/// (readings and input twist in, the period out), the stopping distance recomputed each
/// period.
fn closed_loop(
    limits: &[JointLimits],
    mut step: impl FnMut(&[f64], &[f64], &Vector6<f64>) -> Period,
) -> Run {
    let (_, u, w) = port_at_q0(&chain());
    let (mut q, mut dq) = (Q0.to_vec(), vec![0.0; Q0.len()]);
    let mut out = Run::default();
    for k in 0..(SECONDS / T).round() as usize {
        let p = step(&q, &dq, &circle(k as f64 * T, &u, &w));
        out.estops += usize::from(p.estop);
        let d = stop_distance(limits, &p.dq, &p.tip_twist);
        out.add(d, p.tip_status, &p.tip_command, &p.tip_twist);
        q.copy_from_slice(&p.q_command);
        dq.copy_from_slice(&p.dq);
    }
    out
}

fn velocity_run(cap_m: f64) -> Run {
    let chain = chain();
    let (trocar, _, _) = port_at_q0(&chain);
    let limits = gentle_limits();
    let mut cfg = config(0.0);
    cfg.rcm_kp = 10.0;
    cfg.acceleration_window = true;
    cfg.synchronized_stop = true;
    cfg.tip_infeasible = TipInfeasible::Stop;
    cfg.tip_stop_distance_m = cap_m;
    let mut ctl = Controller::new(chain, limits.clone(), cfg).unwrap();
    closed_loop(&limits, |q, dq, twist| {
        let r = ctl.step(q, dq, &trocar, twist).unwrap();
        Period {
            q_command: r.q_command.to_vec(),
            dq: r.dq_command.to_vec(),
            tip_status: r.tasks[1].status,
            tip_command: r.tip_command,
            tip_twist: r.tip_twist,
            estop: false,
        }
    })
}

fn acceleration_run(cap_m: f64) -> Run {
    let chain = chain();
    let (trocar, _, _) = port_at_q0(&chain);
    let limits = gentle_limits();
    let mut cfg = acceleration_config(AccelerationBoxKind::Extended, 0);
    cfg.synchronized_stop = true;
    cfg.estop = EstopKind::OnPath;
    cfg.tip_infeasible = TipInfeasible::Stop;
    cfg.tip_stop_distance_m = cap_m;
    let mut ctl = Controller::new(chain, limits.clone(), cfg).unwrap();
    closed_loop(&limits, |q, dq, twist| {
        let r = ctl.step(q, dq, &trocar, twist).unwrap();
        Period {
            q_command: r.q_command.to_vec(),
            dq: r.dq_command.to_vec(),
            tip_status: r.tasks[1].status,
            tip_command: r.tip_command,
            tip_twist: r.tip_twist,
            estop: r.estop,
        }
    })
}

/// Uncapped, the circle drives the tip to a stopping distance several times the cap; capped,
/// it never needs more than the cap (plus the one period by which the cap lags the speed)
/// and is scaled down along its direction rather than sent elsewhere.
#[test]
fn the_tip_never_needs_further_than_the_cap_to_stop_at_velocity_level() {
    let free = velocity_run(0.0);
    let capped = velocity_run(CAP_M);
    assert!(free.max_distance_m > 3.0 * CAP_M, "uncapped: {free:?}");
    assert!(
        capped.max_distance_m <= CAP_M * 1.02,
        "capped: {capped:?} (uncapped {free:?})"
    );
    assert!(capped.scaled > 1000 && capped.fastest_m_s < free.fastest_m_s);
    assert!(capped.off_direction <= free.off_direction, "{capped:?}");
}

#[test]
fn the_tip_never_needs_further_than_the_cap_to_stop_at_acceleration_level() {
    let free = acceleration_run(0.0);
    let capped = acceleration_run(CAP_M);
    assert!(free.max_distance_m > 3.0 * CAP_M, "uncapped: {free:?}");
    assert!(
        capped.max_distance_m <= CAP_M * 1.02,
        "capped: {capped:?} (uncapped {free:?})"
    );
    assert!(capped.scaled > 1000 && capped.fastest_m_s < free.fastest_m_s);
    assert_eq!(capped.estops, 0, "{capped:?}");
}
