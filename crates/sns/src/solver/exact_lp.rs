//! The exact LP of a level's scale (set up from the level and the tasks above), the check
//! that its answer does not go through a nearly singular direction, and the polish of its
//! answer onto the LP's equality rows.

use super::workspace::Workspace;
use super::{SolverConfig, POLISH_RANK_TOLERANCE};
use crate::dense::dot;
use crate::lp::LpOutcome;

impl Workspace {
    /// Whether the LP's answer moves the task through directions the damped least squares
    /// would follow: the task motion the level adds, |s_LP ẋ + bias − J q̇₀|, per unit of
    /// the joint motion it adds, |q̇_LP − q̇₀| (q̇₀ the answer of the levels above), at least
    /// the damping threshold ε (in the Jacobian's units). Below it the LP buys its scale
    /// with a large motion through a nearly singular direction of the free joints, where
    /// SNS damps (a random case: 12 % of a 9 µm RCM correction for 0.17 rad/s on two
    /// joints, which slid the shaft 7 cm along the port).
    pub(super) fn lp_answer_is_well_conditioned(
        &self,
        config: &SolverConfig,
        m: usize,
        s_lp: f64,
    ) -> bool {
        let n = self.n;
        let moved = (0..n)
            .map(|i| (self.lp.x[i] - self.dq[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let task = (0..m)
            .map(|l| (s_lp.min(1.0) * self.dx[l] + self.t0[l]).powi(2))
            .sum::<f64>()
            .sqrt();
        task >= config.damping_threshold * moved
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
    /// meet them to the residual tolerance (else a tip task's LP answer that moves the RCM
    /// task above by 1e-9 reports an RCM at full scale as `conflict`). A least-norm correction of the joints strictly inside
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
}
