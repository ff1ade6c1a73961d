//! A run's log.csv as a dict of numpy arrays, one per column, periods along the first
//! axis: floats as float64, flags as bool, task statuses as str, the saturated joints as
//! a uint64 bit mask (joint j at bit j).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use pivot_twin::record::log_columns::{columns, ColumnValues};
use pivot_twin::record::trace::Trace;

/// The trace's rows as log.csv's columns.
pub fn log_dict<'py>(
    py: Python<'py>,
    trace: &Trace,
    scene: &pivot_twin::Scene,
) -> PyResult<Bound<'py, PyDict>> {
    let acceleration = scene.controller.level == pivot_control::Level::Acceleration;
    let dict = PyDict::new(py);
    for column in columns(trace, &scene.joint_names(), acceleration) {
        let array: Bound<'py, PyAny> = match column.values {
            ColumnValues::Real(v) => PyArray1::from_vec(py, v).into_any(),
            ColumnValues::Flag(v) => PyArray1::from_vec(py, v).into_any(),
            ColumnValues::Mask(v) => PyArray1::from_vec(py, v).into_any(),
            ColumnValues::Status(v) => {
                let np = py.import("numpy")?;
                np.call_method1("array", (v, "U"))?
            }
        };
        dict.set_item(column.name, array)?;
    }
    Ok(dict)
}
