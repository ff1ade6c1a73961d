//! `pivot.State`: one period of a `Twin`, as numpy arrays made when they are asked for.

use std::sync::Arc;

use numpy::PyArray1;
use pyo3::prelude::*;

use pivot_kinematics::{Chain, LinkId};
use pivot_twin::record::trace::Trace;

/// One period of a stepped twin (base frame, SI units). Joint arrays are in
/// `Scene.joint_names` order.
#[pyclass(module = "pivot", name = "State", frozen)]
pub struct State {
    /// The period's start time (s).
    #[pyo3(get)]
    t_s: f64,
    q: Vec<f64>,
    dq: Vec<f64>,
    q_cmd: Vec<f64>,
    dq_cmd: Vec<f64>,
    /// The controller's model RCM error (m).
    #[pyo3(get)]
    rcm_error_m: f64,
    /// The RCM error the physics plant measures (the shaft's lateral offset at the port,
    /// m); `None` on the ideal plant.
    #[pyo3(get)]
    rcm_measured_m: Option<f64>,
    /// The tip's insertion depth past the registered point (m).
    #[pyo3(get)]
    insertion_depth_m: f64,
    twist_cmd: [f64; 6],
    twist: [f64; 6],
    scales: [f64; 2],
    /// Task statuses, RCM then tip (`met`, `scaled`, …).
    #[pyo3(get)]
    statuses: (&'static str, &'static str),
    saturated_mask: u64,
    /// Acceleration level: the RCM task was infeasible (or the insertion ran away) and
    /// the robot braked instead of following the tasks.
    #[pyo3(get)]
    estop: bool,
    /// Acceleration level: the look-ahead foresaw the scales oscillating and the robot
    /// was braked to rest.
    #[pyo3(get)]
    held: bool,
    /// The RCM watch judged the RCM lost.
    #[pyo3(get)]
    rcm_lost: bool,
    /// The insertion range shaped the command.
    #[pyo3(get)]
    insertion_limited: bool,
    /// The cannula's load on the body wall (N, cannula frame); `None` on the ideal plant.
    #[pyo3(get)]
    trocar_force_n: Option<[f64; 3]>,
    /// Its moment (N·m, cannula frame); `None` on the ideal plant.
    #[pyo3(get)]
    trocar_torque_n_m: Option<[f64; 3]>,
    /// Why the run has ended (a stop for RCM loss, a controller error); `None` while it
    /// goes on.
    #[pyo3(get)]
    stopped: Option<String>,
    chain: Arc<Chain>,
    tip: LinkId,
}

impl State {
    /// The trace's period `k`, and why the run ended if it has.
    pub fn at(
        trace: &Trace,
        k: usize,
        chain: &Arc<Chain>,
        tip: LinkId,
        stopped: Option<String>,
    ) -> Self {
        let n = trace.joints;
        let joints = |s: &[f64]| s[k * n..(k + 1) * n].to_vec();
        let (q_cmd, dq_cmd) = (joints(&trace.q_cmd), joints(&trace.dq_cmd));
        let measured = trace.measured();
        let port = trace.port.get(k).filter(|_| measured);
        Self {
            t_s: trace.t_s[k],
            q: if measured {
                joints(&trace.q_true)
            } else {
                q_cmd.clone()
            },
            dq: if measured {
                joints(&trace.dq_true)
            } else {
                dq_cmd.clone()
            },
            q_cmd,
            dq_cmd,
            rcm_error_m: trace.rcm_error_m[k],
            rcm_measured_m: port.map(|p| p.lateral_offset_m),
            insertion_depth_m: trace.insertion_depth_m[k],
            twist_cmd: trace.twist_cmd[k].into(),
            twist: trace.twist_ach[k].into(),
            scales: trace.scale[k],
            statuses: (trace.status[k][0].name(), trace.status[k][1].name()),
            saturated_mask: trace.saturated[k],
            estop: trace.estop[k],
            held: trace.held[k],
            rcm_lost: trace.rcm_lost[k],
            insertion_limited: trace.insertion_limited[k],
            trocar_force_n: port.map(|p| p.wall_force_n),
            trocar_torque_n_m: port.map(|p| p.wall_torque_n_m),
            stopped,
            chain: Arc::clone(chain),
            tip,
        }
    }
}

#[pymethods]
impl State {
    /// Joint positions (rad or m): the physics plant's truth, or the command on the ideal
    /// plant (which is where it is commanded).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.q)
    }

    /// Joint velocities (rad/s or m/s), as `q`.
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.dq)
    }

    /// The commanded joint positions sent to the robot.
    #[getter]
    fn q_cmd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.q_cmd)
    }

    /// The commanded joint velocities.
    #[getter]
    fn dq_cmd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.dq_cmd)
    }

    /// The twist asked of the tip `[v; ω]` (m/s, rad/s).
    #[getter]
    fn tip_twist_cmd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.twist_cmd)
    }

    /// The twist the command gives the tip `[v; ω]` (m/s, rad/s).
    #[getter]
    fn tip_twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.twist)
    }

    /// The tip link's pose at `q` (4×4, base frame, m).
    #[getter]
    fn tip_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut data = self.chain.new_data();
        self.chain
            .forward_kinematics(&self.q, &mut data)
            .map_err(|e| crate::errors::run_error(py, e.to_string()))?;
        crate::chain::pose_array(py, data.link_pose(self.tip))
    }

    /// Task scales, RCM then tip (1 = met, 0 = dropped).
    #[getter]
    fn scales<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.scales)
    }

    /// Per joint, whether it was commanded at a bound of its box.
    #[getter]
    fn saturated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let mask: Vec<bool> = (0..self.q.len())
            .map(|j| (self.saturated_mask >> j) & 1 == 1)
            .collect();
        PyArray1::from_vec(py, mask)
    }

    fn __repr__(&self) -> String {
        let py_bool = |b: bool| if b { "True" } else { "False" };
        let stopped = self
            .stopped
            .as_ref()
            .map_or("None".into(), |s| format!("{s:?}"));
        format!(
            "State(t_s={}, rcm_error_m={:.3e}, scales=[{}, {}], statuses=('{}', '{}'), estop={}, stopped={stopped})",
            self.t_s,
            self.rcm_error_m,
            self.scales[0],
            self.scales[1],
            self.statuses.0,
            self.statuses.1,
            py_bool(self.estop),
        )
    }
}
