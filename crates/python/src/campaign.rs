//! `pivot.campaign`: a campaign spec's cases run on worker threads, as `pivot campaign`
//! runs them, with the aggregate as a dict and the cases as arrays.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use pivot_twin::campaign::{run_cases, Aggregate, CampaignSpec, CaseRecord, Selection};

use crate::errors::scene_error;
use crate::interrupt::{interruptible, Progress};

/// Runs every case of the campaign spec at `spec` on `workers` threads. Returns
/// `(aggregate, cases)`: the aggregate as `pivot campaign` writes it (a dict), and the
/// cases as arrays — `case`, `passed`, `completed`, `periods`, `stop_kind` ("" when it ran
/// to its end) and one float64 array per metric (NaN where not measured). Ctrl-C stops
/// the cases under way and raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (spec, workers = 2, progress = None))]
pub fn campaign<'py>(
    py: Python<'py>,
    spec: PathBuf,
    workers: usize,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let spec = py
        .detach(|| CampaignSpec::load(&spec))
        .map_err(|e| scene_error(py, &e))?;
    let cases = Selection::All.cases(spec.cases);
    let stop = AtomicBool::new(false);
    let counter = Progress::default();
    counter.total.store(cases.len(), Ordering::Relaxed);
    let callback = progress.filter(|p| p.is_callable());
    let records = interruptible(py, &stop, &counter, callback, || {
        let done = |k: usize| counter.done.store(k, Ordering::Relaxed);
        run_cases(&spec, &cases, workers.max(1), Some(&stop), &done)
    })?;
    let aggregate = Aggregate::new(&spec, &records);
    let text = serde_json::to_string(&aggregate).expect("aggregates serialize");
    let aggregate = crate::run::json_to_py(py, &text)?;
    let cases = case_arrays(py, &spec, &records)?;
    PyTuple::new(py, [aggregate, cases.into_any()])
}

/// The records as one array per field.
fn case_arrays<'py>(
    py: Python<'py>,
    spec: &CampaignSpec,
    records: &[CaseRecord],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "case",
        PyArray1::from_iter(py, records.iter().map(|r| r.case)),
    )?;
    d.set_item(
        "passed",
        PyArray1::from_iter(py, records.iter().map(|r| r.passed)),
    )?;
    d.set_item(
        "completed",
        PyArray1::from_iter(py, records.iter().map(|r| r.completed)),
    )?;
    d.set_item(
        "periods",
        PyArray1::from_iter(py, records.iter().map(|r| r.periods)),
    )?;
    let kinds: Vec<&str> = records
        .iter()
        .map(|r| r.stop_kind.as_deref().unwrap_or(""))
        .collect();
    d.set_item(
        "stop_kind",
        py.import("numpy")?.call_method1("array", (kinds, "U"))?,
    )?;
    for m in &spec.metrics {
        let values = records
            .iter()
            .map(|r| r.metrics.get(m).copied().flatten().unwrap_or(f64::NAN));
        d.set_item(m, PyArray1::from_iter(py, values))?;
    }
    Ok(d)
}
