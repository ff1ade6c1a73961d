//! Small dense linear algebra on preallocated buffers: what the solver needs, nothing
//! more, and nothing that allocates once the buffers have grown to the problem size.

use std::ops::{Index, IndexMut};

/// Row-major matrix whose storage only ever grows.
#[derive(Clone, Debug, Default)]
pub(crate) struct Mat {
    data: Vec<f64>,
    rows: usize,
    cols: usize,
}

impl Mat {
    /// Sets the shape; contents are unspecified afterwards. Allocates only to grow.
    pub fn reshape(&mut self, rows: usize, cols: usize) {
        if self.data.len() < rows * cols {
            self.data.resize(rows * cols, 0.0);
        }
        self.rows = rows;
        self.cols = cols;
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        &mut self.data[i * self.cols..(i + 1) * self.cols]
    }

    pub fn fill(&mut self, value: f64) {
        let len = self.rows * self.cols;
        self.data[..len].fill(value);
    }

    pub fn copy_from(&mut self, other: &Mat) {
        self.reshape(other.rows, other.cols);
        let len = other.rows * other.cols;
        self.data[..len].copy_from_slice(&other.data[..len]);
    }
}

impl Index<(usize, usize)> for Mat {
    type Output = f64;
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        debug_assert!(i < self.rows && j < self.cols);
        &self.data[i * self.cols + j]
    }
}

impl IndexMut<(usize, usize)> for Mat {
    #[inline]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        debug_assert!(i < self.rows && j < self.cols);
        &mut self.data[i * self.cols + j]
    }
}

