//! The surgical tasks against independent references: central finite differences of the
//! geometry (mink-style, every task Jacobian), closed-form poses, and the chain itself.

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3, Vector6};
use pivot_kinematics::{Chain, ChainData};
use pivot_tasks::{RcmTask, TipTask};
use pivot_testkit::Rng;

fn instrument() -> Chain {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/gen3_7dof_instrument.urdf"
    );
    Chain::from_urdf_file(urdf, "base_link", "tool_tip_link").unwrap()
}

fn random_q(chain: &Chain, rng: &mut Rng) -> Vec<f64> {
    chain
        .joints()
        .iter()
        .map(|j| rng.uniform(j.lower.max(-3.0), j.upper.min(3.0)))
        .collect()
}

/// A trocar near the shaft: a point at fraction λ along it, pushed sideways by up to 5 mm.
fn trocar_near_shaft(chain: &Chain, data: &ChainData, rng: &mut Rng, lambda: f64) -> Point3<f64> {
    let ps = data
        .link_pose(chain.link("shaft_start_link").unwrap())
        .translation
        .vector;
    let pe = data
        .link_pose(chain.link("shaft_end_link").unwrap())
        .translation
        .vector;
    let side = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.003;
    Point3::from(ps + (pe - ps) * lambda + side)
}

#[test]
fn rcm_jacobian_matches_finite_differences_of_the_port_point() {
    let chain = instrument();
    let mut data = chain.new_data();
    let mut task = RcmTask::new(&chain, "shaft_start_link", "shaft_end_link", 1.0, 0.0).unwrap();
    let n = chain.dof();
    let mut rng = Rng::seeded(41);
    let h = 1e-6;
    for case in 0..200 {
        let q = random_q(&chain, &mut rng);
        chain.forward_kinematics(&q, &mut data).unwrap();
        let lambda = rng.uniform(0.1, 0.9);
        let trocar = trocar_near_shaft(&chain, &data, &mut rng, lambda);
        let mut jac = DMatrix::zeros(2, n);
        let mut dx = DVector::zeros(2);
        let st = task.evaluate(&chain, &data, &trocar, &vec![0.0; n], &mut jac, &mut dx);
        // d p_rcm / dq with λ recomputed at each perturbed q, projected on the fixed i, m:
        // λ's own change moves p_rcm along the shaft, which the projection removes.
        for c in 0..n {
            let mut port = |sign: f64| {
                let mut qq = q.clone();
                qq[c] += sign * h;
                chain.forward_kinematics(&qq, &mut data).unwrap();
                task.state(&data, &trocar).p_rcm
            };
            let d = (port(1.0) - port(-1.0)) / (2.0 * h);
            for (row, dir) in [st.i, st.m].iter().enumerate() {
                let fd = dir.dot(&d);
                assert!(
                    (jac[(row, c)] - fd).abs() < 1e-6,
                    "case {case} row {row} joint {c}: {} vs {fd}",
                    jac[(row, c)]
                );
            }
        }
        // Geometry: orthonormal lateral frame, error lateral, target Kp [i m]ᵀ e.
        assert!((st.i.norm() - 1.0).abs() < 1e-12 && (st.m.norm() - 1.0).abs() < 1e-12);
        assert!(
            st.i.dot(&st.m).abs() < 1e-12
                && st.i.dot(&st.axis).abs() < 1e-12
                && st.m.dot(&st.axis).abs() < 1e-12
        );
        assert!(
            st.error.dot(&st.axis).abs() < 1e-12,
            "case {case}: closest point leaves an axial error"
        );
        assert!(
            (dx[0] - st.i.dot(&st.error)).abs() < 1e-15
                && (dx[1] - st.m.dot(&st.error)).abs() < 1e-15
        );
        assert!(st.error.norm() <= 0.003 * 6.0);
    }
}

