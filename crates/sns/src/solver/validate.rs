//! The solver's input checks: shapes, a non-empty box with finite, ordered bounds, finite
//! Jacobians and targets.

use super::{Rest, Task};
use crate::SnsError;

pub(super) fn validate(tasks: &[Task], lo: &[f64], hi: &[f64]) -> Result<(), SnsError> {
    if lo.len() != hi.len() {
        return Err(SnsError::BoxLength {
            lo: lo.len(),
            hi: hi.len(),
        });
    }
    let n = lo.len();
    if n == 0 {
        return Err(SnsError::NoJoints);
    }
    for joint in 0..n {
        for value in [lo[joint], hi[joint]] {
            if !value.is_finite() {
                return Err(SnsError::NonFiniteBox { joint, value });
            }
        }
        if lo[joint] > hi[joint] {
            return Err(SnsError::BoxCrossed {
                joint,
                lo: lo[joint],
                hi: hi[joint],
            });
        }
    }
    for (k, t) in tasks.iter().enumerate() {
        let (rows, cols) = t.jacobian.shape();
        let bias_ok = t.bias.as_ref().is_none_or(|b| b.len() == rows);
        if cols != n || rows != t.target.len() || rows == 0 || !bias_ok {
            return Err(SnsError::TaskShape {
                task: k,
                rows,
                cols,
                target: t.target.len(),
                joints: n,
            });
        }
        for row in 0..rows {
            for col in 0..cols {
                let value = t.jacobian[(row, col)];
                if !value.is_finite() {
                    return Err(SnsError::NonFiniteJacobian {
                        task: k,
                        row,
                        col,
                        value,
                    });
                }
            }
            let value = t.target[row];
            if !value.is_finite() {
                return Err(SnsError::NonFiniteTarget {
                    task: k,
                    row,
                    value,
                });
            }
            let value = t.bias(row);
            if !value.is_finite() {
                return Err(SnsError::NonFiniteBias {
                    task: k,
                    row,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// A rest level has one finite target and one finite, positive weight per joint.
pub(super) fn validate_rest(rest: &Rest, n: usize) -> Result<(), SnsError> {
    if rest.target.len() != n || rest.weights.len() != n {
        return Err(SnsError::RestShape {
            target: rest.target.len(),
            weights: rest.weights.len(),
            joints: n,
        });
    }
    for joint in 0..n {
        let (d, w) = (rest.target[joint], rest.weights[joint]);
        if !d.is_finite() {
            return Err(SnsError::BadRest {
                what: "target",
                joint,
                value: d,
            });
        }
        if !(w.is_finite() && w > 0.0) {
            return Err(SnsError::BadRest {
                what: "weight",
                joint,
                value: w,
            });
        }
    }
    Ok(())
}
