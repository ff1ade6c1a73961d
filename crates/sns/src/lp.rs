//! A small dense bounded-variable primal simplex (two phases, Bland's rule).
//!
//! Solves: maximize x[objective] subject to E x = f, l ≤ x ≤ u, every bound finite.
//! SNS uses it only when its greedy saturation sequence may have missed the largest
//! feasible task scale; it is exact to rounding, deterministic, and allocation-free once
//! its buffers have grown.

use crate::dense::{ensure_len, reserve_total, Mat};

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LpOutcome {
    Optimal,
    Infeasible,
    /// The iteration cap was hit (never seen; kept so a caller can fall back safely).
    Stalled,
}

#[derive(Clone, Debug, Default)]
pub(crate) struct BoundedSimplex {
    /// Constraint rows, filled by the caller: `rows × vars` (without artificials).
    pub e: Mat,
    pub f: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// The solution after [`BoundedSimplex::maximize`].
    pub x: Vec<f64>,
    tableau: Mat,
    rhs_basic: Vec<f64>,
    basis: Vec<usize>,
    is_basic: Vec<bool>,
    cost: Vec<f64>,
    reduced: Vec<f64>,
    lo_all: Vec<f64>,
    up_all: Vec<f64>,
}

const PIVOT_TOL: f64 = 1e-9;
const COST_TOL: f64 = 1e-11;

impl BoundedSimplex {
    /// Sizes the problem; the caller then fills `e`, `f`, `lower`, `upper`.
    pub fn reset(&mut self, rows: usize, vars: usize) {
        self.e.reshape(rows, vars);
        ensure_len(&mut self.f, rows);
        ensure_len(&mut self.lower, vars);
        ensure_len(&mut self.upper, vars);
        ensure_len(&mut self.x, vars + rows);
    }

    /// Grows every buffer for up to `rows` constraints over `vars` variables.
    pub fn reserve(&mut self, rows: usize, vars: usize) {
        self.reset(rows, vars);
        let total = rows + vars;
        self.tableau.reshape(rows, total);
        for v in [
            &mut self.rhs_basic,
            &mut self.cost,
            &mut self.reduced,
            &mut self.lo_all,
            &mut self.up_all,
        ] {
            ensure_len(v, total);
        }
        reserve_total(&mut self.basis, rows);
        reserve_total(&mut self.is_basic, total);
    }

    /// Maximizes x[objective]. `start` gives, per structural variable, a value to start
    /// nonbasic variables at (the nearer bound is taken).
    pub fn maximize(&mut self, objective: usize, start: &[f64]) -> LpOutcome {
        let rows = self.e.rows();
        let vars = self.e.cols();
        let total = vars + rows;
        self.tableau.reshape(rows, total);
        ensure_len(&mut self.rhs_basic, rows);
        ensure_len(&mut self.cost, total);
        ensure_len(&mut self.reduced, total);
        ensure_len(&mut self.lo_all, total);
        ensure_len(&mut self.up_all, total);
        self.basis.clear();
        self.is_basic.clear();
        self.is_basic.resize(total, false);

        for j in 0..vars {
            self.lo_all[j] = self.lower[j];
            self.up_all[j] = self.upper[j];
            let s = start.get(j).copied().unwrap_or(self.lower[j]);
            self.x[j] = if (s - self.lower[j]).abs() <= (self.upper[j] - s).abs() {
                self.lower[j]
            } else {
                self.upper[j]
            };
        }
        // Artificials: one per row, signed so that they start non-negative.
        for r in 0..rows {
            let residual = self.f[r] - (0..vars).map(|j| self.e[(r, j)] * self.x[j]).sum::<f64>();
            let sign = if residual < 0.0 { -1.0 } else { 1.0 };
            for j in 0..vars {
                self.tableau[(r, j)] = sign * self.e[(r, j)];
            }
            for k in 0..rows {
                self.tableau[(r, vars + k)] = if k == r { 1.0 } else { 0.0 };
            }
            let a = vars + r;
            self.lo_all[a] = 0.0;
            self.up_all[a] = f64::INFINITY;
            self.x[a] = residual.abs();
            self.rhs_basic[r] = residual.abs();
            self.basis.push(a);
            self.is_basic[a] = true;
        }

        // Phase 1: minimize the sum of artificials.
        for j in 0..total {
            self.cost[j] = if j >= vars { 1.0 } else { 0.0 };
        }
        if self.iterate(total) == LpOutcome::Stalled {
            return LpOutcome::Stalled;
        }
        let infeasibility: f64 = (0..rows)
            .filter(|&r| self.basis[r] >= vars)
            .map(|r| self.rhs_basic[r])
            .sum();
        let scale = 1.0 + self.f[..rows].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if infeasibility > 1e-9 * scale {
            return LpOutcome::Infeasible;
        }
        // Phase 2: artificials are pinned at zero; minimize −x[objective].
        for a in vars..total {
            self.up_all[a] = 0.0;
            if !self.is_basic[a] {
                self.x[a] = 0.0;
            }
        }
        for j in 0..total {
            self.cost[j] = if j == objective { -1.0 } else { 0.0 };
        }
        let outcome = self.iterate(total);
        for r in 0..rows {
            self.x[self.basis[r]] = self.rhs_basic[r];
        }
        outcome
    }

