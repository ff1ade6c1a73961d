//! Making scales exact: the KKT certificate of a greedy scale, the exact LP, and locking a
//! solved task's directions for the tasks below.

use super::{Solver, KKT_TOLERANCE, POLISH_RANK_TOLERANCE};
use crate::dense::dot;
use crate::lp::LpOutcome;

impl Solver {
    /// Whether the candidate in `trial` provably has the largest feasible scale: a KKT
    /// certificate of the LP "max s: J q̇ = s ẋ, q̇ − q̇_prev ∈ span N, lo ≤ q̇ ≤ hi".
    ///
    /// The candidate is optimal iff some y ∈ ℝᵐ and multipliers μ on the joints at a bound
    /// satisfy Nᵀ (Jᵀ y − Σ μᵢ eᵢ) = 0 and ẋᵀ y = 1, with μᵢ ≥ 0 at an upper and ≤ 0 at a
    /// lower bound: then any feasible direction that raised s would make yᵀ J δ both
    /// positive and non-positive. At a non-degenerate vertex the system is square; when it
    /// is singular (a degenerate vertex) no certificate is claimed and the LP decides.
    pub(super) fn certified_optimal(&mut self, m: usize, r: usize, lo: &[f64], hi: &[f64]) -> bool {
        let n = self.n;
        self.active.clear();
        for i in 0..n {
            let x = self.trial[i];
            let at_hi = (x - hi[i]).abs() <= self.tol[i];
            let at_lo = (x - lo[i]).abs() <= self.tol[i];
            match (at_lo, at_hi) {
                (true, true) => self.active.push((i, 0.0)),
                (false, true) => self.active.push((i, 1.0)),
                (true, false) => self.active.push((i, -1.0)),
                (false, false) => {}
            }
        }
        if self.locked == 0 {
            return self.certified_primary(m);
        }
        let unknowns = m + self.active.len();
        let equations = r + 1;
        if unknowns > equations {
            return false;
        }
        let (a0, basis, locked, active, dx) =
            (&self.a0, &self.basis, self.locked, &self.active, &self.dx);
        self.kkt_qr.factor(
            equations,
            unknowns,
            |row, col| match (row < r, col < m) {
                (true, true) => a0[(col, row)],
                (true, false) => -basis[(active[col - m].0, locked + row)],
                (false, true) => dx[col],
                (false, false) => 0.0,
            },
            KKT_TOLERANCE,
        );
        if self.kkt_qr.rank < unknowns {
            return false;
        }
        let b = &mut self.kkt_rhs;
        b[..equations].fill(0.0);
        b[r] = 1.0;
        if !self
            .kkt_qr
            .solve_consistent(&mut b[..equations], KKT_TOLERANCE)
        {
            return false;
        }
        let scale = b[..unknowns].iter().fold(1.0f64, |acc, v| acc.max(v.abs()));
        (0..unknowns).all(|k| {
            let col = self.kkt_qr.perm[k];
            col < m || self.active[col - m].1 * b[k] >= -KKT_TOLERANCE * scale
        })
    }

    /// The KKT check of [`Solver::certified_optimal`] for the primary task, where N = I:
    /// the free joints' rows give J_Fᵀ y = 0, and each active joint's multiplier is
    /// μᵢ = (Jᵀ y)ᵢ, so only y (m unknowns) is solved for, from |F| + 1 equations.
    pub(super) fn certified_primary(&mut self, m: usize) -> bool {
        let n = self.n;
        // Free joints are those not in `active` (ascending in both).
        self.free.clear();
        let mut next_active = 0;
        for i in 0..n {
            if next_active < self.active.len() && self.active[next_active].0 == i {
                next_active += 1;
            } else {
                self.free.push(i);
            }
        }
        let equations = self.free.len() + 1;
        if equations < m {
            return false;
        }
        let (jac, free, dx) = (&self.jac, &self.free, &self.dx);
        self.kkt_qr.pivoting = false;
        self.kkt_qr.factor(
            equations,
            m,
            |row, col| {
                if row < free.len() {
                    jac[(col, free[row])]
                } else {
                    dx[col]
                }
            },
            KKT_TOLERANCE,
        );
        if self.kkt_qr.rank < m {
            return false;
        }
        let b = &mut self.kkt_rhs;
        b[..equations].fill(0.0);
        b[equations - 1] = 1.0;
        if !self
            .kkt_qr
            .solve_consistent(&mut b[..equations], KKT_TOLERANCE)
        {
            return false;
        }
        let y = &b[..m];
        let mut scale = 1.0f64;
        for &(i, _) in &self.active {
            scale = scale.max((0..m).map(|l| self.jac[(l, i)] * y[l]).sum::<f64>().abs());
        }
        self.active.iter().all(|&(i, side)| {
            let mu: f64 = (0..m).map(|l| self.jac[(l, i)] * y[l]).sum();
            side * mu >= -KKT_TOLERANCE * scale
        })
    }

