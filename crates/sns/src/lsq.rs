//! Least-norm, damped solves of A z = t for the small matrices of one SNS step.
//!
//! Well-conditioned A (every singular value at least the damping threshold ε) gets the
//! exact pseudo-inverse from a pivoted QR of Aᵀ: the common case, and cheap. Otherwise a
//! one-sided Jacobi SVD gives singular-value-wise damping, σ/(σ² + λ²) with
//! λ² = λ_max² (1 − (σ/ε)²), which is continuous at σ = ε and zero below the rank
//! tolerance, so the answer stays bounded next to algorithmic singularities.

use crate::dense::{ensure_len, Mat, PivotedQr};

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
    Qr,
    Svd,
}

#[derive(Clone, Debug, Default)]
pub(crate) struct DampedSolver {
    qr: PivotedQr,
    w: Mat,
    v: Mat,
    gain: Vec<f64>,
    mode: Mode,
    m: usize,
    f: usize,
    /// How many singular values of the last factored matrix are at least ε, i.e. how many
    /// task directions it inverts exactly (damped ones do not count).
    pub rank: usize,
    /// Whether any singular value was damped (so the solve is not the exact pseudo-inverse).
    pub damped: bool,
}

impl DampedSolver {
    /// Grows every buffer for m × f matrices up to the given size.
    pub fn reserve(&mut self, m: usize, f: usize) {
        self.qr.reserve(f, m);
        self.w.reshape(m, f);
        self.v.reshape(f, f);
        ensure_len(&mut self.gain, f);
    }

    /// Factors the m × f block of `a` made of columns `c0..c0+f`.
    pub fn factor(&mut self, a: &Mat, c0: usize, f: usize, damping: Damping) {
        let m = a.rows();
        self.m = m;
        self.f = f;
        self.damped = false;
        if f >= m && m > 0 {
            self.qr
                .factor(f, m, |i, j| a[(j, c0 + i)], damping.rank_tol);
            if self.qr.rank == m && self.inverse_norm_bound() * damping.threshold <= 1.0 {
                self.mode = Mode::Qr;
                self.rank = m;
                return;
            }
        }
        self.factor_svd(a, c0, f, damping);
    }

    /// An upper bound on 1/σ_min(R): the Frobenius norm of R⁻¹ (R is m × m, full rank).
    fn inverse_norm_bound(&self) -> f64 {
        let r = &self.qr.a;
        let m = self.m;
        let mut sum = 0.0;
        // Column j of R⁻¹ by back substitution on e_j; entries below j are zero.
        for j in 0..m {
            let mut x = [0.0f64; 32];
            if m > x.len() {
                return f64::INFINITY; // beyond the fast path's size; take the SVD path
            }
            for i in (0..=j).rev() {
                let mut s = if i == j { 1.0 } else { 0.0 };
                for k in i + 1..=j {
                    s -= r[(i, k)] * x[k];
                }
                x[i] = s / r[(i, i)];
                sum += x[i] * x[i];
            }
        }
        sum.sqrt()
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
                self.damped = true;
                let ratio = sigma / damping.threshold;
                let lambda2 = damping.max * damping.max * (1.0 - ratio * ratio);
                1.0 / (sigma2 + lambda2)
            };
        }
    }

    /// z ← A# t (z has f entries, t has m).
    pub fn solve(&self, t: &[f64], z: &mut [f64]) {
        let (m, f) = (self.m, self.f);
        match self.mode {
            Mode::Qr => {
                let r = &self.qr.a;
                // Rᵀ u = Pᵀ t (forward substitution), then z = Q [u; 0].
                for k in 0..m {
                    let mut s = t[self.qr.perm[k]];
                    for i in 0..k {
                        s -= r[(i, k)] * z[i];
                    }
                    z[k] = s / r[(k, k)];
                }
                z[m..f].fill(0.0);
                self.qr.apply_q(&mut z[..f]);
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
}
