//! The joint-space dynamics against references derived another way, at seeded random
//! states of both bundled arms (as mink checks every Jacobian by finite differences):
//! - the mass matrix against the kinetic energy ½ Σ mᵢ|vᵢ|² + ½ ωᵢᵀ Iᵢ ωᵢ of the links,
//!   their velocities taken by central differences of the forward kinematics;
//! - the velocity-product forces against Lagrange's equations, b = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q,
//!   by central differences of M;
//! - the gravity forces against the potential energy, g = −∂V/∂q;
//! - one motor step against its defining implicit equation, and a motor held at its largest
//!   force.

use std::path::Path;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use pivot_kinematics::{Chain, RobotDescription};
use pivot_physics::{ArmDynamics, MotorGains};
use pivot_testkit::Rng;

const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

fn model(file: &str) -> RobotDescription {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/robots")
        .join(file);
    RobotDescription::from_urdf_file(&path, "base_link", "tool_tip_link").unwrap()
}

fn random_state(chain: &Chain, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let q = chain
        .joints()
        .iter()
        .map(|j| rng.uniform(j.lower.max(-2.5), j.upper.min(2.5)))
        .collect();
    let dq = (0..chain.dof()).map(|_| rng.uniform(-1.5, 1.5)).collect();
    (q, dq)
}

/// Kinetic energy of the links at q moving with q̇, from poses at q ± ε q̇.
fn kinetic_energy(model: &RobotDescription, q: &[f64], dq: &[f64]) -> f64 {
    let chain = &model.chain;
    let eps = 1e-6;
    let shifted = |s: f64| -> Vec<f64> { q.iter().zip(dq).map(|(a, b)| a + s * eps * b).collect() };
    let (mut plus, mut minus) = (chain.new_data(), chain.new_data());
    chain.forward_kinematics(&shifted(1.0), &mut plus).unwrap();
    chain
        .forward_kinematics(&shifted(-1.0), &mut minus)
        .unwrap();
    let mut energy = 0.0;
    for l in &model.links {
        let Some(m) = &l.inertial else { continue };
        let link = chain.link(&l.name).unwrap();
        let v =
            (plus.point_position(link, &m.com) - minus.point_position(link, &m.com)) / (2.0 * eps);
        let (rp, rm) = (
            plus.link_pose(link).rotation.matrix(),
            minus.link_pose(link).rotation.matrix(),
        );
        // Ṙ Rᵀ is the skew matrix of ω (base frame).
        let r = (rp + rm) / 2.0;
        let w_skew = (rp - rm) / (2.0 * eps) * r.transpose();
        let w = Vector3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
        let inertia: Matrix3<f64> = r * m.inertia * r.transpose();
        energy += 0.5 * m.mass_kg * v.norm_squared() + 0.5 * w.dot(&(inertia * w));
    }
    energy
}

fn potential_energy(model: &RobotDescription, q: &[f64]) -> f64 {
    let chain = &model.chain;
    let mut data = chain.new_data();
    chain.forward_kinematics(q, &mut data).unwrap();
    model
        .links
        .iter()
        .filter_map(|l| {
            let m = l.inertial.as_ref()?;
            let p = data.point_position(chain.link(&l.name)?, &m.com);
            Some(-m.mass_kg * GRAVITY.dot(&p.coords))
        })
        .sum()
}

fn mass_at(dynamics: &mut ArmDynamics, q: &[f64]) -> DMatrix<f64> {
    dynamics.evaluate(q, &vec![0.0; q.len()]).unwrap();
    dynamics.mass_matrix().clone()
}

#[test]
fn mass_matrix_gives_the_links_kinetic_energy() {
    for file in ["gen3_7dof_instrument.urdf", "gen3_6dof_rod.urdf"] {
        let model = model(file);
        let mut dynamics = ArmDynamics::new(&model, GRAVITY);
        let mut rng = Rng::seeded(41);
        for case in 0..40 {
            let (q, dq) = random_state(&model.chain, &mut rng);
            dynamics.evaluate(&q, &dq).unwrap();
            let m = dynamics.mass_matrix();
            let v = DVector::from_column_slice(&dq);
            let from_m = 0.5 * v.dot(&(m * &v));
            let reference = kinetic_energy(&model, &q, &dq);
            assert!(
                (from_m - reference).abs() <= 1e-6 * reference.max(1e-3),
                "{file} case {case}: ½ q̇ᵀMq̇ = {from_m}, links {reference}"
            );
            assert!((m - m.transpose()).amax() == 0.0);
        }
    }
}

#[test]
fn velocity_product_forces_satisfy_lagranges_equations() {
    for file in ["gen3_7dof_instrument.urdf", "gen3_6dof_rod.urdf"] {
        let model = model(file);
        let n = model.chain.dof();
        let mut dynamics = ArmDynamics::new(&model, GRAVITY);
        let mut rng = Rng::seeded(42);
        let eps = 1e-6;
        for case in 0..40 {
            let (q, dq) = random_state(&model.chain, &mut rng);
            let v = DVector::from_column_slice(&dq);
            let along =
                |s: f64| -> Vec<f64> { q.iter().zip(&dq).map(|(a, b)| a + s * eps * b).collect() };
            let m_dot = (mass_at(&mut dynamics, &along(1.0))
                - mass_at(&mut dynamics, &along(-1.0)))
                / (2.0 * eps);
            let mut reference = &m_dot * &v;
            for i in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += eps;
                qm[i] -= eps;
                let ep = v.dot(&(mass_at(&mut dynamics, &qp) * &v));
                let em = v.dot(&(mass_at(&mut dynamics, &qm) * &v));
                reference[i] -= 0.5 * (ep - em) / (2.0 * eps);
            }
            dynamics.evaluate(&q, &dq).unwrap();
            let b = dynamics.velocity_product_forces();
            let err = (b - &reference).amax();
            assert!(
                err <= 1e-6 * reference.amax().max(1e-2),
                "{file} case {case}: b {b} against Lagrange {reference}"
            );
        }
    }
}