    /// The exact LP: max s subject to J q̇ − s ẋ = bias, Bᵀ q̇ = Bᵀ q̇_prev (higher tasks
    /// unchanged; B spans their rows), lo ≤ q̇ ≤ hi, 0 ≤ s ≤ 1.
    pub(super) fn exact_scale(&mut self, m: usize, lo: &[f64], hi: &[f64]) -> Option<f64> {
        let n = self.n;
        let locked = self.locked;
        let rows = locked + m;
        self.lp.reset(rows, n + 1);
        for c in 0..locked {
            let mut f = 0.0;
            for i in 0..n {
                let b = self.basis[(i, c)];
                self.lp.e[(c, i)] = b;
                f += b * self.dq[i];
            }
            self.lp.e[(c, n)] = 0.0;
            self.lp.f[c] = f;
        }
        for l in 0..m {
            for i in 0..n {
                self.lp.e[(locked + l, i)] = self.jac[(l, i)];
            }
            self.lp.e[(locked + l, n)] = -self.dx[l];
            self.lp.f[locked + l] = self.bias[l];
        }
        self.lp.lower[..n].copy_from_slice(lo);
        self.lp.upper[..n].copy_from_slice(hi);
        self.lp.lower[n] = 0.0;
        self.lp.upper[n] = 1.0;
        match self.lp.maximize(n, &self.trial[..n]) {
            LpOutcome::Optimal => Some(self.lp.x[n]),
            LpOutcome::Infeasible | LpOutcome::Stalled => None,
        }
    }

    /// Moves the LP's answer `trial` (at scale `s`) onto the LP's equality rows: the simplex
    /// meets them only to its pivot tolerance, and an answer reported met or scaled must
    /// meet them to the residual tolerance (issue 15, campaign case 69: the tip task's LP
    /// answer moved the RCM task above by 1.4e-9, and an RCM at full scale was reported
    /// `conflict`, and so lost). A least-norm correction of the joints strictly inside
    /// their bounds (normal equations E_F E_Fᵀ y = −r, Δ = E_Fᵀ y) on every row, or, when
    /// those are dependent on the free joints, on the rows that keep the tasks above;
    /// kept only when it stays within the bounds and shrinks those rows' residual.
    pub(super) fn polish_lp(&mut self, s: f64, lo: &[f64], hi: &[f64]) {
        let all = self.lp.e.rows();
        for rows in [all, self.locked] {
            if rows > 0 && self.polish_rows(rows, s, lo, hi) {
                return;
            }
        }
    }

    /// [`polish_lp`](Self::polish_lp) on the first `rows` rows: a joint the correction
    /// would push out of its bounds is held where it is and the correction solved again
    /// (a few times at most). False when nothing could be done.
    fn polish_rows(&mut self, rows: usize, s: f64, lo: &[f64], hi: &[f64]) -> bool {
        let n = self.n;
        let (e, f) = (&self.lp.e, &self.lp.f);
        let (res, rest) = self.polish.split_at_mut(rows);
        let (b, rest) = rest.split_at_mut(rows);
        let (y, rest) = rest.split_at_mut(rows);
        let cand = &mut rest[..n];
        let held = &mut self.polish_held;
        let trial = &mut self.trial;
        let residual = |x: &[f64], r: &mut [f64]| {
            let mut worst = 0.0f64;
            for k in 0..rows {
                let row = e.row(k);
                r[k] = dot(&row[..n], &x[..n]) + row[n] * s - f[k];
                worst = worst.max(r[k].abs());
            }
            worst
        };
        let before = residual(trial, res);
        if before == 0.0 {
            return true;
        }
        for i in 0..n {
            held[i] = !(trial[i] > lo[i] && trial[i] < hi[i]);
        }
        let scale = (0..rows)
            .map(|k| dot(&e.row(k)[..n], &e.row(k)[..n]))
            .fold(0.0f64, f64::max);
        for _ in 0..4 {
            self.polish_qr.factor(
                rows,
                rows,
                |k, l| {
                    (0..n)
                        .filter(|&i| !held[i])
                        .map(|i| e[(k, i)] * e[(l, i)])
                        .sum()
                },
                POLISH_RANK_TOLERANCE * scale.max(1.0),
            );
            if self.polish_qr.rank < rows {
                return false;
            }
            for k in 0..rows {
                b[k] = -res[k];
            }
            self.polish_qr.solve_consistent(b, f64::INFINITY);
            for k in 0..rows {
                y[self.polish_qr.perm[k]] = b[k];
            }
            let mut inside = true;
            for i in 0..n {
                let delta = if held[i] {
                    0.0
                } else {
                    (0..rows).map(|k| e[(k, i)] * y[k]).sum()
                };
                cand[i] = trial[i] + delta;
                if !(lo[i] <= cand[i] && cand[i] <= hi[i]) {
                    held[i] = true;
                    inside = false;
                }
            }
            if inside {
                if residual(cand, res) < before {
                    trial[..n].copy_from_slice(cand);
                }
                return true;
            }
        }
        false
    }

    /// Locks the task's directions for the tasks below: N ← N Q with A0ᵀ P = Q R.
    pub(super) fn lock(&mut self, m: usize, r: usize, rank_tol: f64) {
        if r == 0 || m == 0 {
            return;
        }
        let a0 = &self.a0;
        self.lock_qr.factor(r, m, |i, l| a0[(l, i)], rank_tol);
        let rank = self.lock_qr.rank;
        if rank == 0 {
            return;
        }
        for i in 0..self.n {
            let row = &mut self.basis.row_mut(i)[self.locked..self.locked + r];
            self.lock_qr.apply_qt(row);
        }
        self.locked += rank;
    }
}
