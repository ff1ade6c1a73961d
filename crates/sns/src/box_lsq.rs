//! Bounded least squares inside the tasks above: the command closest to a task's target
//! when SNS finds no scale that fits (design STOPPING.md, principle 3).
//!
//! With the higher tasks' solution x₀ and an orthonormal basis Z (n × r) of their null
//! space, it solves
//!
//!   min ½ |A w − c|² + ½ μ |w|²   subject to   lo ≤ x₀ + Z w ≤ hi,
//!
//! where A = J Z and c = target − J x₀, by a primal active-set method started at the
//! feasible point w = 0: each iteration solves the equality-constrained problem on the
//! working set's null space (Cholesky of the reduced Hessian), steps to the first blocking
//! bound, or, at a stationary point, drops the bound whose multiplier has the wrong sign.
//! The small μ makes the minimizer unique: among equally good answers the one that moves
//! least from x₀. Every buffer is sized once; a solve allocates nothing.

use crate::dense::{ensure_len, reserve_total, Mat, PivotedQr};

/// The working buffers of the bounded least-squares solve.
#[derive(Clone, Debug, Default)]
pub(crate) struct BoxLeastSquares {
    /// Z (n × r) and A = J Z (m × r), filled by the caller through [`Self::setup`].
    pub z: Mat,
    pub a: Mat,
    /// c = target − J x₀ (m entries), filled by the caller.
    pub c: Vec<f64>,
    /// The answer x = x₀ + Z w after [`Self::solve`].
    pub x: Vec<f64>,
    w: Vec<f64>,
    p: Vec<f64>,
    g: Vec<f64>,
    resid: Vec<f64>,
    /// Null space of the working set's rows (r × f), and A times it (m × f).
    null: Mat,
    an: Mat,
    /// Reduced Hessian (f × f), its Cholesky factor, and the reduced step.
    h: Mat,
    u: Vec<f64>,
    e: Vec<f64>,
    /// Bounds in the working set: joint and side (+1 upper, −1 lower).
    working: Vec<(usize, f64)>,
    in_working: Vec<bool>,
    qr: PivotedQr,
    nu: Vec<f64>,
}

impl BoxLeastSquares {
    /// Grows the buffers for n joints, r free directions and m task rows.
    pub fn reserve(&mut self, n: usize, r: usize, m: usize) {
        self.z.reshape(n, r);
        self.a.reshape(m, r);
        self.null.reshape(r, r);
        self.an.reshape(m, r);
        self.h.reshape(r, r);
        for v in [
            &mut self.w,
            &mut self.p,
            &mut self.g,
            &mut self.u,
            &mut self.e,
        ] {
            ensure_len(v, r);
        }
        for v in [&mut self.c, &mut self.resid] {
            ensure_len(v, m);
        }
        ensure_len(&mut self.x, n);
        ensure_len(&mut self.nu, r.max(n));
        reserve_total(&mut self.working, n);
        if self.in_working.len() < n {
            self.in_working.resize(n, false);
        }
        self.qr.pivoting = true;
        self.qr.reserve(r.max(1), n.max(1));
    }

    /// Shapes Z and A for a solve; the caller then fills `z`, `a` and `c`.
    pub fn setup(&mut self, n: usize, r: usize, m: usize) {
        self.reserve(n, r, m);
        self.z.reshape(n, r);
        self.a.reshape(m, r);
    }

    /// Solves from x₀ (inside [lo, hi]); the answer is in `x`, inside the box. `tol` is the
    /// per-joint slack within which a value counts as on its bound.
    pub fn solve(&mut self, x0: &[f64], lo: &[f64], hi: &[f64], tol: &[f64]) {
        let (n, r, m) = (self.z.rows(), self.z.cols(), self.a.rows());
        self.x[..n].copy_from_slice(&x0[..n]);
        self.w[..r].fill(0.0);
        self.working.clear();
        self.in_working[..n].fill(false);
        if r == 0 {
            return;
        }
        let mut a_norm2 = 0.0f64;
        for l in 0..m {
            a_norm2 += self.a.row(l).iter().map(|v| v * v).sum::<f64>();
        }
        let mu = 1e-10 * a_norm2.max(1e-6);
        // Each iteration adds or drops one bound; a loop longer than this is cycling on a
        // degenerate vertex, and the current (feasible) point is kept.
        for _ in 0..(4 * n + 8) {
            self.null_space(r);
            let f = self.null.cols();
            self.gradient(r, m, mu);
            if f > 0 {
                self.reduced_step(r, m, f, mu);
            } else {
                self.p[..r].fill(0.0);
            }
            let step_norm = self.p[..r].iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let w_norm = self.w[..r].iter().fold(1.0f64, |s, v| s.max(v.abs()));
            if step_norm <= 1e-13 * w_norm {
                match self.wrong_multiplier(r) {
                    Some(k) => {
                        let (joint, _) = self.working.remove(k);
                        self.in_working[joint] = false;
                        continue;
                    }
                    None => break,
                }
            }
            // Step to the first bound the step meets.
            let (mut alpha, mut blocking) = (1.0f64, None);
            for i in 0..n {
                if self.in_working[i] {
                    continue;
                }
                let zp: f64 = (0..r).map(|t| self.z[(i, t)] * self.p[t]).sum();
                let (room, side) = if zp > 0.0 {
                    (hi[i] - self.x[i], 1.0)
                } else {
                    (lo[i] - self.x[i], -1.0)
                };
                if zp.abs() <= 1e-15 {
                    continue;
                }
                let reach = (room / zp).max(0.0);
                if reach < alpha {
                    alpha = reach;
                    blocking = Some((i, side));
                }
            }
            for t in 0..r {
                self.w[t] += alpha * self.p[t];
            }
            for i in 0..n {
                let dz: f64 = (0..r).map(|t| self.z[(i, t)] * self.w[t]).sum();
                self.x[i] = (x0[i] + dz).clamp(lo[i] - tol[i], hi[i] + tol[i]);
            }
            if let Some((joint, side)) = blocking {
                self.working.push((joint, side));
                self.in_working[joint] = true;
            }
        }
        for i in 0..n {
            self.x[i] = self.x[i].clamp(lo[i], hi[i]);
        }
    }

