//! `pivot.Scene`: a scene file read and checked exactly as the command line reads it,
//! with `--set` overrides given as a dict.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyString, PyTuple};

use crate::errors::{input_error, scene_error};

/// A scene ready to run: `Scene.load(path, set={...})` or `Scene.from_toml(text)`.
///
/// Loading checks everything a run needs (the URDF, limits, the controller's rules); a
/// fault raises `pivot.SceneError` located at its file, line and key, with the command
/// line's message. A scene is immutable: load it again with other overrides.
#[pyclass(module = "pivot", name = "Scene", frozen)]
pub struct Scene {
    pub inner: Arc<pivot_twin::Scene>,
}

#[pymethods]
impl Scene {
    /// Reads the scene file at `path`; `set` maps key paths (`"controller.rcm_kp"`) to
    /// values, as `--set key=value` does on the command line.
    #[staticmethod]
    #[pyo3(signature = (path, set = None))]
    fn load(py: Python<'_>, path: PathBuf, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let overrides = overrides(py, set)?;
        let scene = py
            .detach(|| pivot_twin::Scene::load(&path, &overrides))
            .map_err(|e| scene_error(py, &e))?;
        Ok(Self::from(scene))
    }

    /// The runs of a scene file: `[(label, Scene)]`, one per value of its `[sweep]`
    /// (labelled `key=value`, the directory `pivot run` writes that run in), or the scene
    /// alone (label `None`) when it has no sweep.
    #[staticmethod]
    #[pyo3(signature = (path, set = None))]
    fn sweep(
        py: Python<'_>,
        path: PathBuf,
        set: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Vec<(Option<String>, Self)>> {
        let overrides = overrides(py, set)?;
        let runs = py
            .detach(|| pivot_twin::campaign::sweep::sweep_runs(&path, &overrides))
            .map_err(|e| scene_error(py, &e))?;
        Ok(runs
            .into_iter()
            .map(|r| (r.label, Self::from(r.scene)))
            .collect())
    }

    /// Reads a scene from its TOML text. Relative paths in it (the URDF, a recorded input)
    /// are found from `base_dir` (the current directory by default); errors name it
    /// `base_dir/name`.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = None, set = None, name = "<string>.toml"))]
    fn from_toml(
        py: Python<'_>,
        text: &str,
        base_dir: Option<PathBuf>,
        set: Option<&Bound<'_, PyDict>>,
        name: &str,
    ) -> PyResult<Self> {
        let overrides = overrides(py, set)?;
        let path = base_dir.unwrap_or_else(|| PathBuf::from(".")).join(name);
        let scene = py
            .detach(|| pivot_twin::Scene::from_text(text, &path, &overrides))
            .map_err(|e| scene_error(py, &e))?;
        Ok(Self::from(scene))
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The scene file, as given.
    #[getter]
    fn path(&self) -> PathBuf {
        self.inner.path.clone()
    }

    /// The control period T (s).
    #[getter]
    fn period_s(&self) -> f64 {
        self.inner.period_s()
    }

    /// Control periods in a run of the scene.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps
    }

    /// `"velocity"` or `"acceleration"`.
    #[getter]
    fn level(&self) -> &'static str {
        match self.inner.controller.level {
            pivot_control::Level::Velocity => "velocity",
            pivot_control::Level::Acceleration => "acceleration",
        }
    }

