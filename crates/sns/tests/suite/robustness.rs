//! Degenerate input gives a bounded answer inside the box, never NaN or a panic;
//! non-finite input is refused with an error naming the entry. In debug builds (CI's
//! test profile) the solver also asserts that each level's answer and the final one were
//! in the box *before* their clamps: case 28 of the rank-deficient family had a level
//! answer 0.025 rad/s below a box [0.1, 0.2], hidden by the clamp, until the scale window
//! was checked in joint space (`Workspace::scale`).

use nalgebra::{DMatrix, DVector};
use pivot_sns::{SnsError, Solver, Task, TaskStatus};
use pivot_testkit::Rng;

fn check_bounded(
    solver: &mut Solver,
    jacobians: &[DMatrix<f64>],
    targets: &[DVector<f64>],
    lo: &[f64],
    hi: &[f64],
) {
    let tasks: Vec<Task> = jacobians
        .iter()
        .zip(targets)
        .map(|(j, dx)| Task::new(j, dx))
        .collect();
    let sol = solver.solve(&tasks, lo, hi).unwrap();
    for i in 0..lo.len() {
        assert!(
            sol.dq[i].is_finite() && sol.dq[i] >= lo[i] && sol.dq[i] <= hi[i],
            "joint {i}: {}",
            sol.dq[i]
        );
    }
    for t in &sol.tasks {
        assert!(t.scale.is_finite() && t.residual.is_finite(), "{t:?}");
    }
}

#[test]
fn rank_deficient_zero_and_huge_jacobians_stay_bounded() {
    let mut rng = Rng::seeded(17);
    let mut solver = Solver::default();
    for case in 0..3000 {
        let n = 3 + rng.below(10);
        let m = 1 + rng.below(6);
        let kind = case % 6;
        let mut j = rng.gaussian_matrix(m, n);
        match kind {
            0 => j.fill(0.0),
            1 => {
                // Repeated rows: rank 1.
                let row = j.row(0).into_owned();
                for r in 0..m {
                    j.set_row(r, &row);
                }
            }
            2 => j *= 1e12,
            3 => j *= 1e-13,
            4 => {
                // Singular values spread over twelve decades.
                let sigma: Vec<f64> = (0..m.min(n)).map(|k| 10f64.powi(-(k as i32) * 3)).collect();
                j = rng.matrix_with_singular_values(m.min(n), n, &sigma);
            }
            _ => {}
        }
        let m = j.nrows();
        let dx = DVector::from_fn(m, |_, _| rng.normal() * 10f64.powf(rng.uniform(-6.0, 9.0)));
        // A second task that repeats the first one's rows with other targets.
        let j2 = j.clone();
        let dx2 = DVector::from_fn(m, |_, _| rng.normal());
        let mut lo: Vec<f64> = (0..n).map(|_| -rng.uniform(0.0, 1.0)).collect();
        let mut hi: Vec<f64> = (0..n).map(|_| rng.uniform(0.0, 1.0)).collect();
        if case % 7 == 0 {
            // Locked joints and a box that excludes zero.
            lo[0] = 0.3;
            hi[0] = 0.3;
            lo[n - 1] = 0.1;
            hi[n - 1] = 0.2;
        }
        check_bounded(&mut solver, &[j, j2], &[dx, dx2], &lo, &hi);
    }
}

#[test]
fn a_task_that_conflicts_with_the_one_above_is_reported_with_its_residual() {
    let mut rng = Rng::seeded(23);
    let mut solver = Solver::default();
    for case in 0..500 {
        let n = 7;
        let j1 = rng.well_conditioned(2, n, 0.5, 1.5);
        // Task 2 asks for the first row of task 1 to move differently: a pure conflict.
        let mut j2 = rng.well_conditioned(3, n, 0.5, 1.5);
        j2.set_row(0, &j1.row(0));
        let dx1 = DVector::from_vec(vec![0.01, -0.02]);
        let dx2 = DVector::from_vec(vec![0.05, 0.01, 0.0]);
        let tasks = [Task::new(&j1, &dx1), Task::new(&j2, &dx2)];
        let sol = solver.solve(&tasks, &[-10.0; 7], &[10.0; 7]).unwrap();
        assert_eq!(sol.tasks[0].status, TaskStatus::Met, "case {case}");
        let t2 = sol.tasks[1];
        assert_eq!(t2.status, TaskStatus::Conflict, "case {case}: {t2:?}");
        // The conflicting row cannot move: its residual is exactly the asked-for change.
        assert!(
            (t2.residual - 0.04).abs() < 1e-9,
            "case {case}: residual {}",
            t2.residual
        );
    }
}

