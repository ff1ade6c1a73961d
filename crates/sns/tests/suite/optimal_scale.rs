//! When the primary task must be scaled, its scale is the optimum of the LP
//! "max s: J₁ q̇ = s ẋ₁, lo ≤ q̇ ≤ hi", solved independently by minilp.

use crate::common::{lp_primary_scale, lp_primary_scale_with_bias, lp_second_scale, solve};
use nalgebra::DVector;
use pivot_sns::Task;
use pivot_sns::{Solver, TaskStatus};
use pivot_testkit::Rng;

fn check_against_lp(n: usize, rows: &[usize], seed: u64, wanted: usize) {
    let mut rng = Rng::seeded(seed);
    let mut solver = Solver::default();
    let mut greedy_only = Solver::new(pivot_sns::SolverConfig {
        exact_scale: false,
        ..Default::default()
    });
    let (mut checked, mut drawn, mut greedy_missed, mut fallbacks, mut lp_runs) = (0, 0, 0, 0, 0);
    while checked < wanted {
        drawn += 1;
        assert!(drawn < 50 * wanted, "too few scaled problems drawn");
        let speed = rng.uniform(2.0, 12.0);
        let p = rng.stack_problem(n, rows, speed);
        let Some(lp) = lp_primary_scale(&p.jacobians[0], &p.targets[0], &p.lo, &p.hi) else {
            continue;
        };
        if lp > 1.0 - 1e-9 {
            continue; // not a scaling case
        }
        checked += 1;
        let sol = solve(&mut solver, &p);
        let t = sol.tasks[0];
        assert!(
            (t.scale - lp).abs() <= 1e-7,
            "seed {seed} problem {drawn}: SNS scale {} vs LP {lp} ({:?}, fallback {}, residual {:e})",
            t.scale,
            t.status, t.exact_fallback, t.residual
        );
        assert!(matches!(t.status, TaskStatus::Scaled(_)), "{:?}", t.status);
        fallbacks += usize::from(t.exact_fallback);
        lp_runs += usize::from(t.lp_solved);
        assert!(!t.exact_fallback || t.lp_solved);
        let greedy = solve(&mut greedy_only, &p).tasks[0].scale;
        assert!(
            greedy <= lp + 1e-9,
            "greedy scale {greedy} above the LP optimum {lp}"
        );
        greedy_missed += usize::from(greedy < lp - 1e-7);
    }
    println!(
        "n = {n}, rows = {rows:?}: {checked} scaled problems; greedy SNS missed the LP optimum in {greedy_missed}, \
         the LP was solved in {lp_runs} and improved the scale in {fallbacks}"
    );
    // The KKT certificate spares the LP wherever the greedy answer is already optimal:
    // the LP runs where the greedy missed, and in few other (degenerate) cases.
    assert!(
        fallbacks >= greedy_missed,
        "every greedy miss must be repaired"
    );
    assert!(
        lp_runs <= greedy_missed + checked / 20,
        "LP solved {lp_runs} times for {greedy_missed} greedy misses in {checked} problems"
    );
}

