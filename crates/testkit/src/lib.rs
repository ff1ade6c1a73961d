//! Seeded random numbers and matrices shared by pivot's tests and benchmarks.
//!
//! A tiny self-contained generator (SplitMix64) keeps every randomized test reproducible
//! from its seed alone, independent of any external crate's stream changes.
//!
//! ```
//! use pivot_testkit::Rng;
//!
//! let (mut a, mut b) = (Rng::seeded(7), Rng::seeded(7));
//! assert_eq!(a.next_u64(), b.next_u64()); // the same seed, the same stream
//! let x = a.uniform(-1.0, 1.0);
//! assert!((-1.0..1.0).contains(&x));
//! ```

use nalgebra::{DMatrix, DVector};

mod once;
pub use once::OncePerKey;

/// SplitMix64: small, fast, and good enough for test-case generation.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
}

impl Rng {
    pub fn seeded(seed: u64) -> Self {
        Self {
            state: seed ^ 0x9E37_79B9_7F4A_7C15,
        }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.uniform(lo, hi))
    }

    pub fn gaussian_matrix(&mut self, rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| self.normal())
    }

    /// A rows x cols matrix with orthonormal columns (rows >= cols).
    pub fn orthonormal_columns(&mut self, rows: usize, cols: usize) -> DMatrix<f64> {
        assert!(rows >= cols, "orthonormal_columns needs rows >= cols");
        let q = self.gaussian_matrix(rows, cols).qr().q();
        q.columns(0, cols).into_owned()
    }

    /// An m x n matrix (m <= n) with the given singular values, in random directions.
    pub fn matrix_with_singular_values(
        &mut self,
        m: usize,
        n: usize,
        sigma: &[f64],
    ) -> DMatrix<f64> {
        assert_eq!(sigma.len(), m.min(n));
        let u = self.orthonormal_columns(m, m.min(n));
        let v = self.orthonormal_columns(n, m.min(n));
        u * DMatrix::from_diagonal(&DVector::from_column_slice(sigma)) * v.transpose()
    }

    /// An m x n matrix whose singular values are drawn uniformly from [lo, hi].
    pub fn well_conditioned(&mut self, m: usize, n: usize, lo: f64, hi: f64) -> DMatrix<f64> {
        let sigma: Vec<f64> = (0..m.min(n)).map(|_| self.uniform(lo, hi)).collect();
        self.matrix_with_singular_values(m, n, &sigma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_unit_in_range() {
        let mut a = Rng::seeded(7);
        let mut b = Rng::seeded(7);
        for _ in 0..1000 {
            let x = a.unit();
            assert_eq!(x, b.unit());
            assert!((0.0..1.0).contains(&x));
        }
        assert_ne!(Rng::seeded(1).next_u64(), Rng::seeded(2).next_u64());
    }

    #[test]
    fn singular_values_are_the_requested_ones() {
        let mut rng = Rng::seeded(3);
        let j = rng.matrix_with_singular_values(3, 7, &[1.5, 0.9, 0.5]);
        let mut s: Vec<f64> = j.singular_values().iter().copied().collect();
        s.sort_by(|a, b| b.partial_cmp(a).unwrap());
        for (got, want) in s.iter().zip([1.5, 0.9, 0.5]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }
}

/// A random SNS stack: tasks highest priority first and a velocity box around zero.
#[derive(Clone, Debug)]
pub struct StackProblem {
    pub jacobians: Vec<DMatrix<f64>>,
    pub targets: Vec<DVector<f64>>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl Rng {
    /// A stack over `n` joints with tasks of `rows[k]` rows: Jacobians with singular
    /// values in [0.5, 1.5], task targets of norm up to `speed`, and an asymmetric box
    /// with half-widths in [0.05, 1] rad/s. Small `speed` gives free problems, large
    /// `speed` saturating and scaling ones.
    pub fn stack_problem(&mut self, n: usize, rows: &[usize], speed: f64) -> StackProblem {
        let jacobians: Vec<DMatrix<f64>> = rows
            .iter()
            .map(|&m| self.well_conditioned(m, n, 0.5, 1.5))
            .collect();
        let targets = rows
            .iter()
            .map(|&m| {
                let d = DVector::from_fn(m, |_, _| self.normal());
                let norm = d.norm().max(1e-12);
                d * (speed * self.unit() / norm)
            })
            .collect();
        let lo = (0..n).map(|_| -self.uniform(0.05, 1.0)).collect();
        let hi = (0..n).map(|_| self.uniform(0.05, 1.0)).collect();
        StackProblem {
            jacobians,
            targets,
            lo,
            hi,
        }
    }
}

/// A fixed chain of `n` dependent multiply-adds: benchmarked beside the real work, it turns
/// this shared machine's drifting speed into a unit, so runs can be compared by ratio.
#[inline(never)]
pub fn dependent_chain(n: usize, seed: f64) -> f64 {
    let mut x = seed;
    for _ in 0..n {
        x = x * 0.999_999_9 + 1e-9;
    }
    x
}

/// A global allocator wrapper that counts allocations made on threads that opted in, so a
/// test can prove a hot path allocates nothing. Install it in a test binary with
/// `#[global_allocator] static A: CountingAllocator = CountingAllocator;`.
pub struct CountingAllocator;

thread_local! {
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    /// This thread's allocations while counting: per thread, so that tests counting at the
    /// same time in one binary do not see each other's.
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

impl CountingAllocator {
    /// Runs `f` with counting on for this thread; returns its result and the allocations
    /// (and reallocations) it made. Other threads (the test harness's, other tests') are not
    /// counted.
    pub fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
        let before = ALLOCATIONS.with(std::cell::Cell::get);
        COUNTING.with(|c| c.set(true));
        let r = f();
        COUNTING.with(|c| c.set(false));
        (r, ALLOCATIONS.with(std::cell::Cell::get) - before)
    }

    fn note() {
        if COUNTING.with(std::cell::Cell::get) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
    }
}

unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        Self::note();
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        Self::note();
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}
