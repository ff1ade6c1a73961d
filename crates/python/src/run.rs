//! `Scene.run` and its answer, `pivot.Run`: the log as arrays, the summary as a dict.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::run_error;
use crate::interrupt::{interruptible, Progress};

/// A finished run: `log` (log.csv's columns as numpy arrays), `summary` (summary.json as
/// a dict), `passed` and `failures` (the assertions that failed).
#[pyclass(module = "pivot", name = "Run", frozen)]
pub struct Run {
    log: Py<PyDict>,
    summary: Py<PyAny>,
    passed: bool,
    out: Option<PathBuf>,
}

#[pymethods]
impl Run {
    /// log.csv's columns by name, one numpy array each, periods along the first axis.
    #[getter]
    fn log(&self, py: Python<'_>) -> Py<PyDict> {
        self.log.clone_ref(py)
    }

    /// summary.json as a dict (the same keys and numbers).
    #[getter]
    fn summary(&self, py: Python<'_>) -> Py<PyAny> {
        self.summary.clone_ref(py)
    }

    /// The run completed and every assertion of the scene held.
    #[getter]
    fn passed(&self) -> bool {
        self.passed
    }

    /// The assertions that failed, as the summary's entries (name, value, bound, time).
    #[getter]
    fn failures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let failed = PyList::empty(py);
        let summary = self.summary.bind(py);
        for a in summary.get_item("assertions")?.try_iter()? {
            let a = a?;
            if !a.get_item("passed")?.is_truthy()? {
                failed.append(a)?;
            }
        }
        Ok(failed)
    }

    /// Where the run's files are, when it wrote any.
    #[getter]
    fn out(&self) -> Option<PathBuf> {
        self.out.clone()
    }

    /// The log as a pandas DataFrame (pandas must be installed).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err(
                "Run.to_pandas needs pandas: pip install pandas",
            )
        })?;
        pandas.call_method1("DataFrame", (self.log.bind(py),))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let periods = self
            .summary
            .bind(py)
            .get_item("steps")
            .map(|s| s.to_string())
            .unwrap_or_default();
        let verdict = if self.passed { "passed" } else { "failed" };
        format!("Run({periods} periods, {verdict})")
    }
}

/// Runs `scene` on a thread of its own (see `interrupt`), as `pivot run` would.
pub fn run_scene(
    py: Python<'_>,
    scene: &pivot_twin::Scene,
    out: Option<PathBuf>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Run> {
    let stop = AtomicBool::new(false);
    let counter = Progress::default();
    counter.total.store(scene.steps, Ordering::Relaxed);
    let callback = progress_callback(py, progress)?;
    let out_dir = out.clone();
    let result = interruptible(py, &stop, &counter, callback.as_ref(), || {
        let mut tick = |done: usize, _total: usize| counter.done.store(done, Ordering::Relaxed);
        let options = pivot_twin::RunOptions {
            log: out_dir.is_some() && scene.file.outputs.log,
            plots: out_dir.is_some() && scene.file.outputs.plots,
            timing: out_dir.is_some() && scene.file.outputs.timing,
            out_dir,
            stop: Some(&stop),
            progress: Some(&mut tick),
            ..pivot_twin::RunOptions::default()
        };
        pivot_twin::run(scene, options)
    })?;
    let result = result.map_err(|e| run_error(py, e.to_string()))?;
    let summary = json_to_py(
        py,
        &serde_json::to_string(&result.summary).expect("summaries serialize"),
    )?;
    let log = crate::log::log_dict(py, &result.trace, scene)?;
    Ok(Run {
        log: log.unbind(),
        summary: summary.unbind(),
        passed: result.summary.passed(),
        out,
    })
}

/// `True` means a progress line on stderr; a callable is called with (done, total).
fn progress_callback<'py>(
    py: Python<'py>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    match progress {
        None => Ok(None),
        Some(p) if p.is_callable() => Ok(Some(p.clone())),
        Some(p) if p.is_truthy()? => {
            let line = py.import("pivot._progress")?.getattr("stderr_line")?;
            Ok(Some(line))
        }
        Some(_) => Ok(None),
    }
}

/// JSON text as Python objects (`json.loads`), so that a dict equals the file's.
pub fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}
