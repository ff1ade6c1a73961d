//! `pivot.solve`: one SNS stack, as `pivot solve` solves each of its problems.

use nalgebra::{DMatrix, DVector};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use pivot_sns::{Solver, Task};

use crate::arrays::dense;
use crate::errors::{input_error, solve_error};

/// The joint velocity of a stack of tasks, highest priority first, within `lo ≤ dq ≤ hi`.
/// `tasks` is a sequence of `(J, dx)`: J (m × n) and its target dx (m). Returns
/// `(dq, scales, statuses, residuals, saturated)`, which `pivot.solve` names.
#[pyfunction]
#[pyo3(signature = (tasks, lo, hi))]
pub fn solve<'py>(
    py: Python<'py>,
    tasks: &Bound<'py, PyAny>,
    lo: &Bound<'py, PyAny>,
    hi: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyTuple>> {
    let lo = dense(py, lo, "lo")?;
    let hi = dense(py, hi, "hi")?;
    if lo.shape.len() != 1 || lo.shape[0] == 0 {
        return Err(input_error(
            py,
            "lo",
            format!("needs a vector of n > 0 bounds, got shape {:?}", lo.shape),
        ));
    }
    let n = lo.shape[0];
    if hi.shape != lo.shape {
        return Err(input_error(
            py,
            "hi",
            format!("needs shape {:?} as lo, got {:?}", lo.shape, hi.shape),
        ));
    }
    if let Some(i) = (0..n).find(|&i| lo.values[i] > hi.values[i]) {
        let msg = format!(
            "lo[{i}] = {} is above hi[{i}] = {}",
            lo.values[i], hi.values[i]
        );
        return Err(input_error(py, "lo", msg));
    }
    let (jacobians, targets) = stack(py, tasks, n)?;
    let views: Vec<Task> = jacobians
        .iter()
        .zip(&targets)
        .map(|(j, dx)| Task::new(j, dx))
        .collect();
    let mut solver = Solver::default();
    let sol = solver
        .solve(&views, &lo.values, &hi.values)
        .map_err(|e| solve_error(py, e.to_string()))?;
    let dq = PyArray1::from_iter(py, sol.dq.iter().copied());
    let scales = PyArray1::from_iter(py, sol.tasks.iter().map(|t| t.scale));
    let statuses: Vec<&str> = sol.tasks.iter().map(|t| t.status.name()).collect();
    let residuals = PyArray1::from_iter(py, sol.tasks.iter().map(|t| t.residual));
    let saturated: Vec<usize> = sol.saturated.to_vec();
    PyTuple::new(
        py,
        [
            dq.into_any(),
            scales.into_any(),
            statuses.into_pyobject(py)?.into_any(),
            residuals.into_any(),
            saturated.into_pyobject(py)?.into_any(),
        ],
    )
}

/// The tasks' Jacobians and their targets, highest priority first.
type Stack = (Vec<DMatrix<f64>>, Vec<DVector<f64>>);

/// The tasks' Jacobians and targets, each checked against n joints.
fn stack(py: Python<'_>, tasks: &Bound<'_, PyAny>, n: usize) -> PyResult<Stack> {
    let mut jacobians = Vec::new();
    let mut targets = Vec::new();
    let items = tasks
        .try_iter()
        .map_err(|_| input_error(py, "tasks", "needs a sequence of (J, dx) pairs"))?;
    for (k, item) in items.enumerate() {
        let item = item?;
        let pair: (Bound<'_, PyAny>, Bound<'_, PyAny>) = item
            .extract()
            .map_err(|_| input_error(py, &format!("tasks[{k}]"), "needs a pair (J, dx)"))?;
        let j = dense(py, &pair.0, &format!("tasks[{k}].J"))?;
        let dx = dense(py, &pair.1, &format!("tasks[{k}].dx"))?;
        if j.shape.len() != 2 || j.shape[1] != n || j.shape[0] == 0 {
            let msg = format!("needs shape (m, {n}) with m > 0, got {:?}", j.shape);
            return Err(input_error(py, &format!("tasks[{k}].J"), msg));
        }
        if dx.shape != [j.shape[0]] {
            let msg = format!(
                "needs {} numbers (J's rows), got shape {:?}",
                j.shape[0], dx.shape
            );
            return Err(input_error(py, &format!("tasks[{k}].dx"), msg));
        }
        jacobians.push(DMatrix::from_row_slice(j.shape[0], n, &j.values));
        targets.push(DVector::from_vec(dx.values));
    }
    if jacobians.is_empty() {
        return Err(input_error(py, "tasks", "needs at least one (J, dx) task"));
    }
    Ok((jacobians, targets))
}
