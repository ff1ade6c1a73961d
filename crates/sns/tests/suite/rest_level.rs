//! The rest level below the stack (`Solver::solve_resting`): every task's answer and
//! report as without it, the box kept, the unlimited answer the weighted closed form, and
//! a limited one never further from the rest than the plain answer.

use crate::common::{assert_in_box, tasks};
use nalgebra::{DMatrix, DVector};
use pivot_sns::{Rest, Solver, TaskStatus};
use pivot_testkit::Rng;

/// The rest weights and target of one case: weights in [1, 20], targets within ±2 rad/s.
fn rest_of(rng: &mut Rng, n: usize) -> (DVector<f64>, DVector<f64>) {
    let target = DVector::from_fn(n, |_, _| rng.uniform(-2.0, 2.0));
    let weights = DVector::from_fn(n, |_, _| rng.uniform(1.0, 20.0));
    (target, weights)
}

fn weighted_distance(dq: &DVector<f64>, target: &DVector<f64>, w: &DVector<f64>) -> f64 {
    dq.zip_map(target, |a, b| a - b).component_mul(w).norm()
}

#[test]
fn the_rest_level_changes_no_task_and_keeps_the_box_on_random_stacks() {
    let mut rng = Rng::seeded(27);
    let (mut moved, mut all_met) = (0, 0);
    for case in 0..400 {
        let n = 6 + rng.below(7);
        let rows: &[usize] = if rng.below(2) == 0 { &[2, 3] } else { &[2, 1] };
        let speed = [0.1, 1.0, 5.0][rng.below(3)];
        let p = rng.stack_problem(n, rows, speed);
        let (target, weights) = rest_of(&mut rng, n);
        let mut plain_solver = Solver::default();
        let plain = plain_solver
            .solve(&tasks(&p), &p.lo, &p.hi)
            .unwrap()
            .clone();
        let mut solver = Solver::default();
        let rest = Rest::new(&target, &weights);
        let rested = solver
            .solve_resting(&tasks(&p), Some(&rest), &p.lo, &p.hi)
            .unwrap()
            .clone();
        for (k, (a, b)) in plain.tasks.iter().zip(&rested.tasks).enumerate() {
            assert_eq!(a.status, b.status, "case {case}, task {k}");
            assert!((a.scale - b.scale).abs() <= 1e-12, "case {case}, task {k}");
            if matches!(a.status, TaskStatus::Met | TaskStatus::Scaled(_)) {
                let (ja, jb) = (&p.jacobians[k] * &plain.dq, &p.jacobians[k] * &rested.dq);
                let off = (ja - jb).amax();
                assert!(off <= 1e-9, "case {case}, task {k}: moved by {off}");
            }
        }
        assert_in_box(case, &rested.dq, &p);
        let (d_plain, d_rest) = (
            weighted_distance(&plain.dq, &target, &weights),
            weighted_distance(&rested.dq, &target, &weights),
        );
        assert!(
            d_rest <= d_plain + 1e-9,
            "case {case}: the rest level moved away from its target ({d_plain} → {d_rest})"
        );
        if plain.tasks.iter().all(|t| t.status == TaskStatus::Met) {
            all_met += 1;
            if d_rest < d_plain - 1e-6 {
                moved += 1;
            }
        }
    }
    // A scaled task's answer is a vertex of its LP, but where every task is met at least
    // one joint is free of its bounds and the tasks mostly leave it freedom (a single free
    // direction can be blocked towards the rest): the level must act.
    assert!(
        all_met > 150 && moved * 100 >= all_met * 95,
        "the rest level moved the answer in {moved} of {all_met} cases with every task met"
    );
}

/// Without binding limits the answer is the closed form of min |W (q̇ − d)| subject to
/// every task met: q̇ = d + W⁻² Jᵀ (J W⁻² Jᵀ)⁻¹ (ẋ − J d), J and ẋ the stacked tasks
/// (to 1e-7 relative; measured up to 1e-8).
#[test]
fn the_unlimited_rest_is_the_weighted_closed_form() {
    let mut rng = Rng::seeded(2027);
    for case in 0..200 {
        let n = 7 + rng.below(5);
        let mut p = rng.stack_problem(n, &[2, 3], 0.5);
        p.lo.iter_mut().for_each(|v| *v = -100.0);
        p.hi.iter_mut().for_each(|v| *v = 100.0);
        let (target, weights) = rest_of(&mut rng, n);
        let mut solver = Solver::default();
        let got = solver
            .solve_resting(
                &tasks(&p),
                Some(&Rest::new(&target, &weights)),
                &p.lo,
                &p.hi,
            )
            .unwrap()
            .dq
            .clone();
        let j = DMatrix::from_fn(5, n, |r, c| {
            if r < 2 {
                p.jacobians[0][(r, c)]
            } else {
                p.jacobians[1][(r - 2, c)]
            }
        });
        let x = DVector::from_fn(5, |r, _| {
            if r < 2 {
                p.targets[0][r]
            } else {
                p.targets[1][r - 2]
            }
        });
        let w_inv2 = DMatrix::from_diagonal(&weights.map(|w| 1.0 / (w * w)));
        let gram = &j * &w_inv2 * j.transpose();
        let want =
            &target + &w_inv2 * j.transpose() * gram.lu().solve(&(&x - &j * &target)).unwrap();
        let err = (&got - &want).amax();
        // The bounded least squares is regularized by 1e-10 |W Z|² (a unique answer where
        // several are equally near), which moves it by about 1e-8 relative.
        assert!(err <= 1e-7 * want.amax().max(1.0), "case {case}: {err}");
    }
}

#[test]
fn a_rest_of_the_wrong_size_or_weight_is_refused() {
    let mut rng = Rng::seeded(5);
    let p = rng.stack_problem(7, &[2], 0.5);
    let mut solver = Solver::default();
    let short = DVector::zeros(6);
    let ones = DVector::from_element(7, 1.0);
    let err = solver
        .solve_resting(&tasks(&p), Some(&Rest::new(&short, &ones)), &p.lo, &p.hi)
        .unwrap_err();
    assert!(err.to_string().contains("6 targets"), "{err}");
    let mut zero_weight = ones.clone();
    zero_weight[3] = 0.0;
    let zeros = DVector::zeros(7);
    let err = solver
        .solve_resting(
            &tasks(&p),
            Some(&Rest::new(&zeros, &zero_weight)),
            &p.lo,
            &p.hi,
        )
        .unwrap_err();
    assert!(err.to_string().contains("weight of joint 3"), "{err}");
}
