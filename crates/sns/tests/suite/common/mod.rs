//! Independent references for the SNS tests: an LP solved by minilp, and the classic
//! nested pseudo-inverse solution computed with nalgebra's SVD.
#![allow(dead_code)]

use minilp::{ComparisonOp, OptimizationDirection, Problem};
use nalgebra::{DMatrix, DVector};
use pivot_sns::{Solution, Solver, Task};
use pivot_testkit::StackProblem;

/// max s subject to J q̇ = s ẋ, lo ≤ q̇ ≤ hi, 0 ≤ s ≤ 1, solved by minilp. None when
/// even s = 0 is infeasible.
pub fn lp_primary_scale(
    j: &DMatrix<f64>,
    dx: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Option<f64> {
    lp_primary_scale_with_bias(j, dx, &DVector::zeros(dx.len()), lo, hi)
}

/// max s subject to J q̇ = s ẋ + bias, lo ≤ q̇ ≤ hi, 0 ≤ s ≤ 1 (the bias is not scaled).
pub fn lp_primary_scale_with_bias(
    j: &DMatrix<f64>,
    dx: &DVector<f64>,
    bias: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Option<f64> {
    let (mut lp, s, dq) = scale_lp(lo, hi);
    add_rows(&mut lp, &dq, j, Some((s, dx)), bias);
    lp.solve().ok().map(|sol| sol.objective())
}

/// max s₂ subject to J₁ q̇ = ẋ₁ (the primary task met), J₂ q̇ = s₂ ẋ₂, lo ≤ q̇ ≤ hi,
/// 0 ≤ s₂ ≤ 1, solved by minilp. None when even s₂ = 0 is infeasible.
pub fn lp_second_scale(
    j1: &DMatrix<f64>,
    dx1: &DVector<f64>,
    j2: &DMatrix<f64>,
    dx2: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Option<f64> {
    let (mut lp, s, dq) = scale_lp(lo, hi);
    add_rows(&mut lp, &dq, j1, None, dx1);
    add_rows(&mut lp, &dq, j2, Some((s, dx2)), &DVector::zeros(dx2.len()));
    lp.solve().ok().map(|sol| sol.objective())
}

/// An LP maximizing a scale s ∈ [0, 1] over joint variables q̇ ∈ [lo, hi].
fn scale_lp(lo: &[f64], hi: &[f64]) -> (Problem, minilp::Variable, Vec<minilp::Variable>) {
    let mut lp = Problem::new(OptimizationDirection::Maximize);
    let s = lp.add_var(1.0, (0.0, 1.0));
    let dq = (0..lo.len())
        .map(|i| lp.add_var(0.0, (lo[i], hi[i])))
        .collect();
    (lp, s, dq)
}

/// The rows J q̇ − s ẋ = rhs (without the s term when `scaled` is `None`).
fn add_rows(
    lp: &mut Problem,
    dq: &[minilp::Variable],
    j: &DMatrix<f64>,
    scaled: Option<(minilp::Variable, &DVector<f64>)>,
    rhs: &DVector<f64>,
) {
    for r in 0..j.nrows() {
        let mut terms: Vec<(minilp::Variable, f64)> = dq
            .iter()
            .enumerate()
            .map(|(i, &v)| (v, j[(r, i)]))
            .collect();
        if let Some((s, dx)) = scaled {
            terms.push((s, -dx[r]));
        }
        lp.add_constraint(terms.as_slice(), ComparisonOp::Eq, rhs[r]);
    }
}

/// Pseudo-inverse of a full-row-rank matrix, Aᵀ (A Aᵀ)⁻¹ by LU. (nalgebra's SVD-based
/// `pseudo_inverse` was seen off by 1e-7 relative on well-conditioned 6×12 products, too
/// coarse for a reference.)
fn row_rank_pinv(a: &DMatrix<f64>) -> DMatrix<f64> {
    a.transpose()
        * (a * a.transpose())
            .lu()
            .try_inverse()
            .expect("full row rank")
}

/// The classic nested pseudo-inverse solution, no limits, level by level:
/// q̇₁ = J₁# ẋ₁, q̇ₖ = q̇ₖ₋₁ + (Jₖ Pₖ₋₁)# (ẋₖ − Jₖ q̇ₖ₋₁). The last entry is the answer.
pub fn nested_pseudo_inverse(
    jacobians: &[DMatrix<f64>],
    targets: &[DVector<f64>],
) -> Vec<DVector<f64>> {
    let n = jacobians[0].ncols();
    let mut dq = DVector::zeros(n);
    let mut p = DMatrix::identity(n, n);
    let mut levels = Vec::new();
    for (j, dx) in jacobians.iter().zip(targets) {
        let jp = j * &p;
        let pinv = row_rank_pinv(&jp);
        dq += &pinv * (dx - j * &dq);
        p -= &pinv * &jp;
        levels.push(dq.clone());
    }
    levels
}

/// Every joint of `dq` finite and inside the problem's box (to 1e-12).
#[allow(dead_code)]
pub fn assert_in_box(case: usize, dq: &DVector<f64>, p: &StackProblem) {
    for i in 0..p.lo.len() {
        assert!(
            dq[i].is_finite() && dq[i] >= p.lo[i] - 1e-12 && dq[i] <= p.hi[i] + 1e-12,
            "case {case}: joint {i} at {} outside [{}, {}]",
            dq[i],
            p.lo[i],
            p.hi[i]
        );
    }
}

pub fn tasks(problem: &StackProblem) -> Vec<Task<'_>> {
    problem
        .jacobians
        .iter()
        .zip(&problem.targets)
        .map(|(j, dx)| Task::new(j, dx))
        .collect()
}

pub fn solve(solver: &mut Solver, problem: &StackProblem) -> Solution {
    solver
        .solve(&tasks(problem), &problem.lo, &problem.hi)
        .unwrap()
        .clone()
}

/// Smallest singular value of J P (P the null-space projector of the tasks above).
pub fn projected_sigma_min(jacobians: &[DMatrix<f64>], k: usize) -> f64 {
    let n = jacobians[0].ncols();
    let mut p = DMatrix::identity(n, n);
    for j in &jacobians[..k] {
        let jp = j * &p;
        p -= jp.clone().pseudo_inverse(1e-10).unwrap() * &jp;
    }
    let sv = (&jacobians[k] * p).singular_values();
    sv.iter().copied().fold(f64::INFINITY, f64::min)
}