    fn iterate(&mut self, total: usize) -> LpOutcome {
        let rows = self.tableau.rows();
        // Reduced costs d = c − c_Bᵀ T.
        for j in 0..total {
            let mut d = self.cost[j];
            for r in 0..rows {
                d -= self.cost[self.basis[r]] * self.tableau[(r, j)];
            }
            self.reduced[j] = d;
        }
        let cap = 50 * (total + rows) + 100;
        for _ in 0..cap {
            // Entering variable (Bland: lowest index that improves).
            let mut entering = None;
            for j in 0..total {
                if self.is_basic[j] || self.up_all[j] - self.lo_all[j] <= 0.0 {
                    continue;
                }
                let d = self.reduced[j];
                let at_lower = self.x[j] <= self.lo_all[j];
                if (at_lower && d < -COST_TOL) || (!at_lower && d > COST_TOL) {
                    entering = Some((j, if at_lower { 1.0 } else { -1.0 }));
                    break;
                }
            }
            let Some((j, dir)) = entering else {
                return LpOutcome::Optimal;
            };
            // Ratio test: basic x_B(θ) = x_B − θ·dir·T[:, j].
            let mut theta = self.up_all[j] - self.lo_all[j];
            let mut leave: Option<(usize, f64)> = None;
            for r in 0..rows {
                let alpha = dir * self.tableau[(r, j)];
                let b = self.basis[r];
                let (limit, bound) = if alpha > PIVOT_TOL {
                    ((self.rhs_basic[r] - self.lo_all[b]) / alpha, self.lo_all[b])
                } else if alpha < -PIVOT_TOL {
                    (
                        (self.up_all[b] - self.rhs_basic[r]) / -alpha,
                        self.up_all[b],
                    )
                } else {
                    continue;
                };
                let limit = limit.max(0.0);
                let better = match leave {
                    None => limit < theta,
                    Some((lr, _)) => limit < theta || (limit == theta && b < self.basis[lr]),
                };
                if better {
                    theta = limit;
                    leave = Some((r, bound));
                }
            }
            if !theta.is_finite() {
                return LpOutcome::Stalled;
            }
            for r in 0..rows {
                self.rhs_basic[r] -= theta * dir * self.tableau[(r, j)];
            }
            let entering_value = self.x[j] + dir * theta;
            match leave {
                None => {
                    // Bound flip: j moves to its other bound, the basis stays.
                    self.x[j] = if dir > 0.0 {
                        self.up_all[j]
                    } else {
                        self.lo_all[j]
                    };
                }
                Some((r, bound)) => {
                    let b = self.basis[r];
                    self.is_basic[b] = false;
                    self.x[b] = bound;
                    self.basis[r] = j;
                    self.is_basic[j] = true;
                    self.rhs_basic[r] = entering_value;
                    self.pivot(r, j, total);
                }
            }
        }
        LpOutcome::Stalled
    }

    fn pivot(&mut self, r: usize, j: usize, total: usize) {
        let rows = self.tableau.rows();
        let p = self.tableau[(r, j)];
        for c in 0..total {
            self.tableau[(r, c)] /= p;
        }
        for i in 0..rows {
            if i == r {
                continue;
            }
            let factor = self.tableau[(i, j)];
            if factor != 0.0 {
                for c in 0..total {
                    let v = self.tableau[(r, c)];
                    self.tableau[(i, c)] -= factor * v;
                }
            }
        }
        let factor = self.reduced[j];
        if factor != 0.0 {
            for c in 0..total {
                self.reduced[c] -= factor * self.tableau[(r, c)];
            }
        }
    }
}