/// A lower task is dropped only when no scale fits it, by the LP "max s₂: J₁ q̇ = ẋ₁,
/// J₂ q̇ = s₂ ẋ₂, q̇ in the box" solved independently, on seeded 9-joint problems whose
/// primary task is met. The greedy SNS sequence alone drops some of them wrongly (it
/// saturates the joint that limits the scale first, which can leave the free joints unable
/// to meet the task at any scale where another set could): on paper-velocity that was the
/// tip reported infeasible for 42 periods while joint 7 was held at its acceleration
/// window. A regression test: it fails when only the primary task's infeasibility is
/// confirmed by the LP (tried).
#[test]
fn a_lower_task_is_dropped_only_when_no_scale_fits() {
    let mut rng = Rng::seeded(91);
    let mut solver = Solver::default();
    let mut greedy_only = Solver::new(pivot_sns::SolverConfig {
        exact_scale: false,
        ..Default::default()
    });
    let (mut fitting, mut greedy_dropped) = (0, 0);
    for _ in 0..15_000 {
        let speed = rng.uniform(2.0, 12.0);
        let p = rng.stack_problem(9, &[2, 6], speed);
        let sol = solve(&mut solver, &p);
        if sol.tasks[0].status != TaskStatus::Met {
            continue;
        }
        let lp = lp_second_scale(
            &p.jacobians[0],
            &p.targets[0],
            &p.jacobians[1],
            &p.targets[1],
            &p.lo,
            &p.hi,
        );
        let t = sol.tasks[1];
        match lp {
            Some(s) => {
                fitting += 1;
                assert!(
                    t.status != TaskStatus::Infeasible,
                    "the LP fits the lower task at scale {s}, the solver dropped it"
                );
                greedy_dropped += usize::from(
                    solve(&mut greedy_only, &p).tasks[1].status == TaskStatus::Infeasible,
                );
            }
            None => assert_eq!(t.status, TaskStatus::Infeasible, "no scale fits: {t:?}"),
        }
    }
    println!("{fitting} lower tasks that fit; the greedy sequence alone dropped {greedy_dropped}");
    assert!(fitting > 600, "only {fitting} lower tasks that fit");
    assert!(
        greedy_dropped > 0,
        "no problem where the greedy sequence drops a fitting task"
    );
}

#[test]
fn primary_scale_is_the_lp_optimum_nine_joints_two_tasks() {
    check_against_lp(9, &[2, 6], 1, 1000);
}

#[test]
fn primary_scale_is_the_lp_optimum_seven_joints_six_rows() {
    check_against_lp(7, &[6], 2, 600);
}

#[test]
fn primary_scale_is_the_lp_optimum_twelve_joints() {
    check_against_lp(12, &[3, 6], 3, 400);
}

/// With an unscaled bias (the acceleration level's −J̇ q̇), J₁ q̇ = s ẋ₁ + b₁: the scale is
/// still the LP optimum and every reported residual is the achieved one.
#[test]
fn primary_scale_with_an_unscaled_bias_is_the_lp_optimum() {
    let mut rng = Rng::seeded(77);
    let mut solver = Solver::default();
    let (mut checked, mut drawn) = (0, 0);
    while checked < 600 {
        drawn += 1;
        assert!(drawn < 30_000, "too few scaled problems drawn");
        let speed = rng.uniform(2.0, 12.0);
        let p = rng.stack_problem(9, &[2, 6], speed);
        let biases: Vec<DVector<f64>> = p
            .targets
            .iter()
            .map(|t| DVector::from_fn(t.len(), |_, _| rng.uniform(-1.0, 1.0) * speed * 0.2))
            .collect();
        let Some(lp) =
            lp_primary_scale_with_bias(&p.jacobians[0], &p.targets[0], &biases[0], &p.lo, &p.hi)
        else {
            continue;
        };
        let tasks: Vec<Task> = (0..2)
            .map(|k| Task::with_bias(&p.jacobians[k], &p.targets[k], &biases[k]))
            .collect();
        let sol = solver.solve(&tasks, &p.lo, &p.hi).unwrap();
        let t = sol.tasks[0];
        assert!(
            (t.scale - lp).abs() <= 1e-7,
            "problem {drawn}: {} vs LP {lp} ({:?})",
            t.scale,
            t.status
        );
        for (k, report) in sol.tasks.iter().enumerate() {
            let dq = sol.dq.clone();
            let achieved = &p.jacobians[k] * dq - &p.targets[k] * report.scale - &biases[k];
            if report.status != TaskStatus::Infeasible {
                assert!(
                    (achieved.amax() - report.residual).abs() <= 1e-9 * (1.0 + report.residual)
                );
            }
            if matches!(report.status, TaskStatus::Met | TaskStatus::Scaled(_)) {
                assert!(
                    report.residual <= 1e-9 * p.targets[k].amax().max(1.0),
                    "{report:?}"
                );
            }
        }
        for i in 0..9 {
            assert!(sol.dq[i] >= p.lo[i] - 1e-12 && sol.dq[i] <= p.hi[i] + 1e-12);
        }
        checked += usize::from(lp < 1.0 - 1e-9);
    }
}