    /// An orthonormal basis of {d : Z_i d = 0 for every bound in the working set}.
    fn null_space(&mut self, r: usize) {
        let k = self.working.len();
        if k == 0 {
            self.null.reshape(r, r);
            self.null.fill(0.0);
            for t in 0..r {
                self.null[(t, t)] = 1.0;
            }
            return;
        }
        let (z, working) = (&self.z, &self.working);
        self.qr
            .factor(r, k, |row, col| z[(working[col].0, row)], 1e-12);
        let rank = self.qr.rank;
        let f = r - rank;
        self.null.reshape(r, f);
        // Row i of Q is Qᵀ eᵢ; its entries from `rank` on are the null-space columns.
        for i in 0..r {
            self.e[..r].fill(0.0);
            self.e[i] = 1.0;
            self.qr.apply_qt(&mut self.e[..r]);
            for c in 0..f {
                self.null[(i, c)] = self.e[rank + c];
            }
        }
    }

    /// g = Aᵀ (A w − c) + μ w.
    fn gradient(&mut self, r: usize, m: usize, mu: f64) {
        for l in 0..m {
            let aw: f64 = (0..r).map(|t| self.a[(l, t)] * self.w[t]).sum();
            self.resid[l] = aw - self.c[l];
        }
        for t in 0..r {
            let atr: f64 = (0..m).map(|l| self.a[(l, t)] * self.resid[l]).sum();
            self.g[t] = atr + mu * self.w[t];
        }
    }

    /// p = N u with (Nᵀ H N) u = −Nᵀ g, H = AᵀA + μ I.
    fn reduced_step(&mut self, r: usize, m: usize, f: usize, mu: f64) {
        self.an.reshape(m, f);
        for l in 0..m {
            for c in 0..f {
                self.an[(l, c)] = (0..r).map(|t| self.a[(l, t)] * self.null[(t, c)]).sum();
            }
        }
        self.h.reshape(f, f);
        for i in 0..f {
            for j in 0..=i {
                let v: f64 = (0..m)
                    .map(|l| self.an[(l, i)] * self.an[(l, j)])
                    .sum::<f64>()
                    + if i == j { mu } else { 0.0 };
                self.h[(i, j)] = v;
            }
            self.u[i] = -(0..r).map(|t| self.null[(t, i)] * self.g[t]).sum::<f64>();
        }
        // Cholesky in place (lower triangle), then the two triangular solves.
        for j in 0..f {
            let mut d = self.h[(j, j)];
            for k in 0..j {
                d -= self.h[(j, k)] * self.h[(j, k)];
            }
            let d = d.max(mu).sqrt();
            self.h[(j, j)] = d;
            for i in j + 1..f {
                let mut v = self.h[(i, j)];
                for k in 0..j {
                    v -= self.h[(i, k)] * self.h[(j, k)];
                }
                self.h[(i, j)] = v / d;
            }
        }
        for i in 0..f {
            let mut v = self.u[i];
            for k in 0..i {
                v -= self.h[(i, k)] * self.u[k];
            }
            self.u[i] = v / self.h[(i, i)];
        }
        for i in (0..f).rev() {
            let mut v = self.u[i];
            for k in i + 1..f {
                v -= self.h[(k, i)] * self.u[k];
            }
            self.u[i] = v / self.h[(i, i)];
        }
        for t in 0..r {
            self.p[t] = (0..f).map(|c| self.null[(t, c)] * self.u[c]).sum();
        }
    }

    /// At a stationary point g = Σ νₖ Zₖᵀ over the working set. A bound is held rightly
    /// when ν ≤ 0 at an upper and ν ≥ 0 at a lower bound; returns the working-set index
    /// of the one most wrongly held, if any.
    fn wrong_multiplier(&mut self, r: usize) -> Option<usize> {
        let k = self.working.len();
        if k == 0 {
            return None;
        }
        // The QR of the working rows from `null_space` is still current.
        self.nu[..r].copy_from_slice(&self.g[..r]);
        let rank = self.qr.rank;
        self.qr.apply_qt(&mut self.nu[..r]);
        for i in (0..rank).rev() {
            let mut v = self.nu[i];
            for j in i + 1..rank {
                v -= self.qr.a[(i, j)] * self.nu[j];
            }
            self.nu[i] = v / self.qr.a[(i, i)];
        }
        let g_scale = self.g[..r].iter().fold(1e-300f64, |s, v| s.max(v.abs()));
        let mut worst = None;
        let mut worst_by = 1e-9 * g_scale;
        for i in 0..rank {
            let col = self.qr.perm[i];
            let side = self.working[col].1;
            let wrong = side * self.nu[i];
            if wrong > worst_by {
                worst_by = wrong;
                worst = Some(col);
            }
        }
        worst
    }
}
