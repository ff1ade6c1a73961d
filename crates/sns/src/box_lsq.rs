//! Bounded least squares inside the tasks above: the command closest to a task's target
//! when SNS finds no scale that fits (docs/STOPPING.md, rule 3).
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
//!
//! The working set is kept as the saturations of an SNS level are (`solver/level.rs`): the
//! basis of w is reflected once per bound added, so that the k working bounds' rows of
//! B = Z Q are lower triangular in its first k columns and the last r − k columns span
//! their null space. A bound added costs one reflection of B and C = A Q instead of a new
//! QR factorization and null-space basis; a bound dropped (rare) rebuilds the reflections.

use crate::dense::{dot, ensure_len, make_householder, reflect_columns, reserve_total, Mat};

/// The working buffers of the bounded least-squares solve.
#[derive(Clone, Debug, Default)]
pub(crate) struct BoxLeastSquares {
    /// Z (n × r) and A = J Z (m × r), filled by the caller through [`Self::setup`]; during
    /// a solve they hold B = Z Q and C = A Q.
    pub z: Mat,
    pub a: Mat,
    /// c = target − J x₀ (m entries), filled by the caller.
    pub c: Vec<f64>,
    /// The answer x = x₀ + Z w after [`Self::solve`].
    pub x: Vec<f64>,
    /// The last solve ended at its optimum (a stationary point whose multipliers all have
    /// the right sign), not at the iteration cap.
    pub converged: bool,
    /// Z and A as the caller gave them, for a rebuild after a bound is dropped.
    z0: Mat,
    a0: Mat,
    /// The coordinates y = Qᵀ w, the step, the gradient (in y) and the residual A w − c.
    y: Vec<f64>,
    p: Vec<f64>,
    g: Vec<f64>,
    resid: Vec<f64>,
    /// Reduced Hessian (f × f) and its Cholesky factor, the reduced step, a reflection.
    h: Mat,
    u: Vec<f64>,
    hh: Vec<f64>,
    /// The joint motion B y (n entries), kept across a rebuild.
    d: Vec<f64>,
    /// Bounds in the working set, in the order their reflections were made: joint and
    /// side (+1 upper, −1 lower).
    working: Vec<(usize, f64)>,
    in_working: Vec<bool>,
    nu: Vec<f64>,
}

impl BoxLeastSquares {
    /// Grows the buffers for n joints, r free directions and m task rows.
    pub fn reserve(&mut self, n: usize, r: usize, m: usize) {
        self.z.reshape(n, r);
        self.a.reshape(m, r);
        self.z0.reshape(n, r);
        self.a0.reshape(m, r);
        self.h.reshape(r, r);
        for v in [
            &mut self.y,
            &mut self.p,
            &mut self.g,
            &mut self.u,
            &mut self.hh,
            &mut self.nu,
        ] {
            ensure_len(v, r);
        }
        for v in [&mut self.c, &mut self.resid] {
            ensure_len(v, m);
        }
        ensure_len(&mut self.x, n);
        ensure_len(&mut self.d, n);
        reserve_total(&mut self.working, n);
        if self.in_working.len() < n {
            self.in_working.resize(n, false);
        }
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
        let n = self.z.rows();
        self.solve_within(x0, lo, hi, tol, 4 * n + 8);
    }