#[test]
fn gravity_forces_are_minus_the_potentials_gradient() {
    for file in ["gen3_7dof_instrument.urdf", "gen3_6dof_rod.urdf"] {
        let model = model(file);
        let n = model.chain.dof();
        let mut dynamics = ArmDynamics::new(&model, GRAVITY);
        let mut rng = Rng::seeded(43);
        let eps = 1e-6;
        for case in 0..40 {
            let (q, dq) = random_state(&model.chain, &mut rng);
            dynamics.evaluate(&q, &dq).unwrap();
            for i in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += eps;
                qm[i] -= eps;
                let reference =
                    -(potential_energy(&model, &qp) - potential_energy(&model, &qm)) / (2.0 * eps);
                let got = dynamics.gravity_forces()[i];
                assert!(
                    (got - reference).abs() <= 1e-6 * reference.abs().max(1.0),
                    "{file} case {case} joint {i}: {got} against {reference}"
                );
            }
        }
    }
}

fn gains(n: usize, max_force: f64) -> Vec<MotorGains> {
    vec![
        MotorGains {
            stiffness: 2e4,
            damping: 2e2,
            max_force,
        };
        n
    ]
}

/// The step's velocity solves (M + hD + h²K) q̇⁺ = M q̇ + h (τ + g − b + K (q* − q) + D q̇*)
/// with M, b, g at the step's start, and q⁺ = q + h q̇⁺.
#[test]
fn a_motor_step_solves_its_implicit_equation() {
    let model = model("gen3_7dof_instrument.urdf");
    let n = model.chain.dof();
    let mut dynamics = ArmDynamics::new(&model, GRAVITY);
    let mut rng = Rng::seeded(44);
    let h = 1e-3;
    let g = gains(n, f64::INFINITY);
    for case in 0..40 {
        let (q0, dq0) = random_state(&model.chain, &mut rng);
        let target: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.01, 0.01)).collect();
        let target_dq: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let torque: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        dynamics.evaluate(&q0, &dq0).unwrap();
        let (m, b, grav) = (
            dynamics.mass_matrix().clone(),
            dynamics.velocity_product_forces().clone(),
            dynamics.gravity_forces().clone(),
        );
        let (mut q, mut dq) = (q0.clone(), dq0.clone());
        let report = dynamics
            .step((&mut q, &mut dq), (&target, &target_dq), &g, &torque, h)
            .unwrap();
        assert_eq!(report.saturated, 0);
        let v = DVector::from_column_slice(&dq);
        let mut lhs = &m * &v;
        let mut rhs = &m * DVector::from_column_slice(&dq0);
        for i in 0..n {
            lhs[i] += (h * g[i].damping + h * h * g[i].stiffness) * v[i];
            rhs[i] += h
                * (torque[i] + grav[i] - b[i]
                    + g[i].stiffness * (target[i] - q0[i])
                    + g[i].damping * target_dq[i]);
            assert!((q[i] - (q0[i] + h * dq[i])).abs() < 1e-15);
        }
        assert!(
            (&lhs - &rhs).amax() <= 1e-9 * rhs.amax(),
            "case {case}: residual {}",
            (&lhs - &rhs).amax()
        );
    }
}

/// A motor asked for more than its largest force gives exactly that force, and the other
/// motors follow their implicit law: the forces the step implies, M (q̇⁺ − q̇)/h − g + b,
/// against both.
#[test]
fn a_motor_beyond_its_largest_force_is_held_at_it() {
    let model = model("gen3_7dof_instrument.urdf");
    let n = model.chain.dof();
    let mut dynamics = ArmDynamics::new(&model, GRAVITY);
    let q0 = vec![0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0];
    let (mut q, mut dq) = (q0.clone(), vec![0.0; n]);
    let mut target = q0.clone();
    target[1] += 0.1; // 2e4 × 0.1 = 2000 N m asked of joint 2
    let (h, max) = (1e-3, 50.0);
    let g = gains(n, max);
    let zeros = vec![0.0; n];
    dynamics.evaluate(&q0, &zeros).unwrap();
    let (m, grav) = (
        dynamics.mass_matrix().clone(),
        dynamics.gravity_forces().clone(),
    );
    let report = dynamics
        .step((&mut q, &mut dq), (&target, &zeros), &g, &zeros, h)
        .unwrap();
    assert!(report.saturated >= 1);
    let motor = &m * DVector::from_column_slice(&dq) / h - grav;
    for i in 0..n {
        let law = g[i].stiffness * (target[i] - q0[i] - h * dq[i]) - g[i].damping * dq[i];
        if law.abs() > max {
            assert!(
                (motor[i] - max.copysign(law)).abs() < 1e-6 * max,
                "joint {i}: {} instead of its largest force",
                motor[i]
            );
        } else {
            assert!(
                (motor[i] - law).abs() < 1e-6 * law.abs().max(1.0),
                "joint {i}: {} against its law {law}",
                motor[i]
            );
        }
    }
    let law = g[1].stiffness * (target[1] - q0[1] - h * dq[1]) - g[1].damping * dq[1];
    assert!(
        law > max,
        "joint 2 was asked for {law} N m: it must be held"
    );
}
