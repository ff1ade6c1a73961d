//! A task that fits at no scale gets the bounded least-squares command inside the box and
//! the tasks above that comes closest to its ray {s ẋ : s ∈ [0, 1]} (docs/STOPPING.md,
//! rule 3), and a sliding task the one closest to its full target. Both are checked against an exact reference that enumerates every
//! assignment of the joints to "free", "at lower bound", "at upper bound" (3ⁿ equality-
//! constrained least-squares problems, solved by SVD) and keeps the best feasible one.

use nalgebra::{DMatrix, DVector};
use pivot_sns::{Solver, SolverConfig, Task, TaskStatus};
use pivot_testkit::Rng;

/// min |J x − t|² s.t. E x = f, lo ≤ x ≤ hi, by enumeration; returns the optimal value.
fn reference_min(
    j: &DMatrix<f64>,
    t: &DVector<f64>,
    e: &DMatrix<f64>,
    f: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> f64 {
    let n = lo.len();
    let mut best = f64::INFINITY;
    for code in 0..3usize.pow(n as u32) {
        let mut c = code;
        let mut fixed = vec![None; n];
        for (i, slot) in fixed.iter_mut().enumerate() {
            *slot = match c % 3 {
                0 => None,
                1 => Some(lo[i]),
                _ => Some(hi[i]),
            };
            c /= 3;
        }
        let free: Vec<usize> = (0..n).filter(|&i| fixed[i].is_none()).collect();
        let mut x = DVector::from_fn(n, |i, _| fixed[i].unwrap_or(0.0));
        // Equalities on the free joints: E_F x_F = f − E x_fixed; minimize |J_F x_F − t'|
        // over that affine set (particular solution plus null space, least squares).
        let ef = DMatrix::from_fn(e.nrows(), free.len(), |r, k| e[(r, free[k])]);
        let jf = DMatrix::from_fn(j.nrows(), free.len(), |r, k| j[(r, free[k])]);
        let f_rest = f - e * &x;
        let t_rest = t - j * &x;
        if !free.is_empty() {
            // Padded square so that V is complete (its trailing rows span the null space).
            let k = free.len();
            let square = DMatrix::from_fn(k.max(ef.nrows()), k, |r, c| {
                if r < ef.nrows() {
                    ef[(r, c)]
                } else {
                    0.0
                }
            });
            let svd = square.svd(true, true);
            let f_pad = DVector::from_fn(k.max(ef.nrows()), |r, _| {
                if r < ef.nrows() {
                    f_rest[r]
                } else {
                    0.0
                }
            });
            let xp = svd.solve(&f_pad, 1e-12).unwrap();
            if (&ef * &xp - &f_rest).amax() > 1e-9 {
                continue;
            }
            let rank = svd.rank(1e-12);
            let v_t = svd.v_t.unwrap();
            let null = if rank < free.len() {
                Some(v_t.rows(rank, free.len() - rank).transpose())
            } else {
                None
            };
            let mut xf = xp.clone();
            if let Some(nb) = null {
                let a = &jf * &nb;
                let rhs = &t_rest - &jf * &xp;
                let y = a.svd(true, true).solve(&rhs, 1e-12).unwrap();
                xf += nb * y;
            }
            for (k, &i) in free.iter().enumerate() {
                x[i] = xf[k];
            }
        } else if f_rest.amax() > 1e-9 {
            continue;
        }
        let inside = (0..n).all(|i| x[i] >= lo[i] - 1e-9 && x[i] <= hi[i] + 1e-9);
        if inside && (e * &x - f).amax() <= 1e-8 {
            best = best.min((j * &x - t).norm_squared());
        }
    }
    best
}

struct Case {
    j1: DMatrix<f64>,
    x1: DVector<f64>,
    j2: DMatrix<f64>,
    x2: DVector<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// A 2-row primary task and a 2- or 3-row secondary one on 5 joints, with a box that
/// excludes rest for some joints (so "stop the second task" may not fit).
fn draw(rng: &mut Rng) -> Case {
    let n = 5;
    let m2 = 2 + rng.below(2);
    let j1 = rng.gaussian_matrix(2, n);
    let j2 = rng.gaussian_matrix(m2, n);
    let mut lo = vec![0.0; n];
    let mut hi = vec![0.0; n];
    for i in 0..n {
        let a = rng.uniform(-1.0, 1.0);
        let w = rng.uniform(0.05, 1.0);
        lo[i] = a;
        hi[i] = a + w;
    }
    Case {
        x1: rng.vector(2, -0.3, 0.3),
        x2: rng.vector(m2, -1.0, 1.0),
        j1,
        j2,
        lo,
        hi,
    }
}

#[test]
fn an_infeasible_task_gets_the_command_closest_to_its_ray() {
    let mut rng = Rng::seeded(1313);
    let mut solver = Solver::default();
    let mut paper = Solver::new(SolverConfig {
        closest_when_infeasible: false,
        ..SolverConfig::default()
    });
    let (mut checked, mut better_than_paper) = (0, 0);
    for case in 0..600 {
        let c = draw(&mut rng);
        let tasks = [Task::new(&c.j1, &c.x1), Task::new(&c.j2, &c.x2)];
        let sol = solver.solve(&tasks, &c.lo, &c.hi).unwrap();
        if sol.tasks[1].status != TaskStatus::Infeasible
            || sol.tasks[0].status == TaskStatus::Infeasible
        {
            continue;
        }
        let dq = sol.dq.clone();
        for i in 0..5 {
            assert!(
                dq[i] >= c.lo[i] - 1e-12 && dq[i] <= c.hi[i] + 1e-12,
                "case {case}"
            );
        }
        // The primary task is untouched by the second one's fallback.
        let first = &c.j1 * &dq;
        let released = paper.solve(&tasks, &c.lo, &c.hi).unwrap().dq.clone();
        assert!(
            (&first - &c.j1 * &released).amax() < 1e-9,
            "case {case}: primary moved"
        );
        // The reference's unknowns are (q̇, s): J₂ q̇ − s ẋ₂ ≈ 0 with s in [0, 1].
        let s = sol.tasks[1].scale;
        assert!((0.0..=1.0).contains(&s), "case {case}: scale {s}");
        let value = (&c.j2 * &dq - &c.x2 * s).norm_squared();
        let m2 = c.j2.nrows();
        let j_ext = DMatrix::from_fn(m2, 6, |r, k| if k < 5 { c.j2[(r, k)] } else { -c.x2[r] });
        let e_ext = DMatrix::from_fn(2, 6, |r, k| if k < 5 { c.j1[(r, k)] } else { 0.0 });
        let mut lo = c.lo.clone();
        let mut hi = c.hi.clone();
        lo.push(0.0);
        hi.push(1.0);
        let best = reference_min(&j_ext, &DVector::zeros(m2), &e_ext, &first, &lo, &hi);
        assert!(
            value <= best * (1.0 + 1e-6) + 1e-12,
            "case {case}: |J₂ q̇ − s ẋ₂|² = {value}, the optimum is {best}"
        );
        assert!(
            (sol.tasks[1].residual - (&c.j2 * &dq - &c.x2 * s).amax()).abs() < 1e-12,
            "case {case}: reported residual"
        );
        // Closer to the ray than the released command at any scale.
        let released_best = (0..=100)
            .map(|k| (&c.j2 * &released - &c.x2 * (k as f64 / 100.0)).norm_squared())
            .fold(f64::INFINITY, f64::min);
        better_than_paper += usize::from(value < released_best - 1e-12);
        checked += 1;
    }
    assert!(checked >= 30, "only {checked} infeasible cases drawn");
    assert!(
        better_than_paper * 2 >= checked,
        "{better_than_paper}/{checked}"
    );
}

#[test]
fn a_sliding_task_gets_the_command_closest_to_its_full_target() {
    let mut rng = Rng::seeded(1314);
    let mut solver = Solver::default();
    let mut checked = 0;
    for case in 0..400 {
        let c = draw(&mut rng);
        let tasks = [
            Task::new(&c.j1, &c.x1),
            Task::new(&c.j2, &c.x2).sliding(true),
        ];
        let sol = solver.solve(&tasks, &c.lo, &c.hi).unwrap();
        let report = sol.tasks[1];
        let dq = sol.dq.clone();
        if sol.tasks[0].status == TaskStatus::Infeasible {
            continue;
        }
        let value = (&c.j2 * &dq - &c.x2).norm_squared();
        let best = reference_min(&c.j2, &c.x2, &c.j1, &(&c.j1 * &dq), &c.lo, &c.hi);
        assert!(
            value <= best * (1.0 + 1e-6) + 1e-12,
            "case {case}: |J₂ q̇ − ẋ₂|² = {value}, the optimum is {best}"
        );
        // Reported against the full target.
        assert_eq!(report.scale, 1.0, "case {case}");
        assert!(matches!(
            report.status,
            TaskStatus::Met | TaskStatus::Conflict
        ));
        checked += 1;
    }
    assert!(checked >= 60, "{checked}");
}

/// Acceleration windows: narrow boxes around a previous command that exclude rest, on 8
/// joints (the box is mostly active at the answer, where an active-set method works
/// hardest). The closest command must match the enumeration.
#[test]
fn the_closest_command_is_optimal_in_narrow_windows() {
    let mut rng = Rng::seeded(1315);
    let mut solver = Solver::default();
    let n = 8;
    let mut checked = 0;
    for case in 0..60 {
        let j1 = rng.gaussian_matrix(2, n);
        let j2 = rng.gaussian_matrix(3, n);
        let prev = rng.vector(n, -0.5, 0.5);
        let w = rng.uniform(0.005, 0.05);
        let lo: Vec<f64> = (0..n).map(|i| prev[i] - w).collect();
        let hi: Vec<f64> = (0..n).map(|i| prev[i] + w).collect();
        // The first task's target is met by the previous command; the second's is turned.
        let x1 = &j1 * &prev;
        let x2 = &j2 * &prev + rng.vector(3, -0.2, 0.2);
        let tasks = [Task::new(&j1, &x1), Task::new(&j2, &x2)];
        let sol = solver.solve(&tasks, &lo, &hi).unwrap();
        if sol.tasks[1].status != TaskStatus::Infeasible || sol.tasks[0].status != TaskStatus::Met {
            continue;
        }
        let dq = sol.dq.clone();
        let s = sol.tasks[1].scale;
        let value = (&j2 * &dq - &x2 * s).norm_squared();
        let j_ext = DMatrix::from_fn(3, n + 1, |r, k| if k < n { j2[(r, k)] } else { -x2[r] });
        let e_ext = DMatrix::from_fn(2, n + 1, |r, k| if k < n { j1[(r, k)] } else { 0.0 });
        let (mut lo_e, mut hi_e) = (lo.clone(), hi.clone());
        lo_e.push(0.0);
        hi_e.push(1.0);
        let best = reference_min(
            &j_ext,
            &DVector::zeros(3),
            &e_ext,
            &(&j1 * &dq),
            &lo_e,
            &hi_e,
        );
        assert!(
            value <= best * (1.0 + 1e-6) + 1e-12,
            "case {case}: {value} against the optimum {best}"
        );
        checked += 1;
    }
    assert!(checked >= 10, "{checked}");
}

/// Row weights measure "closest" in the task's own units: the weighted command is the
/// enumeration's optimum of |W (J₂ q̇ − s ẋ₂)|² (not the unweighted one), and a task that is
/// met or scaled gets the same answer, bit for bit, whatever its weights.
#[test]
fn row_weights_measure_the_closest_command_and_nothing_else() {
    let mut rng = Rng::seeded(1316);
    let mut solver = Solver::default();
    let mut plain = Solver::default();
    let (mut weighed_cases, mut untouched, mut differ) = (0, 0, 0);
    for case in 0..1200 {
        let mut c = draw(&mut rng);
        if case % 2 == 1 {
            // Boxes around rest: the task is met or scaled.
            for i in 0..c.lo.len() {
                (c.lo[i], c.hi[i]) = (c.lo[i].min(-0.05), c.hi[i].max(0.05));
            }
        }
        let m2 = c.j2.nrows();
        let w = DVector::from_fn(m2, |_, _| 10f64.powf(rng.uniform(-2.0, 1.0)));
        let tasks = [Task::new(&c.j1, &c.x1), Task::new(&c.j2, &c.x2).weighed(&w)];
        let sol = solver.solve(&tasks, &c.lo, &c.hi).unwrap().clone();
        let unweighted = plain
            .solve(
                &[Task::new(&c.j1, &c.x1), Task::new(&c.j2, &c.x2)],
                &c.lo,
                &c.hi,
            )
            .unwrap()
            .clone();
        if sol.tasks[0].status == TaskStatus::Infeasible {
            continue;
        }
        if sol.tasks[1].status != TaskStatus::Infeasible {
            assert_eq!(
                sol.dq, unweighted.dq,
                "case {case}: weights changed a met task"
            );
            untouched += 1;
            continue;
        }
        let dq = &sol.dq;
        let s = sol.tasks[1].scale;
        let value = (&c.j2 * dq - &c.x2 * s).component_mul(&w).norm_squared();
        let j_ext = DMatrix::from_fn(m2, 6, |r, k| {
            w[r] * if k < 5 { c.j2[(r, k)] } else { -c.x2[r] }
        });
        let e_ext = DMatrix::from_fn(2, 6, |r, k| if k < 5 { c.j1[(r, k)] } else { 0.0 });
        let (mut lo, mut hi) = (c.lo.clone(), c.hi.clone());
        lo.push(0.0);
        hi.push(1.0);
        let first = &c.j1 * dq;
        let best = reference_min(&j_ext, &DVector::zeros(m2), &e_ext, &first, &lo, &hi);
        assert!(
            value <= best * (1.0 + 1e-6) + 1e-12,
            "case {case}: |W(J₂ q̇ − s ẋ₂)|² = {value}, the optimum is {best}"
        );
        differ += usize::from((&sol.dq - &unweighted.dq).amax() > 1e-6);
        weighed_cases += 1;
    }
    assert!(
        weighed_cases >= 30 && untouched >= 30,
        "{weighed_cases} / {untouched}"
    );
    // The weights must matter where they should (an unweighted answer would pass above
    // only if they did nothing).
    assert!(
        differ * 2 >= weighed_cases,
        "{differ} of {weighed_cases} moved"
    );
}
