//! Least-norm, damped solves of A z = t for the small matrices of one SNS step.
//!
//! Well-conditioned A (every singular value at least the damping threshold ε) gets the
//! exact pseudo-inverse Aᵀ (A Aᵀ)⁻¹ from a Cholesky factor of the m × m Gram matrix, with
//! one step of iterative refinement (A has at most a task's rows, so this is the cheap,
//! common case; trace((A Aᵀ)⁻¹) ≤ 1/ε² proves σ_min ≥ ε before it is used). Otherwise a
//! one-sided Jacobi SVD gives singular-value-wise damping, σ/(σ² + λ²) with
//! λ² = λ_max² (1 − (σ/ε)²), which is continuous at σ = ε and zero below the rank
//! tolerance, so the answer stays bounded next to algorithmic singularities.

use crate::dense::{dot, ensure_len, Mat};

/// Damping parameters of the pseudo-inverse.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Damping {
    /// ε: singular values below it are damped.
    pub threshold: f64,
    /// λ_max: the damping reached as σ → 0.
    pub max: f64,
    /// Singular values at or below this count as zero.
    pub rank_tol: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
enum Mode {
    #[default]
    Cholesky,
    Svd,
}

#[derive(Clone, Debug, Default)]
pub(crate) struct DampedSolver {
    /// Inverse of the Cholesky factor L of A Aᵀ (lower triangular, m × m).
    l_inv: Mat,
    gram: Mat,
    y: Vec<f64>,
    x: Vec<f64>,
    r: Vec<f64>,
    dz: Vec<f64>,
    w: Mat,
    v: Mat,
    gain: Vec<f64>,
    mode: Mode,
    m: usize,
    f: usize,
    /// How many singular values of the last factored matrix are at least ε, i.e. how many
    /// task directions it inverts exactly (damped ones do not count).
    pub rank: usize,
    /// trace(G)·trace(G⁻¹) ≥ cond(G): above the limit a solve is refined once.
    refine: bool,
}

impl DampedSolver {
    /// Grows every buffer for m × f matrices up to the given size.
    pub fn reserve(&mut self, m: usize, f: usize) {
        self.l_inv.reshape(m, m);
        self.gram.reshape(m, m);
        ensure_len(&mut self.y, m);
        ensure_len(&mut self.x, m);
        ensure_len(&mut self.r, m);
        ensure_len(&mut self.dz, f);
        self.w.reshape(m, f);
        self.v.reshape(f, f);
        ensure_len(&mut self.gain, f);
    }

    /// Factors the m × f block of `a` made of columns `c0..c0+f`. Returns false, leaving
    /// nothing usable, when `full_rank_only` is set and the block is not of full row rank
    /// with every σ ≥ ε (the caller only needs to know that the rank dropped).
    pub fn factor(
        &mut self,
        a: &Mat,
        c0: usize,
        f: usize,
        damping: Damping,
        full_rank_only: bool,
    ) -> bool {
        let m = a.rows();
        self.m = m;
        self.f = f;
        if f >= m && m > 0 && self.factor_cholesky(a, c0, damping) {
            self.mode = Mode::Cholesky;
            self.rank = m;
            return true;
        }
        if full_rank_only {
            self.rank = 0;
            return false;
        }
        self.factor_svd(a, c0, f, damping);
        true
    }

    /// Cholesky of G = A Aᵀ and L⁻¹; true when it proves every σ ≥ ε.
    fn factor_cholesky(&mut self, a: &Mat, c0: usize, damping: Damping) -> bool {
        let (m, f) = (self.m, self.f);
        self.gram.reshape(m, m);
        for i in 0..m {
            let ri = &a.row(i)[c0..c0 + f];
            for j in 0..=i {
                let rj = &a.row(j)[c0..c0 + f];
                self.gram[(i, j)] = dot(ri, rj);
            }
        }
        // In place: the lower triangle of `gram` becomes L.
        for j in 0..m {
            let mut d = self.gram[(j, j)];
            for k in 0..j {
                d -= self.gram[(j, k)] * self.gram[(j, k)];
            }
            if d <= 0.0 || !d.is_finite() {
                return false;
            }
            let ljj = d.sqrt();
            self.gram[(j, j)] = ljj;
            for i in j + 1..m {
                let mut s = self.gram[(i, j)];
                for k in 0..j {
                    s -= self.gram[(i, k)] * self.gram[(j, k)];
                }
                self.gram[(i, j)] = s / ljj;
            }
        }
        // L⁻¹ by forward substitution; ‖L⁻¹‖_F² = trace(G⁻¹) ≥ 1/σ_min².
        self.l_inv.reshape(m, m);
        let mut trace = 0.0;
        for j in 0..m {
            for i in 0..m {
                let v = if i < j {
                    0.0
                } else {
                    let mut s = if i == j { 1.0 } else { 0.0 };
                    for k in j..i {
                        s -= self.gram[(i, k)] * self.l_inv[(k, j)];
                    }
                    s / self.gram[(i, i)]
                };
                self.l_inv[(i, j)] = v;
                trace += v * v;
            }
        }
        let trace_g: f64 = (0..m)
            .map(|i| {
                (0..=i)
                    .map(|k| self.gram[(i, k)] * self.gram[(i, k)])
                    .sum::<f64>()
            })
            .sum();
        // cond(G) ≤ trace(G)·trace(G⁻¹); rounding in G⁻¹ grows with cond(G), so refine
        // only where it could reach the residual tolerance.
        self.refine = trace_g * trace > 1e5;
        trace * damping.threshold * damping.threshold <= 1.0
    }