    /// As [`Self::solve`], stopping after `iterations` steps at the feasible point reached
    /// (each step adds or drops one bound; `converged` says whether the optimum was).
    pub fn solve_within(
        &mut self,
        x0: &[f64],
        lo: &[f64],
        hi: &[f64],
        tol: &[f64],
        iterations: usize,
    ) {
        let (n, r, m) = (self.z.rows(), self.z.cols(), self.a.rows());
        self.x[..n].copy_from_slice(&x0[..n]);
        self.y[..r].fill(0.0);
        self.working.clear();
        self.in_working[..n].fill(false);
        self.converged = r == 0;
        if r == 0 {
            return;
        }
        self.z0.copy_from(&self.z);
        self.a0.copy_from(&self.a);
        let mut a_norm2 = 0.0f64;
        for l in 0..m {
            a_norm2 += dot(self.a.row(l), self.a.row(l));
        }
        let mu = 1e-10 * a_norm2.max(1e-6);
        // The bounds x₀ is on start the working set (a wrong one is dropped like any).
        for i in 0..n {
            if x0[i] >= hi[i] - tol[i] {
                self.add_bound(i, 1.0, r);
            } else if x0[i] <= lo[i] + tol[i] {
                self.add_bound(i, -1.0, r);
            }
            if self.working.len() == r {
                break;
            }
        }
        // Each iteration adds or drops one bound; a loop longer than 4n + 8 is cycling on a
        // degenerate vertex, and the current (feasible) point is kept.
        for _ in 0..iterations {
            let k = self.working.len();
            self.gradient(r, m, mu);
            self.reduced_step(k, r, m, mu);
            let step_norm = self.p[k..r].iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let y_norm = self.y[..r].iter().fold(1.0f64, |s, v| s.max(v.abs()));
            if step_norm <= 1e-13 * y_norm {
                match self.wrong_multiplier(k) {
                    Some(j) => {
                        self.drop_bound(j, n, r);
                        continue;
                    }
                    None => {
                        self.converged = true;
                        break;
                    }
                }
            }
            let blocking = self.step_to_blocking(k, x0, lo, hi, tol);
            if let Some((joint, side)) = blocking {
                self.add_bound(joint, side, r);
            }
        }
        for i in 0..n {
            self.x[i] = self.x[i].clamp(lo[i], hi[i]);
        }
    }

    /// Steps y's free part along p to the first bound a joint outside the working set
    /// meets (or the whole step), updating x; returns that bound.
    fn step_to_blocking(
        &mut self,
        k: usize,
        x0: &[f64],
        lo: &[f64],
        hi: &[f64],
        tol: &[f64],
    ) -> Option<(usize, f64)> {
        let (n, r) = (self.z.rows(), self.z.cols());
        let (mut alpha, mut blocking) = (1.0f64, None);
        for i in 0..n {
            if self.in_working[i] {
                continue;
            }
            let zp = dot(&self.z.row(i)[k..r], &self.p[k..r]);
            if zp.abs() <= 1e-15 {
                continue;
            }
            let (room, side) = if zp > 0.0 {
                (hi[i] - self.x[i], 1.0)
            } else {
                (lo[i] - self.x[i], -1.0)
            };
            let reach = (room / zp).max(0.0);
            if reach < alpha {
                alpha = reach;
                blocking = Some((i, side));
            }
        }
        for t in k..r {
            self.y[t] += alpha * self.p[t];
        }
        for i in 0..n {
            let dz = dot(&self.z.row(i)[..r], &self.y[..r]);
            self.x[i] = (x0[i] + dz).clamp(lo[i] - tol[i], hi[i] + tol[i]);
        }
        blocking
    }

    /// Adds a bound on `joint` to the working set: one reflection of B's and C's free
    /// columns (and of y's free part, so that B y is unchanged) leaves the joint's row of B
    /// with a single free entry, which the bound then fixes.
    fn add_bound(&mut self, joint: usize, side: f64, r: usize) {
        let k = self.working.len();
        let Some(beta) = self.absorb(joint, k, r) else {
            return; // the free space cannot move this joint
        };
        let f = r - k;
        let w = beta * dot(&self.y[k..r], &self.hh[..f]);
        for (yt, v) in self.y[k..r].iter_mut().zip(&self.hh[..f]) {
            *yt -= w * v;
        }
        self.working.push((joint, side));
        self.in_working[joint] = true;
    }

    /// Reflects B's and C's columns k..r so that only column k moves `joint`; the
    /// reflection stays in `hh`. Returns its β, or `None` (nothing reflected) when those
    /// columns cannot move the joint at all.
    fn absorb(&mut self, joint: usize, k: usize, r: usize) -> Option<f64> {
        let f = r - k;
        self.hh[..f].copy_from_slice(&self.z.row(joint)[k..r]);
        let (beta, alpha) = make_householder(&mut self.hh[..f]);
        if alpha == 0.0 {
            return None;
        }
        reflect_columns(&mut self.z, k, &self.hh[..f], beta);
        reflect_columns(&mut self.a, k, &self.hh[..f], beta);
        self.z[(joint, k)] = alpha;
        for t in k + 1..r {
            self.z[(joint, t)] = 0.0;
        }
        Some(beta)
    }

