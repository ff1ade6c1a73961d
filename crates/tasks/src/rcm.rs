//! The remote-centre-of-motion task (paper eqs. (2)–(3)).

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3};
use pivot_kinematics::{Chain, ChainData, LinkId};

use crate::{find_link, UnknownFrame};

/// Where the shaft passes the port this period, and how far it is from the trocar.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RcmState {
    /// Fraction along the shaft (0 = start, 1 = end) of the point closest to the trocar.
    pub lambda: f64,
    /// That point, p_rcm = p_start + λ (p_end − p_start).
    pub p_rcm: Vector3<f64>,
    /// e_rcm = p_trocar − p_rcm (m): lateral when 0 < λ < 1.
    pub error: Vector3<f64>,
    /// Unit shaft axis, start → end.
    pub axis: Vector3<f64>,
    /// i and m: orthonormal, orthogonal to the axis; the task's two rows.
    pub i: Vector3<f64>,
    pub m: Vector3<f64>,
    /// Insertion depth: distance from the shaft end back to the port along the shaft (m).
    pub depth: f64,
}

/// RCM task: J_rcm = [i m]ᵀ (λ J_end + (1 − λ) J_start),
/// ẋ_rcm = K_p [i m]ᵀ e_rcm + K_v [i m]ᵀ ė_rcm, with ė_rcm = −J_λ q̇ for a still trocar.
#[derive(Clone, Debug)]
pub struct RcmTask {
    start: LinkId,
    end: LinkId,
    /// Proportional gain K_p (1/s).
    pub kp: f64,
    /// Derivative gain K_v (dimensionless).
    pub kv: f64,
    jac_start: Matrix6xX<f64>,
    jac_end: Matrix6xX<f64>,
}

impl RcmTask {
    /// The shaft runs from the origin of `start_link` to the origin of `end_link`.
    pub fn new(
        chain: &Chain,
        start_link: &str,
        end_link: &str,
        kp: f64,
        kv: f64,
    ) -> Result<Self, UnknownFrame> {
        Ok(Self {
            start: find_link(chain, start_link, "shaft start")?,
            end: find_link(chain, end_link, "shaft end")?,
            kp,
            kv,
            jac_start: Matrix6xX::zeros(chain.dof()),
            jac_end: Matrix6xX::zeros(chain.dof()),
        })
    }

    /// Geometry only (after forward kinematics): where the shaft meets the port.
    pub fn state(&self, data: &ChainData, trocar: &Point3<f64>) -> RcmState {
        let ps = data.link_pose(self.start).translation.vector;
        let pe = data.link_pose(self.end).translation.vector;
        let shaft = pe - ps;
        let length2 = shaft.norm_squared().max(f64::MIN_POSITIVE);
        let lambda = ((trocar.coords - ps).dot(&shaft) / length2).clamp(0.0, 1.0);
        let p_rcm = ps + shaft * lambda;
        let axis = shaft / length2.sqrt();
        let (i, m) = lateral_basis(&axis);
        RcmState {
            lambda,
            p_rcm,
            error: trocar.coords - p_rcm,
            axis,
            i,
            m,
            depth: (1.0 - lambda) * length2.sqrt(),
        }
    }

    /// Writes J_rcm (2 × n) and ẋ_rcm (2) for the measured joint velocity `dq` (the
    /// derivative term); returns the geometry. Needs forward kinematics at q first.
    pub fn evaluate(
        &mut self,
        chain: &Chain,
        data: &ChainData,
        trocar: &Point3<f64>,
        dq: &[f64],
        jacobian: &mut DMatrix<f64>,
        target: &mut DVector<f64>,
    ) -> RcmState {
        let (st, rate) = self.jacobian_and_rate(chain, data, trocar, dq, jacobian);
        for (row, dir) in [st.i, st.m].iter().enumerate() {
            // ė = −(λ J_end + (1 − λ) J_start) q̇ projected: the negated task rate.
            target[row] = self.kp * dir.dot(&st.error) - self.kv * rate[row];
        }
        st
    }