    fn factor_svd(&mut self, a: &Mat, c0: usize, f: usize, damping: Damping) {
        let m = self.m;
        self.mode = Mode::Svd;
        self.w.reshape(m, f);
        for i in 0..m {
            for j in 0..f {
                self.w[(i, j)] = a[(i, c0 + j)];
            }
        }
        self.v.reshape(f, f);
        self.v.fill(0.0);
        for j in 0..f {
            self.v[(j, j)] = 1.0;
        }
        // One-sided Jacobi: rotate column pairs of W until all are orthogonal; then
        // A = W Vᵀ with ‖w_k‖ = σ_k.
        for _sweep in 0..60 {
            let mut rotated = false;
            for p in 0..f {
                for q in p + 1..f {
                    let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                    for i in 0..m {
                        let (x, y) = (self.w[(i, p)], self.w[(i, q)]);
                        alpha += x * x;
                        beta += y * y;
                        gamma += x * y;
                    }
                    if gamma.abs() <= 1e-15 * (alpha * beta).sqrt() || gamma == 0.0 {
                        continue;
                    }
                    rotated = true;
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let c = 1.0 / (1.0 + t * t).sqrt();
                    let s = c * t;
                    for i in 0..m {
                        let (x, y) = (self.w[(i, p)], self.w[(i, q)]);
                        self.w[(i, p)] = c * x - s * y;
                        self.w[(i, q)] = s * x + c * y;
                    }
                    for i in 0..f {
                        let (x, y) = (self.v[(i, p)], self.v[(i, q)]);
                        self.v[(i, p)] = c * x - s * y;
                        self.v[(i, q)] = s * x + c * y;
                    }
                }
            }
            if !rotated {
                break;
            }
        }
        ensure_len(&mut self.gain, f);
        self.rank = 0;
        for k in 0..f {
            let sigma2: f64 = (0..m).map(|i| self.w[(i, k)] * self.w[(i, k)]).sum();
            let sigma = sigma2.sqrt();
            self.gain[k] = if sigma <= damping.rank_tol {
                0.0
            } else if sigma >= damping.threshold {
                self.rank += 1;
                1.0 / sigma2
            } else {
                let ratio = sigma / damping.threshold;
                let lambda2 = damping.max * damping.max * (1.0 - ratio * ratio);
                1.0 / (sigma2 + lambda2)
            };
        }
    }

    /// z ← A# t (z has f entries, t has m); `a` and `c0` as given to `factor`.
    pub fn solve(&mut self, a: &Mat, c0: usize, t: &[f64], z: &mut [f64]) {
        let (m, f) = (self.m, self.f);
        match self.mode {
            Mode::Cholesky => {
                self.apply_pinv(a, c0, t, z);
                if !self.refine {
                    return;
                }
                // One refinement step: the Gram matrix squares the condition number.
                for i in 0..m {
                    self.r[i] = t[i] - dot(&a.row(i)[c0..c0 + f], &z[..f]);
                }
                let mut dz = std::mem::take(&mut self.dz);
                let r = std::mem::take(&mut self.r);
                self.apply_pinv(a, c0, &r[..m], &mut dz[..f]);
                for k in 0..f {
                    z[k] += dz[k];
                }
                self.dz = dz;
                self.r = r;
            }
            Mode::Svd => {
                z[..f].fill(0.0);
                for k in 0..f {
                    if self.gain[k] == 0.0 {
                        continue;
                    }
                    let wt: f64 = (0..m).map(|i| self.w[(i, k)] * t[i]).sum();
                    let g = self.gain[k] * wt;
                    for (i, zi) in z[..f].iter_mut().enumerate() {
                        *zi += self.v[(i, k)] * g;
                    }
                }
            }
        }
    }

    /// z = Aᵀ L⁻ᵀ L⁻¹ t.
    fn apply_pinv(&mut self, a: &Mat, c0: usize, t: &[f64], z: &mut [f64]) {
        let (m, f) = (self.m, self.f);
        for i in 0..m {
            self.y[i] = (0..=i).map(|k| self.l_inv[(i, k)] * t[k]).sum();
        }
        for k in 0..m {
            let mut s = 0.0;
            for i in k..m {
                s += self.l_inv[(i, k)] * self.y[i];
            }
            self.x[k] = s;
        }
        z[..f].fill(0.0);
        for i in 0..m {
            let w = self.x[i];
            for (zk, ak) in z[..f].iter_mut().zip(&a.row(i)[c0..c0 + f]) {
                *zk += w * ak;
            }
        }
    }
}