#[test]
fn rcm_derivative_term_is_the_negated_lateral_port_velocity() {
    let chain = instrument();
    let mut data = chain.new_data();
    let (kp, kv) = (2.5, 0.3);
    let mut task = RcmTask::new(&chain, "shaft_start_link", "shaft_end_link", kp, kv).unwrap();
    let n = chain.dof();
    let mut rng = Rng::seeded(43);
    for _ in 0..100 {
        let q = random_q(&chain, &mut rng);
        let dq: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        chain.forward_kinematics(&q, &mut data).unwrap();
        let trocar = trocar_near_shaft(&chain, &data, &mut rng, 0.5);
        let (mut jac, mut dx) = (DMatrix::zeros(2, n), DVector::zeros(2));
        let st = task.evaluate(&chain, &data, &trocar, &dq, &mut jac, &mut dx);
        // ė_rcm by differencing the error along q̇ (still trocar), projected.
        let h = 1e-6;
        let mut err = |sign: f64| {
            let qq: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + sign * h * b).collect();
            chain.forward_kinematics(&qq, &mut data).unwrap();
            task.state(&data, &trocar).error
        };
        let e_dot = (err(1.0) - err(-1.0)) / (2.0 * h);
        for (row, dir) in [st.i, st.m].iter().enumerate() {
            let want = kp * dir.dot(&st.error) + kv * dir.dot(&e_dot);
            assert!(
                (dx[row] - want).abs() < 1e-6,
                "row {row}: {} vs {want}",
                dx[row]
            );
        }
    }
}

#[test]
fn rcm_state_in_closed_form_for_the_upright_arm() {
    // At q = 0 the instrument points straight up: shaft from z = 1.23738 to z = 1.63738
    // at (0, −0.02485).
    let chain = instrument();
    let mut data = chain.new_data();
    chain.forward_kinematics(&[0.0; 9], &mut data).unwrap();
    let task = RcmTask::new(&chain, "shaft_start_link", "shaft_end_link", 1.0, 0.0).unwrap();
    let z0 = data
        .link_pose(chain.link("shaft_start_link").unwrap())
        .translation
        .z;
    let trocar = Point3::new(0.002, -0.0248501 - 0.001, z0 + 0.1);
    let st = task.state(&data, &trocar);
    assert!((st.lambda - 0.25).abs() < 1e-9, "{st:?}");
    assert!(
        (st.error - Vector3::new(0.002, -0.001, 0.0)).norm() < 1e-6,
        "{:?}",
        st.error
    );
    assert!((st.depth - 0.3).abs() < 1e-9);
    // Beyond either end λ saturates.
    assert_eq!(
        task.state(&data, &Point3::new(0.0, 0.0, z0 - 1.0)).lambda,
        0.0
    );
    assert_eq!(
        task.state(&data, &Point3::new(0.0, 0.0, z0 + 5.0)).lambda,
        1.0
    );
}

#[test]
fn tip_task_is_the_chain_tip_jacobian_and_the_scaled_input() {
    let chain = instrument();
    let mut data = chain.new_data();
    let n = chain.dof();
    let mut rng = Rng::seeded(47);
    for translation_only in [false, true] {
        let mut task = TipTask::new(&chain, "tool_tip_link", translation_only, 0.5).unwrap();
        let q = random_q(&chain, &mut rng);
        chain.forward_kinematics(&q, &mut data).unwrap();
        let rows = task.rows();
        let (mut jac, mut dx) = (DMatrix::zeros(rows, n), DVector::zeros(rows));
        let input = Vector6::new(0.01, -0.02, 0.03, 0.1, 0.2, -0.3);
        task.evaluate(&chain, &data, &input, &mut jac, &mut dx);
        let mut reference = Matrix6xX::zeros(n);
        chain.point_jacobian(&data, chain.tip(), &Point3::origin(), &mut reference);
        for r in 0..rows {
            assert_eq!(dx[r], 0.5 * input[r]);
            for c in 0..n {
                assert_eq!(jac[(r, c)], reference[(r, c)]);
            }
        }
        let dq: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let achieved = task.achieved(&dq);
        let want = &reference * DVector::from_column_slice(&dq);
        assert!((achieved - Vector6::from_iterator(want.iter().copied())).amax() < 1e-14);
    }
    assert!(TipTask::new(&chain, "gripper_link", false, 1.0)
        .unwrap_err()
        .to_string()
        .contains("gripper_link"));
}

