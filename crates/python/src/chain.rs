//! `pivot.Chain`: a URDF's serial chain from a base link to a tip link, its forward
//! kinematics and point Jacobians over one joint vector or a batch of them.

use std::path::PathBuf;

use nalgebra::{IsometryMatrix3, Matrix6xX, Point3};
use pyo3::prelude::*;

use crate::arrays::{dense, shaped};
use crate::errors::{input_error, urdf_error};

/// The serial chain of a URDF from `base` to `tip`: `Chain.from_urdf(path, base, tip)`.
/// `fk` and `jacobian` take one joint vector (n) or a batch (…, n) and return (4, 4) /
/// (6, n) per vector, batch axes first; the same numbers as `pivot kinematics`.
#[pyclass(module = "pivot", name = "Chain", frozen)]
pub struct Chain {
    chain: pivot_kinematics::Chain,
}

#[pymethods]
impl Chain {
    /// Reads the URDF at `path`; a file that gives no chain raises `pivot.UrdfError` with
    /// its file and, where known, line.
    #[staticmethod]
    fn from_urdf(py: Python<'_>, path: PathBuf, base: &str, tip: &str) -> PyResult<Self> {
        let chain = pivot_kinematics::Chain::from_urdf_file(&path, base, tip)
            .map_err(|e| urdf_error(py, &e, &path.display().to_string()))?;
        Ok(Self { chain })
    }

    /// Joints that move, chain order.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The moving joints' names, the order of `q`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// The pose of the tip link in the base frame (4×4, m): rotation of the tip link,
    /// origin at `point` (tip-link frame, m; the link's origin by default).
    #[pyo3(signature = (q, point = None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.batch(py, q, point, 16, &[4, 4], |chain, data, p, out| {
            let pose = data.link_pose(chain.tip());
            write_pose(pose, &data.point_position(chain.tip(), p), out);
        })
    }

    /// The geometric Jacobian of `point` on the tip link (6×n, linear rows first, base
    /// frame).
    #[pyo3(signature = (q, point = None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.chain.dof();
        let mut jac = Matrix6xX::zeros(n);
        self.batch(py, q, point, 6 * n, &[6, n], move |chain, data, p, out| {
            chain.point_jacobian(data, chain.tip(), p, &mut jac);
            for r in 0..6 {
                for c in 0..n {
                    out[r * n + c] = jac[(r, c)];
                }
            }
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Chain({} joints: {})",
            self.chain.dof(),
            self.joint_names().join(", ")
        )
    }
}

impl Chain {
    /// Evaluates `each` at every joint vector of `q` (the last axis), writing `per` numbers
    /// into an array of shape `q.shape[:-1] + item`.
    fn batch<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        per: usize,
        item: &[usize],
        mut each: impl FnMut(&pivot_kinematics::Chain, &pivot_kinematics::ChainData, &Point3<f64>, &mut [f64])
            + Send,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.chain.dof();
        let q = dense(py, q, "q")?;
        if q.shape.last() != Some(&n) {
            let msg = format!(
                "needs {n} joint positions on its last axis ({}), got shape {:?}",
                self.joint_names().join(", "),
                q.shape
            );
            return Err(input_error(py, "q", msg));
        }
        let p = match point {
            Some(p) => {
                let mut xyz = [0.0; 3];
                crate::arrays::fill(py, p, "point", &mut xyz)?;
                Point3::from(xyz)
            }
            None => Point3::origin(),
        };
        let count = q.values.len() / n;
        let chain = &self.chain;
        let out = py.detach(|| {
            let mut data = chain.new_data();
            let mut out = vec![0.0; count * per];
            for (qk, o) in q.values.chunks_exact(n).zip(out.chunks_exact_mut(per)) {
                chain
                    .forward_kinematics(qk, &mut data)
                    .expect("checked joint vector");
                each(chain, &data, &p, o);
            }
            out
        });
        let mut shape = q.shape[..q.shape.len() - 1].to_vec();
        shape.extend_from_slice(item);
        shaped(py, out, &shape)
    }
}

/// A pose as 16 numbers, row-major, with its origin at `origin`.
fn write_pose(pose: &IsometryMatrix3<f64>, origin: &Point3<f64>, out: &mut [f64]) {
    let r = pose.rotation.matrix();
    for i in 0..3 {
        out[4 * i..4 * i + 3].copy_from_slice(&[r[(i, 0)], r[(i, 1)], r[(i, 2)]]);
        out[4 * i + 3] = origin[i];
    }
    out[12..].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
}

/// A pose as a 4×4 array.
pub fn pose_array<'py>(
    py: Python<'py>,
    pose: &IsometryMatrix3<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut out = vec![0.0; 16];
    write_pose(pose, &Point3::from(pose.translation.vector), &mut out);
    shaped(py, out, &[4, 4])
}
