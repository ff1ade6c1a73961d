//! pivot's errors as the Python exceptions of `pivot.errors`, made there (so that they can
//! derive from both `PivotError` and the built-in they refine) and raised from here with
//! their location as attributes.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::IntoPyObjectExt;

/// The exception `name` of `pivot.errors`, made with `message` and the keyword attributes.
fn raise(py: Python<'_>, name: &str, message: String, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    let made = (|| -> PyResult<PyErr> {
        let class = py.import("pivot.errors")?.getattr(name)?;
        let kwargs = PyDict::new(py);
        for (k, v) in attrs {
            kwargs.set_item(*k, v)?;
        }
        let value = class.call((message,), Some(&kwargs))?;
        Ok(PyErr::from_value(value))
    })();
    made.unwrap_or_else(|e| e)
}

/// An attribute's value (`None` for a missing one).
fn value<'py>(py: Python<'py>, v: impl IntoPyObject<'py>) -> Py<PyAny> {
    v.into_py_any(py).unwrap_or_else(|_| py.None())
}

/// A scene that cannot load: `SceneError` with the file, line, column and key, its text
/// the command line's message.
pub fn scene_error(py: Python<'_>, e: &pivot_twin::SceneError) -> PyErr {
    let attrs = [
        ("file", value(py, e.file.as_str())),
        ("line", value(py, e.line)),
        ("column", value(py, e.column)),
        ("key", value(py, e.key.as_deref())),
        ("detail", value(py, e.message.as_str())),
    ];
    raise(py, "SceneError", e.to_string(), &attrs)
}

/// A bad argument (shape, length, a non-finite number): `InputError` naming it.
pub fn input_error(py: Python<'_>, argument: &str, message: impl Into<String>) -> PyErr {
    let message = format!("{argument}: {}", message.into());
    let attrs = [("argument", value(py, argument))];
    raise(py, "InputError", message, &attrs)
}

/// A URDF that gives no chain: `UrdfError` with the file and, where known, the line.
pub fn urdf_error(py: Python<'_>, e: &pivot_kinematics::KinematicsError, file: &str) -> PyErr {
    use pivot_kinematics::KinematicsError as K;
    let line = match e {
        K::Parse { line, .. } => *line,
        _ => None,
    };
    let attrs = [("file", value(py, file)), ("line", value(py, line))];
    raise(py, "UrdfError", e.to_string(), &attrs)
}

/// A run that could not go on (a file it could not write, a plant that failed).
pub fn run_error(py: Python<'_>, message: impl Into<String>) -> PyErr {
    raise(py, "RunError", message.into(), &[])
}

/// A stack the solver refused (its message names the task or joint).
pub fn solve_error(py: Python<'_>, message: impl Into<String>) -> PyErr {
    raise(py, "SolveError", message.into(), &[])
}
