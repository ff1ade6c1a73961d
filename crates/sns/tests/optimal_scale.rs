//! When the primary task must be scaled, its scale is the optimum of the LP
//! "max s: J₁ q̇ = s ẋ₁, lo ≤ q̇ ≤ hi", solved independently by minilp.

mod common;

use common::{lp_primary_scale, solve};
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