#[test]
fn more_task_rows_than_free_joints_is_a_conflict_not_met() {
    let mut rng = Rng::seeded(29);
    let mut solver = Solver::default();
    for _ in 0..300 {
        let j1 = rng.well_conditioned(2, 7, 0.5, 1.5);
        let j2 = rng.well_conditioned(6, 7, 0.5, 1.5);
        let dx1 = DVector::from_fn(2, |_, _| rng.uniform(-0.01, 0.01));
        let dx2 = DVector::from_fn(6, |_, _| rng.uniform(-0.1, 0.1));
        let sol = solver
            .solve(
                &[Task::new(&j1, &dx1), Task::new(&j2, &dx2)],
                &[-5.0; 7],
                &[5.0; 7],
            )
            .unwrap();
        assert_eq!(sol.tasks[0].status, TaskStatus::Met);
        assert_eq!(
            sol.tasks[1].status,
            TaskStatus::Conflict,
            "{:?}",
            sol.tasks[1]
        );
        assert!(sol.tasks[1].residual > 1e-6);
    }
}

#[test]
fn non_finite_or_inconsistent_input_is_an_error() {
    let mut solver = Solver::default();
    let j = DMatrix::from_element(2, 3, 0.5);
    let dx = DVector::from_element(2, 0.1);
    let ok = [-1.0; 3];
    let up = [1.0; 3];
    let mut bad_j = j.clone();
    bad_j[(1, 2)] = f64::NAN;
    assert!(matches!(
        solver.solve(&[Task::new(&bad_j, &dx)], &ok, &up),
        Err(SnsError::NonFiniteJacobian {
            task: 0,
            row: 1,
            col: 2,
            ..
        })
    ));
    let bad_dx = DVector::from_vec(vec![0.0, f64::INFINITY]);
    let err = solver
        .solve(&[Task::new(&j, &dx), Task::new(&j, &bad_dx)], &ok, &up)
        .unwrap_err();
    assert!(matches!(
        err,
        SnsError::NonFiniteTarget {
            task: 1,
            row: 1,
            ..
        }
    ));
    assert!(err.to_string().contains("tasks[1]"), "{err}");
    // A non-finite bias is named as one (a finite target beside it).
    let bad_bias = DVector::from_vec(vec![f64::NAN, 0.0]);
    let err = solver
        .solve(&[Task::with_bias(&j, &dx, &bad_bias)], &ok, &up)
        .unwrap_err();
    assert!(
        matches!(
            err,
            SnsError::NonFiniteBias {
                task: 0,
                row: 0,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("bias"), "{err}");
    assert!(matches!(
        solver.solve(&[Task::new(&j, &dx)], &[-1.0, f64::NAN, -1.0], &up),
        Err(SnsError::NonFiniteBox { joint: 1, .. })
    ));
    assert!(matches!(
        solver.solve(&[Task::new(&j, &dx)], &[-1.0, 2.0, -1.0], &up),
        Err(SnsError::BoxCrossed { joint: 1, .. })
    ));
    assert!(matches!(
        solver.solve(&[Task::new(&j, &dx)], &[-1.0; 4], &[1.0; 4]),
        Err(SnsError::TaskShape { .. })
    ));
    // After refusing, the solver still solves.
    let sol = solver.solve(&[Task::new(&j, &dx)], &ok, &up).unwrap();
    assert!(sol.dq.iter().all(|v| v.is_finite()));
}