    /// `"ideal"` or `"physics"`.
    #[getter]
    fn plant(&self) -> &'static str {
        if self.inner.physics.is_some() {
            "physics"
        } else {
            "ideal"
        }
    }

    /// The chain's joint names, in the order of every joint array.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }

    /// The start's joint positions (rad or m).
    #[getter]
    fn initial_q<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        crate::arrays::vector(py, &self.inner.initial_q)
    }

    /// The joint limits in force, chain order: `position_min`, `position_max` (rad or m),
    /// `velocity_max` (rad/s or m/s), `acceleration_max` (rad/s² or m/s²).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = &self.inner.limits;
        let d = PyDict::new(py);
        let column =
            |f: fn(&pivot_sns::JointLimits) -> f64| numpy::PyArray1::from_iter(py, l.iter().map(f));
        d.set_item("position_min", column(|j| j.position_min))?;
        d.set_item("position_max", column(|j| j.position_max))?;
        d.set_item("velocity_max", column(|j| j.velocity_max))?;
        d.set_item("acceleration_max", column(|j| j.acceleration_max))?;
        Ok(d)
    }

    /// The registered RCM point (base frame, m).
    #[getter]
    fn trocar<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        crate::arrays::vector(py, self.inner.trocar.coords.as_slice())
    }

    /// The scene's own input: the commanded tip twist `[v; ω]` (m/s, rad/s, base frame)
    /// of every period, `steps × 6`. `Twin.step` fed these rows runs the scene's run.
    fn input_twists<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let scene = &self.inner;
        let mut cursor = pivot_twin::run::input::InputCursor::default();
        let mut rows = Vec::with_capacity(scene.steps * 6);
        for k in 0..scene.steps {
            let t = k as f64 * scene.period_s();
            rows.extend(scene.input.twist(t, &mut cursor).iter());
        }
        crate::arrays::shaped(py, rows, &[scene.steps, 6])
    }

    /// Runs the scene to its end (or its stop) and returns the `Run`. With `out`, writes
    /// log.csv, summary.json and the figures there as `pivot run --out` does. The GIL is
    /// released meanwhile; Ctrl-C stops the run after its period, flushes what it wrote
    /// and raises `KeyboardInterrupt`. `progress` may be `True` (a line on stderr) or a
    /// callable taking (periods done, periods planned).
    #[pyo3(signature = (out = None, progress = None))]
    fn run(
        &self,
        py: Python<'_>,
        out: Option<PathBuf>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<crate::run::Run> {
        crate::run::run_scene(py, &self.inner, out, progress)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {} level, {} plant, {} periods of {} s)",
            self.inner.name,
            self.level(),
            self.plant(),
            self.inner.steps,
            self.inner.period_s()
        )
    }
}

impl From<pivot_twin::Scene> for Scene {
    fn from(scene: pivot_twin::Scene) -> Self {
        Self {
            inner: Arc::new(scene),
        }
    }
}

/// The dict of overrides as `key=value` strings, each value written as TOML.
fn overrides(py: Python<'_>, set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    let mut out = Vec::with_capacity(set.len());
    for (k, v) in set.iter() {
        let key: String = k
            .extract()
            .map_err(|_| input_error(py, "set", format!("keys are key paths (str), got {k}")))?;
        let value = toml_value(&v).ok_or_else(|| {
            input_error(
                py,
                &format!("set[{key:?}]"),
                format!("{v} is not a TOML value"),
            )
        })?;
        out.push(format!("{key}={value}"));
    }
    Ok(out)
}

/// A Python value (bool, int, float, str, sequence, dict, numpy array or scalar) as TOML.
fn toml_value(v: &Bound<'_, PyAny>) -> Option<String> {
    if v.is_instance_of::<PyBool>() {
        return Some(v.extract::<bool>().ok()?.to_string());
    }
    if v.is_instance_of::<PyInt>() {
        return Some(v.extract::<i64>().ok()?.to_string());
    }
    if v.is_instance_of::<PyString>() {
        return serde_json::to_string(&v.extract::<String>().ok()?).ok();
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let items: Option<Vec<String>> = d
            .iter()
            .map(|(k, x)| {
                Some(format!(
                    "{} = {}",
                    k.extract::<String>().ok()?,
                    toml_value(&x)?
                ))
            })
            .collect();
        return Some(format!("{{{}}}", items?.join(", ")));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || v.hasattr("tolist").ok()? {
        let listed = if v.hasattr("tolist").ok()? {
            v.call_method0("tolist").ok()?
        } else {
            v.clone()
        };
        if !(listed.is_instance_of::<PyList>() || listed.is_instance_of::<PyTuple>()) {
            return toml_value(&listed);
        }
        let items: Option<Vec<String>> = listed
            .try_iter()
            .ok()?
            .map(|x| toml_value(&x.ok()?))
            .collect();
        return Some(format!("[{}]", items?.join(", ")));
    }
    let x = v.extract::<f64>().ok()?;
    Some(if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{x:?}")
    })
}