/// The acceleration forms: J q̈ − bias is the time derivative of J q̇ along
/// q(t) = q + q̇ t + ½ q̈ t² (central differences; λ and the lateral frame held), and the
/// targets are the stated PD laws.
#[test]
fn acceleration_tasks_bias_is_the_derivative_of_the_task_velocity() {
    use pivot_tasks::RcmAccelerationGains;
    let chain = instrument();
    let n = chain.dof();
    let mut data = chain.new_data();
    let mut rcm = RcmTask::new(&chain, "shaft_start_link", "shaft_end_link", 3.0, 0.2).unwrap();
    let mut tip = TipTask::new(&chain, "tool_tip_link", false, 1.0).unwrap();
    let (start, end) = (
        chain.link("shaft_start_link").unwrap(),
        chain.link("shaft_end_link").unwrap(),
    );
    let mut rng = Rng::seeded(43);
    let h = 1e-5;
    for _ in 0..100 {
        let q = random_q(&chain, &mut rng);
        let dq: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let ddq: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        chain.forward_kinematics(&q, &mut data).unwrap();
        let lambda = rng.uniform(0.2, 0.8);
        let trocar = trocar_near_shaft(&chain, &data, &mut rng, lambda);
        let gains = RcmAccelerationGains { kp: 40.0, kd: 9.0 };
        let (mut jr, mut xr, mut br) = (DMatrix::zeros(2, n), DVector::zeros(2), DVector::zeros(2));
        let st = rcm
            .evaluate_acceleration(
                &chain,
                &data,
                &trocar,
                &dq,
                gains,
                rows(&mut jr, &mut xr, &mut br),
            )
            .unwrap();
        let (mut jt, mut xt, mut bt) = (DMatrix::zeros(6, n), DVector::zeros(6), DVector::zeros(6));
        let input = Vector6::new(0.01, -0.02, 0.03, 0.1, 0.0, -0.1);
        tip.evaluate_acceleration(
            &chain,
            &data,
            &input,
            &dq,
            7.0,
            rows(&mut jt, &mut xt, &mut bt),
        )
        .unwrap();
        let ddq_v = DVector::from_column_slice(&ddq);
        let dq_v = DVector::from_column_slice(&dq);
        // Velocities of the port point (λ held), projected on i, m, and of the tip.
        let velocities = |t: f64| {
            let qt: Vec<f64> = (0..n)
                .map(|i| q[i] + dq[i] * t + 0.5 * ddq[i] * t * t)
                .collect();
            let dqt = DVector::from_fn(n, |i, _| dq[i] + ddq[i] * t);
            let mut d = chain.new_data();
            chain.forward_kinematics(&qt, &mut d).unwrap();
            let mut js = Matrix6xX::zeros(n);
            let mut je = Matrix6xX::zeros(n);
            chain.point_jacobian(&d, start, &Point3::origin(), &mut js);
            chain.point_jacobian(&d, end, &Point3::origin(), &mut je);
            let v = ((&je * &dqt) * st.lambda + (&js * &dqt) * (1.0 - st.lambda))
                .fixed_rows::<3>(0)
                .into_owned();
            let mut jtip = Matrix6xX::zeros(n);
            chain.point_jacobian(
                &d,
                chain.link("tool_tip_link").unwrap(),
                &Point3::origin(),
                &mut jtip,
            );
            (Vector3::new(st.i.dot(&v), st.m.dot(&v), 0.0), &jtip * &dqt)
        };
        let (rp, tp) = velocities(h);
        let (rm, tm) = velocities(-h);
        let rcm_fd = (rp - rm) / (2.0 * h);
        let tip_fd = (tp - tm) / (2.0 * h);
        let rcm_model = &jr * &ddq_v - &br;
        let tip_model = &jt * &ddq_v - &bt;
        for r in 0..2 {
            assert!(
                (rcm_fd[r] - rcm_model[r]).abs() < 1e-6,
                "rcm row {r}: {} vs {}",
                rcm_fd[r],
                rcm_model[r]
            );
        }
        assert!(
            (tip_fd - &tip_model).amax() < 1e-6,
            "tip: {tip_fd} vs {tip_model}"
        );
        // Targets: the PD laws.
        let lateral = &jr * &dq_v;
        for (r, dir) in [st.i, st.m].iter().enumerate() {
            let want = 40.0 * dir.dot(&st.error) - 9.0 * lateral[r];
            assert!((xr[r] - want).abs() < 1e-12 * (1.0 + want.abs()));
        }
        let want = (input - &jt * &dq_v) * 7.0;
        assert!((xt - want).amax() < 1e-12);
    }
}

fn rows<'a>(
    jacobian: &'a mut DMatrix<f64>,
    target: &'a mut DVector<f64>,
    bias: &'a mut DVector<f64>,
) -> pivot_tasks::BiasedRows<'a> {
    pivot_tasks::BiasedRows {
        jacobian,
        target,
        bias,
    }
}
