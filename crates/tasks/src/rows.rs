//! The caller-owned buffers an acceleration-level task writes each period.

use nalgebra::{DMatrix, DVector};

/// A biased task's rows, J q̈ = s ẍ + b: the Jacobian (rows × n), the target ẍ and the
/// bias b (one entry per row), sized by the caller once.
#[derive(Debug)]
pub struct BiasedRows<'a> {
    pub jacobian: &'a mut DMatrix<f64>,
    pub target: &'a mut DVector<f64>,
    pub bias: &'a mut DVector<f64>,
}
