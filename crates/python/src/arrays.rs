//! Arguments from Python as checked numbers, and numbers back as numpy arrays. An argument
//! may be a numpy array of float64 (read in place), any sequence of numbers, or anything
//! `numpy.asarray` takes; a wrong shape or a non-finite entry is an `InputError` naming
//! the argument and the entry.

use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::input_error;

/// A dense float64 array read from `x`: its shape and its entries in C order.
pub struct Dense {
    pub shape: Vec<usize>,
    pub values: Vec<f64>,
}

/// `x` as a float64 array of any shape, every entry finite.
pub fn dense(py: Python<'_>, x: &Bound<'_, PyAny>, argument: &str) -> PyResult<Dense> {
    let np = py.import("numpy")?;
    let array = np
        .call_method1("ascontiguousarray", (x, "float64"))
        .map_err(|e| input_error(py, argument, format!("not an array of numbers ({e})")))?;
    let array = array
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|e| input_error(py, argument, e.to_string()))?;
    let view = array.readonly();
    let shape = view.shape().to_vec();
    let values = view
        .as_slice()
        .map(<[f64]>::to_vec)
        .unwrap_or_else(|_| view.as_array().iter().copied().collect());
    finite(py, &values, &shape, argument)?;
    Ok(Dense { shape, values })
}

/// Fills `out` from `x`, which must hold exactly `out.len()` finite numbers (a float64
/// array is read without a copy through Python; a list or tuple element by element).
pub fn fill(py: Python<'_>, x: &Bound<'_, PyAny>, argument: &str, out: &mut [f64]) -> PyResult<()> {
    if let Ok(a) = x.extract::<PyReadonlyArray1<'_, f64>>() {
        if a.len() == out.len() {
            for (o, v) in out.iter_mut().zip(a.as_array().iter()) {
                *o = *v;
            }
            return finite(py, out, &[out.len()], argument);
        }
    }
    let d = dense(py, x, argument)?;
    if d.shape != [out.len()] {
        let msg = format!("needs {} numbers, got shape {:?}", out.len(), d.shape);
        return Err(input_error(py, argument, msg));
    }
    out.copy_from_slice(&d.values);
    Ok(())
}

/// An `InputError` at the first non-finite entry, by its index.
fn finite(py: Python<'_>, values: &[f64], shape: &[usize], argument: &str) -> PyResult<()> {
    let Some(i) = values.iter().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    let mut rest = i;
    let mut at = Vec::with_capacity(shape.len());
    for d in 0..shape.len() {
        let stride = shape[d + 1..].iter().product::<usize>().max(1);
        at.push((rest / stride).to_string());
        rest %= stride;
    }
    let msg = format!(
        "entry [{}] is {}, not a finite number",
        at.join(", "),
        values[i]
    );
    Err(input_error(py, argument, msg))
}

/// A 1-D float64 array of `values`.
pub fn vector<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// An array of `values` (C order) with `shape`.
pub fn shaped<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_vec(py, values);
    Ok(flat.reshape(shape.to_vec())?.into_any())
}
