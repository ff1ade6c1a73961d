//! The KKT certificate that a level's greedy scale is already the largest feasible one,
//! so the exact LP can be skipped.

use super::workspace::Workspace;
use super::KKT_TOLERANCE;

impl Workspace {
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
}