    /// Writes J_rcm and returns the geometry and the task rate J_rcm q̇ (both levels).
    fn jacobian_and_rate(
        &mut self,
        chain: &Chain,
        data: &ChainData,
        trocar: &Point3<f64>,
        dq: &[f64],
        jacobian: &mut DMatrix<f64>,
    ) -> (RcmState, [f64; 2]) {
        let st = self.state(data, trocar);
        let origin = Point3::origin();
        chain.point_jacobian(data, self.start, &origin, &mut self.jac_start);
        chain.point_jacobian(data, self.end, &origin, &mut self.jac_end);
        let mut rate = [0.0; 2];
        for (row, dir) in [st.i, st.m].iter().enumerate() {
            for c in 0..chain.dof() {
                let mut j = 0.0;
                for k in 0..3 {
                    let lin = st.lambda * self.jac_end[(k, c)]
                        + (1.0 - st.lambda) * self.jac_start[(k, c)];
                    j += dir[k] * lin;
                }
                jacobian[(row, c)] = j;
                rate[row] += j * dq[c];
            }
        }
        (st, rate)
    }
}

impl RcmTask {
    /// The insertion rate ḋ (m/s) at joint velocity `dq`: the shaft end's speed along the
    /// unit shaft `axis`, from the Jacobian of the last [`evaluate`](Self::evaluate) (or
    /// its acceleration form). The axis turning adds −e·ȧxis, second order in the RCM
    /// error, and is left out.
    pub fn insertion_rate(&self, axis: &Vector3<f64>, dq: &[f64]) -> f64 {
        (0..3)
            .map(|k| {
                axis[k]
                    * dq.iter()
                        .enumerate()
                        .map(|(c, v)| self.jac_end[(k, c)] * v)
                        .sum::<f64>()
            })
            .sum()
    }

    /// The insertion Jacobian g (1 × n, m/rad) with ḋ = g q̇, as
    /// [`insertion_rate`](Self::insertion_rate) reads it: axisᵀ J_end.
    pub fn insertion_row(&self, axis: &Vector3<f64>, row: &mut DMatrix<f64>) {
        for c in 0..row.ncols() {
            row[(0, c)] = (0..3).map(|k| axis[k] * self.jac_end[(k, c)]).sum();
        }
    }
}

/// Gains of the acceleration-level RCM task: ẍ = K_p [i m]ᵀ e − K_d J q̇ (a PD on the
/// lateral error, ė = −J q̇ for a still trocar).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcmAccelerationGains {
    /// 1/s².
    pub kp: f64,
    /// 1/s.
    pub kd: f64,
}

impl RcmTask {
    /// The acceleration-level task (paper eq. (7)): J_rcm q̈ = s ẍ_rcm + bias with
    /// bias = −[i m]ᵀ (λ a_end + (1 − λ) a_start), a = J̇ q̇ of the shaft's ends (λ and the
    /// lateral frame held for the period). Needs forward kinematics at q first.
    pub fn evaluate_acceleration(
        &mut self,
        chain: &Chain,
        data: &ChainData,
        trocar: &Point3<f64>,
        dq: &[f64],
        gains: RcmAccelerationGains,
        rows: crate::BiasedRows,
    ) -> Result<RcmState, pivot_kinematics::KinematicsError> {
        let (target, bias) = (rows.target, rows.bias);
        let (st, rate) = self.jacobian_and_rate(chain, data, trocar, dq, rows.jacobian);
        let origin = Point3::origin();
        let a_start = chain.point_bias_acceleration(data, self.start, &origin, dq)?;
        let a_end = chain.point_bias_acceleration(data, self.end, &origin, dq)?;
        for (row, dir) in [st.i, st.m].iter().enumerate() {
            let a = (a_end.fixed_rows::<3>(0) * st.lambda
                + a_start.fixed_rows::<3>(0) * (1.0 - st.lambda))
                .dot(dir);
            bias[row] = -a;
            target[row] = gains.kp * dir.dot(&st.error) - gains.kd * rate[row];
        }
        Ok(st)
    }
}

/// Two unit vectors orthogonal to `axis` and to each other, chosen continuously away
/// from the base axis most aligned with the shaft.
fn lateral_basis(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let k = axis.iamin();
    let mut reference = Vector3::zeros();
    reference[k] = 1.0;
    let i = axis.cross(&reference).normalize();
    let m = axis.cross(&i);
    (i, m)
}