    /// Drops the working set's `j`-th bound: B and C are rebuilt from Z and A with the
    /// other bounds in their order, and y re-expressed so that the joint motion B y stays.
    fn drop_bound(&mut self, j: usize, n: usize, r: usize) {
        for i in 0..n {
            self.d[i] = dot(&self.z.row(i)[..r], &self.y[..r]);
        }
        let (joint, _) = self.working.remove(j);
        self.in_working[joint] = false;
        self.z.copy_from(&self.z0);
        self.a.copy_from(&self.a0);
        for q in 0..self.working.len() {
            self.absorb(self.working[q].0, q, r);
        }
        // B has orthonormal columns: y = Bᵀ d.
        for t in 0..r {
            self.y[t] = (0..n).map(|i| self.z[(i, t)] * self.d[i]).sum();
        }
    }

    /// g = Cᵀ (C y − c) + μ y: the gradient in y.
    fn gradient(&mut self, r: usize, m: usize, mu: f64) {
        for l in 0..m {
            self.resid[l] = dot(&self.a.row(l)[..r], &self.y[..r]) - self.c[l];
        }
        for t in 0..r {
            let atr: f64 = (0..m).map(|l| self.a[(l, t)] * self.resid[l]).sum();
            self.g[t] = atr + mu * self.y[t];
        }
    }

    /// The step p in the free coordinates k..r: (C_Fᵀ C_F + μ I) p_F = −g_F.
    fn reduced_step(&mut self, k: usize, r: usize, m: usize, mu: f64) {
        let f = r - k;
        self.p[..r].fill(0.0);
        if f == 0 {
            return;
        }
        self.h.reshape(f, f);
        for i in 0..f {
            for j in 0..=i {
                let v: f64 = (0..m)
                    .map(|l| self.a[(l, k + i)] * self.a[(l, k + j)])
                    .sum::<f64>()
                    + if i == j { mu } else { 0.0 };
                self.h[(i, j)] = v;
            }
            self.u[i] = -self.g[k + i];
        }
        // Cholesky in place (lower triangle), then the two triangular solves.
        for j in 0..f {
            let mut d = self.h[(j, j)];
            for q in 0..j {
                d -= self.h[(j, q)] * self.h[(j, q)];
            }
            let d = d.max(mu).sqrt();
            self.h[(j, j)] = d;
            for i in j + 1..f {
                let mut v = self.h[(i, j)];
                for q in 0..j {
                    v -= self.h[(i, q)] * self.h[(j, q)];
                }
                self.h[(i, j)] = v / d;
            }
        }
        for i in 0..f {
            let mut v = self.u[i];
            for q in 0..i {
                v -= self.h[(i, q)] * self.u[q];
            }
            self.u[i] = v / self.h[(i, i)];
        }
        for i in (0..f).rev() {
            let mut v = self.u[i];
            for q in i + 1..f {
                v -= self.h[(q, i)] * self.u[q];
            }
            self.u[i] = v / self.h[(i, i)];
        }
        self.p[k..r].copy_from_slice(&self.u[..f]);
    }

    /// At a stationary point the gradient's first k coordinates are Σⱼ νⱼ (row of B of
    /// the j-th bound), a triangular system solved from the last bound back. A bound is
    /// held rightly when ν ≤ 0 at an upper and ν ≥ 0 at a lower bound; returns the
    /// working-set index of the one most wrongly held, if any.
    fn wrong_multiplier(&mut self, k: usize) -> Option<usize> {
        if k == 0 {
            return None;
        }
        for c in (0..k).rev() {
            let mut v = self.g[c];
            for j in c + 1..k {
                v -= self.nu[j] * self.z[(self.working[j].0, c)];
            }
            self.nu[c] = v / self.z[(self.working[c].0, c)];
        }
        let g_scale = self.g.iter().take(k).fold(1e-300f64, |s, v| s.max(v.abs()));
        let mut worst = None;
        let mut worst_by = 1e-9 * g_scale;
        for j in 0..k {
            let wrong = self.working[j].1 * self.nu[j];
            if wrong > worst_by {
                worst_by = wrong;
                worst = Some(j);
            }
        }
        worst
    }
}
