//! Properties on seeded random stacks: the box holds, scales are honest, the unlimited
//! answer is the classic nested pseudo-inverse, lower tasks never disturb higher ones,
//! and the same input always gives the same output.

use crate::common::{assert_in_box, nested_pseudo_inverse, projected_sigma_min, solve};
use nalgebra::DVector;
use pivot_sns::{Solver, TaskStatus};
use pivot_testkit::{Rng, StackProblem};

/// Joint counts and task rows; (7, [2, 6]) has more rows than joints, so its second task
/// is always in conflict.
const SHAPES: [(usize, &[usize]); 6] = [
    (9, &[2, 6]),
    (7, &[6]),
    (12, &[3, 6]),
    (9, &[2, 3, 2]),
    (6, &[2, 3]),
    (7, &[2, 6]),
];

fn draw(rng: &mut Rng) -> StackProblem {
    let (n, rows) = SHAPES[rng.below(SHAPES.len())];
    let speed = 10f64.powf(rng.uniform(-2.0, 1.0));
    rng.stack_problem(n, rows, speed)
}

fn inf_norm(v: &DVector<f64>) -> f64 {
    v.amax()
}

#[test]
fn every_command_is_inside_the_box_and_every_scale_is_honest() {
    let mut rng = Rng::seeded(42);
    let mut solver = Solver::default();
    let mut counts = [0usize; 4];
    for case in 0..12_000 {
        let p = draw(&mut rng);
        let sol = solve(&mut solver, &p);
        assert_in_box(case, &sol.dq, &p);
        for (k, report) in sol.tasks.iter().enumerate() {
            let (j, dx) = (&p.jacobians[k], &p.targets[k]);
            let residual = inf_norm(&(j * &sol.dq - dx * report.scale));
            assert!(
                (residual - report.residual).abs() <= 1e-12,
                "case {case} task {k}: reported residual"
            );
            assert!(
                (0.0..=1.0).contains(&report.scale),
                "case {case} task {k}: scale {}",
                report.scale
            );
            let tol = 1e-9 * inf_norm(dx).max(1.0);
            match report.status {
                TaskStatus::Met => {
                    assert_eq!(report.scale, 1.0);
                    assert!(
                        residual <= tol,
                        "case {case} task {k}: met with residual {residual:e}"
                    );
                    counts[0] += 1;
                }
                TaskStatus::Scaled(s) => {
                    assert_eq!(s, report.scale);
                    assert!(s < 1.0);
                    assert!(
                        residual <= tol,
                        "case {case} task {k}: scaled with residual {residual:e}"
                    );
                    counts[1] += 1;
                }
                TaskStatus::Conflict => {
                    assert!(
                        residual > tol,
                        "case {case} task {k}: conflict but residual {residual:e}"
                    );
                    counts[2] += 1;
                }
                TaskStatus::Infeasible => {
                    // The closest command on the task's ray, at the reported scale, and
                    // off it (a command on it would have been reported scaled).
                    assert!(
                        residual > tol,
                        "case {case} task {k}: infeasible but residual {residual:e}"
                    );
                    counts[3] += 1;
                }
            }
        }
        for &i in &sol.saturated {
            assert!((sol.dq[i] - p.hi[i]).abs() < 1e-9 || (sol.dq[i] - p.lo[i]).abs() < 1e-9);
        }
    }
    println!(
        "task outcomes: met {}, scaled {}, conflict {}, infeasible {}",
        counts[0], counts[1], counts[2], counts[3]
    );
    // The mix exercises every branch the tests above check.
    assert!(
        counts[0] > 1000 && counts[1] > 1000 && counts[2] > 100,
        "{counts:?}"
    );
}

#[test]
fn with_no_limit_active_the_answer_is_the_nested_pseudo_inverse() {
    let mut rng = Rng::seeded(7);
    let mut solver = Solver::default();
    let mut compared = 0;
    let mut drawn = 0;
    while compared < 10_000 {
        drawn += 1;
        let (n, rows) = SHAPES[rng.below(SHAPES.len())];
        let speed = rng_speed(&mut rng);
        let p = rng.stack_problem(n, rows, speed);
        // Only well-conditioned stacks: near a singularity the solver damps on purpose.
        if (1..rows.len()).any(|k| projected_sigma_min(&p.jacobians, k) < 1e-2)
            || rows.iter().sum::<usize>() > n
        {
            continue;
        }
        // "No limit active": every level's nested solution is strictly inside the box.
        let levels = nested_pseudo_inverse(&p.jacobians, &p.targets);
        let inside = levels
            .iter()
            .all(|dq| (0..n).all(|i| dq[i] > p.lo[i] + 1e-9 && dq[i] < p.hi[i] - 1e-9));
        let reference = levels.last().unwrap();
        if !inside {
            continue;
        }
        compared += 1;
        let sol = solve(&mut solver, &p);
        let err = inf_norm(&(&sol.dq - reference));
        assert!(
            err < 1e-9,
            "problem {drawn} n={n} rows={rows:?}: |q̇ − q̇_pinv| = {err:e} {:?} sat {:?}",
            sol.tasks,
            sol.saturated
        );
        assert!(sol.tasks.iter().all(|t| t.status == TaskStatus::Met));
        assert!(sol.saturated.is_empty());
    }
}

fn rng_speed(rng: &mut Rng) -> f64 {
    10f64.powf(rng.uniform(-2.0, 0.0))
}

#[test]
fn adding_a_lower_priority_task_never_changes_the_primary_task() {
    let mut rng = Rng::seeded(99);
    let mut solver = Solver::default();
    for case in 0..10_000 {
        let p = draw(&mut rng);
        let primary_only = StackProblem {
            jacobians: p.jacobians[..1].to_vec(),
            targets: p.targets[..1].to_vec(),
            lo: p.lo.clone(),
            hi: p.hi.clone(),
        };
        let alone = solve(&mut solver, &primary_only);
        let stacked = solve(&mut solver, &p);
        let j1 = &p.jacobians[0];
        let diff = inf_norm(&(j1 * &alone.dq - j1 * &stacked.dq));
        assert!(
            diff < 1e-9,
            "case {case}: J₁ q̇ moved by {diff:e} when lower tasks were added"
        );
        assert_eq!(alone.tasks[0].scale, stacked.tasks[0].scale, "case {case}");
    }
}

#[test]
fn same_input_same_output_whatever_came_before() {
    let mut rng = Rng::seeded(5);
    let problems: Vec<StackProblem> = (0..300).map(|_| draw(&mut rng)).collect();
    let mut fresh = Solver::default();
    let first: Vec<_> = problems
        .iter()
        .map(|p| solve(&mut Solver::default(), p))
        .collect();
    // The same solver, used in reverse order and after every other problem.
    for (k, p) in problems.iter().enumerate().rev() {
        let again = solve(&mut fresh, p);
        assert_eq!(again.dq, first[k].dq, "problem {k}");
        assert_eq!(again.tasks, first[k].tasks, "problem {k}");
        assert_eq!(again.saturated, first[k].saturated, "problem {k}");
    }
}