/// Dot product with four partial sums: the vectors here are short, so a single chain of
/// dependent additions would dominate. Fixed order, so results are reproducible.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        for k in 0..4 {
            acc[k] += a[4 * c + k] * b[4 * c + k];
        }
    }
    for i in 4 * chunks..n {
        acc[i - 4 * chunks] += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// Grows `v` to at least `len` entries (allocation only on growth).
pub(crate) fn ensure_len(v: &mut Vec<f64>, len: usize) {
    if v.len() < len {
        v.resize(len, 0.0);
    }
}

/// Makes room for `total` elements in all (`Vec::reserve` counts beyond the length).
pub(crate) fn reserve_total<T>(v: &mut Vec<T>, total: usize) {
    v.reserve(total.saturating_sub(v.len()));
}

/// Turns `x` into a Householder vector v in place and returns (β, α) such that
/// (I − β v vᵀ) x = α e₁ for the original x. β = 0 when x is zero.
pub(crate) fn make_householder(x: &mut [f64]) -> (f64, f64) {
    let norm = dot(x, x).sqrt();
    if norm == 0.0 {
        return (0.0, 0.0);
    }
    let alpha = if x[0] > 0.0 { -norm } else { norm };
    x[0] -= alpha;
    let vtv = dot(x, x);
    (2.0 / vtv, alpha)
}

/// Applies (I − β v vᵀ) from the right to columns `c0..c0+v.len()` of every row of `m`.
pub(crate) fn reflect_columns(m: &mut Mat, c0: usize, v: &[f64], beta: f64) {
    if beta == 0.0 {
        return;
    }
    for i in 0..m.rows() {
        let row = &mut m.row_mut(i)[c0..c0 + v.len()];
        let w = beta * dot(row, v);
        for (x, vi) in row.iter_mut().zip(v) {
            *x -= w * vi;
        }
    }
}

/// Householder QR with column pivoting, K P = Q R, of a small matrix K (rows × cols).
///
/// Used for least-norm solves (on Aᵀ) and for null-space bases (Q's trailing columns).
#[derive(Clone, Debug, Default)]
pub(crate) struct PivotedQr {
    /// R in the upper triangle after `factor`.
    pub a: Mat,
    /// Householder vectors, one per row (entries k..rows of row k).
    v: Mat,
    beta: Vec<f64>,
    pub perm: Vec<usize>,
    norms: Vec<f64>,
    steps: usize,
    pub rank: usize,
    /// Column pivoting (rank-revealing); off for systems known to be square and regular,
    /// where only a failed diagonal needs detecting.
    pub pivoting: bool,
}

impl PivotedQr {
    /// A rank-revealing (column-pivoted) factorization.
    pub fn pivoted() -> Self {
        Self {
            pivoting: true,
            ..Self::default()
        }
    }

    /// Grows every buffer for matrices up to rows × cols.
    pub fn reserve(&mut self, rows: usize, cols: usize) {
        self.a.reshape(rows, cols);
        self.v.reshape(rows.min(cols).max(1), rows.max(1));
        ensure_len(&mut self.beta, rows.min(cols));
        ensure_len(&mut self.norms, cols);
        reserve_total(&mut self.perm, cols);
    }

    /// Factors the rows × cols matrix given entry-wise by `entry`; `rank_tol` is the
    /// absolute size below which a diagonal of R counts as zero.
    pub fn factor(
        &mut self,
        rows: usize,
        cols: usize,
        entry: impl Fn(usize, usize) -> f64,
        rank_tol: f64,
    ) {
        self.a.reshape(rows, cols);
        for i in 0..rows {
            for j in 0..cols {
                self.a[(i, j)] = entry(i, j);
            }
        }
        let steps = rows.min(cols);
        self.v.reshape(steps.max(1), rows.max(1));
        ensure_len(&mut self.beta, steps);
        ensure_len(&mut self.norms, cols);
        self.perm.clear();
        self.perm.extend(0..cols);
        self.rank = 0;
        for k in 0..steps {
            // Pivot: the remaining column of largest norm below row k.
            let mut best = k;
            if self.pivoting {
                let mut best_norm = -1.0;
                for j in k..cols {
                    let s: f64 = (k..rows).map(|i| self.a[(i, j)] * self.a[(i, j)]).sum();
                    self.norms[j] = s;
                    if s > best_norm {
                        best_norm = s;
                        best = j;
                    }
                }
            }
            if best != k {
                for i in 0..rows {
                    let t = self.a[(i, k)];
                    self.a[(i, k)] = self.a[(i, best)];
                    self.a[(i, best)] = t;
                }
                self.perm.swap(k, best);
            }
            let v = &mut self.v.row_mut(k)[k..rows];
            for (i, vi) in v.iter_mut().enumerate() {
                *vi = self.a[(k + i, k)];
            }
            let (beta, alpha) = make_householder(v);
            self.beta[k] = beta;
            self.a[(k, k)] = if beta == 0.0 { self.a[(k, k)] } else { alpha };
            for i in k + 1..rows {
                self.a[(i, k)] = 0.0;
            }
            for j in k + 1..cols {
                let v = &self.v.row(k)[k..rows];
                let w: f64 = beta
                    * (k..rows)
                        .zip(v)
                        .map(|(i, vi)| self.a[(i, j)] * vi)
                        .sum::<f64>();
                for (i, vi) in (k..rows).zip(v) {
                    self.a[(i, j)] -= w * vi;
                }
            }
            if self.a[(k, k)].abs() > rank_tol {
                self.rank = k + 1;
            } else {
                // Pivoting sorts the diagonal; everything after is below tolerance too.
                break;
            }
        }
        // Q is the product of the reflections applied (one more than the rank when the
        // loop stopped early); it is orthogonal either way, so its trailing columns from
        // `rank` on are an orthonormal basis of the complement of K's column space.
        self.steps = if self.rank < steps {
            self.rank + 1
        } else {
            steps
        };
    }

    /// Least squares K x ≈ b for a factored K of full column rank: on return the first
    /// `cols` entries of `b` hold x in pivoted order (x[perm[k]] = b[k]). False when the
    /// residual exceeds `tol` in some component, i.e. K x = b has no solution.
    pub fn solve_consistent(&self, b: &mut [f64], tol: f64) -> bool {
        let (rows, cols) = (self.a.rows(), self.a.cols());
        self.apply_qt(&mut b[..rows]);
        if b[cols..rows].iter().any(|v| v.abs() > tol) {
            return false;
        }
        for k in (0..cols).rev() {
            let mut v = b[k];
            for j in k + 1..cols {
                v -= self.a[(k, j)] * b[j];
            }
            b[k] = v / self.a[(k, k)];
        }
        true
    }

    /// x ← Qᵀ x (x has `rows` entries).
    pub fn apply_qt(&self, x: &mut [f64]) {
        for k in 0..self.steps {
            let v = &self.v.row(k)[k..self.a.rows()];
            let w = self.beta[k] * dot(&x[k..self.a.rows()], v);
            for (xi, vi) in x[k..self.a.rows()].iter_mut().zip(v) {
                *xi -= w * vi;
            }
        }
    }
}
