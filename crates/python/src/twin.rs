//! `pivot.Twin`: a scene's run stepped by the caller, one control period per `step`.

use std::sync::Arc;

use nalgebra::Vector6;
use pyo3::prelude::*;

use pivot_kinematics::{Chain, LinkId};
use pivot_twin::Session;

use crate::arrays::fill;
use crate::errors::run_error;
use crate::state::State;

/// A scene's run driven one period at a time: `step(v, w)` commands the tip twist of the
/// next period and returns its `State`. Every safety behaviour of `Scene.run` holds —
/// joint limits, the insertion range, the RCM watch and its stop, the e-stop — and a
/// twin fed `scene.input_twists()` logs exactly what `scene.run()` logs.
///
/// >>> twin = pivot.Twin(pivot.Scene.load("scenes/paper-velocity.toml"))
/// >>> s = twin.step([0.01, 0.0, 0.0])          # 1 cm/s along x for one period
/// >>> s.rcm_error_m < 1e-3
/// True
///
/// A twin belongs to the thread that made it (using it from another raises).
#[pyclass(module = "pivot", name = "Twin", unsendable)]
pub struct Twin {
    session: Session,
    chain: Arc<Chain>,
    tip: LinkId,
}

#[pymethods]
impl Twin {
    /// The scene at its start.
    #[new]
    fn new(py: Python<'_>, scene: &crate::scene::Scene) -> PyResult<Self> {
        let scene = (*scene.inner).clone();
        let chain = Arc::new(scene.chain.clone());
        let tip = chain
            .link(&scene.controller.tip)
            .ok_or_else(|| run_error(py, format!("no tip link {:?}", scene.controller.tip)))?;
        let session = Session::new(scene).map_err(|e| run_error(py, e.to_string()))?;
        Ok(Self {
            session,
            chain,
            tip,
        })
    }

    /// Back to the scene's start; on the physics plant `seed` redraws the encoder noise.
    #[pyo3(signature = (seed = None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<()> {
        self.session
            .reset(seed)
            .map_err(|e| run_error(py, e.to_string()))
    }

    /// One period: the commanded tip velocity `v` (3, m/s) and angular velocity `w` (3,
    /// rad/s; zero when omitted), base frame. `clutch=False` releases the input (a zero
    /// twist: the controller holds the tip). Returns the period's `State`. Once the run has
    /// ended (`State.stopped`), further steps run nothing and return the last state.
    #[pyo3(signature = (v, w = None, clutch = true))]
    fn step(
        &mut self,
        py: Python<'_>,
        v: &Bound<'_, PyAny>,
        w: Option<&Bound<'_, PyAny>>,
        clutch: bool,
    ) -> PyResult<State> {
        let mut twist = [0.0; 6];
        fill(py, v, "v", &mut twist[..3])?;
        if let Some(w) = w {
            fill(py, w, "w", &mut twist[3..])?;
        }
        let twist = if clutch {
            Vector6::from_column_slice(&twist)
        } else {
            Vector6::zeros()
        };
        let session = &mut self.session;
        let stopped = py
            .detach(|| session.step(&twist).map(|s| s.map(|(_, why)| why.clone())))
            .map_err(|e| run_error(py, e.to_string()))?;
        let trace = self.session.trace();
        if trace.is_empty() {
            let why = stopped.unwrap_or_default();
            return Err(run_error(
                py,
                format!("the run ended before its first period: {why}"),
            ));
        }
        Ok(State::at(
            trace,
            trace.len() - 1,
            &self.chain,
            self.tip,
            stopped,
        ))
    }

    /// Steps one period per row of `twists` (k × 6: `[v; ω]`, m/s and rad/s) without
    /// coming back to Python in between, stopping early if the run ends; returns the last
    /// period's `State` (`None` for no rows).
    fn step_many(&mut self, py: Python<'_>, twists: &Bound<'_, PyAny>) -> PyResult<Option<State>> {
        let rows = crate::arrays::dense(py, twists, "twists")?;
        if rows.shape.len() != 2 || rows.shape[1] != 6 {
            let msg = format!("needs shape (k, 6), got {:?}", rows.shape);
            return Err(crate::errors::input_error(py, "twists", msg));
        }
        let session = &mut self.session;
        let stopped = py
            .detach(|| {
                let mut stopped = None;
                for row in rows.values.chunks_exact(6) {
                    stopped = session
                        .step(&Vector6::from_column_slice(row))?
                        .map(|(_, w)| w.clone());
                    if stopped.is_some() {
                        break;
                    }
                }
                Ok::<_, pivot_twin::RunError>(stopped)
            })
            .map_err(|e| run_error(py, e.to_string()))?;
        let trace = self.session.trace();
        Ok((!trace.is_empty() && rows.shape[0] > 0)
            .then(|| State::at(trace, trace.len() - 1, &self.chain, self.tip, stopped)))
    }

    /// Periods run since the start.
    #[getter]
    fn periods(&self) -> usize {
        self.session.periods()
    }

    /// The time of the next period (s).
    #[getter]
    fn t_s(&self) -> f64 {
        self.session.periods() as f64 * self.session.scene().period_s()
    }

    /// The run has ended: no further period runs.
    #[getter]
    fn done(&self) -> bool {
        self.session.ended().is_some()
    }

    /// The periods so far as log.csv's columns (see `Run.log`).
    #[getter]
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        crate::log::log_dict(py, self.session.trace(), self.session.scene())
    }

    /// The periods so far summarized as summary.json would be.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.session.summary()).expect("summaries serialize");
        crate::run::json_to_py(py, &text)
    }

    fn __repr__(&self) -> String {
        format!(
            "Twin({:?}, {} periods run)",
            self.session.scene().name,
            self.session.periods()
        )
    }
}
