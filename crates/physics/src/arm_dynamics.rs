//! The arm's rigid-body dynamics in joint space, for the joint-space plant: the mass matrix
//! M(q), the velocity-product (Coriolis and centrifugal) forces b(q, q̇) and the gravity
//! forces of the chain, summed link by link over the centre-of-mass Jacobians
//! (M = Σ mᵢ Jᵥᵢᵀ Jᵥᵢ + J_ωᵢᵀ Iᵢ J_ωᵢ, b = Σ Jᵥᵢᵀ mᵢ aᵢ + J_ωᵢᵀ (Iᵢ αᵢ + ωᵢ × Iᵢ ωᵢ) with
//! (aᵢ, αᵢ) = J̇ᵢ q̇), and one step of the position-controlled motors, implicit in their
//! stiffness and damping as Rapier's force-based motors are:
//!
//! (M + hD + h²K) q̇⁺ = M q̇ + h (τ − b + K (q* − q) + D q̇*),  q⁺ = q + h q̇⁺,
//!
//! a motor that would pass its largest force held at it. Constant model plus a per-step
//! workspace; a step allocates nothing.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Point3, Vector3};
use pivot_kinematics::{Chain, ChainData, LinkId, RobotDescription};

use crate::motor::MotorGains;

/// One link's mass properties on the chain.
#[derive(Clone, Debug)]
struct LinkMass {
    link: LinkId,
    /// Centre of mass in the link frame (m).
    com: Point3<f64>,
    mass_kg: f64,
    /// Inertia about the centre of mass, link frame (kg m²).
    inertia: Matrix3<f64>,
}

/// The chain, its link masses and the per-step buffers.
#[derive(Clone, Debug)]
pub struct ArmDynamics {
    chain: Chain,
    data: ChainData,
    masses: Vec<LinkMass>,
    gravity: Vector3<f64>,
    jacobian: Matrix6xX<f64>,
    /// M(q), then the implicit step's matrix and its Cholesky factor in place.
    mass: DMatrix<f64>,
    system: DMatrix<f64>,
    /// Generalized forces (N m or N): velocity-product b, gravity g, the step's right side.
    bias: DVector<f64>,
    gravity_force: DVector<f64>,
    rhs: DVector<f64>,
    /// Motors held at their largest force this step.
    held: Vec<Option<f64>>,
}

/// What a step did besides moving the joints.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Motors held at their largest force.
    pub saturated: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum DynamicsError {
    #[error("kinematics: {0}")]
    Kinematics(#[from] pivot_kinematics::KinematicsError),
    #[error("the joint-space inertia matrix is not positive definite")]
    NotPositiveDefinite,
}

impl ArmDynamics {
    /// The dynamics of `model`'s chain under `gravity` (base frame, m/s²).
    pub fn new(model: &RobotDescription, gravity: Vector3<f64>) -> Self {
        let chain = model.chain.clone();
        let masses = model
            .links
            .iter()
            .filter_map(|l| {
                let m = l.inertial.as_ref()?;
                Some(LinkMass {
                    link: chain.link(&l.name)?,
                    com: m.com,
                    mass_kg: m.mass_kg,
                    inertia: m.inertia,
                })
            })
            .collect();
        let n = chain.dof();
        Self {
            data: chain.new_data(),
            jacobian: Matrix6xX::zeros(n),
            mass: DMatrix::zeros(n, n),
            system: DMatrix::zeros(n, n),
            bias: DVector::zeros(n),
            gravity_force: DVector::zeros(n),
            rhs: DVector::zeros(n),
            held: vec![None; n],
            masses,
            gravity,
            chain,
        }
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The link poses of the last evaluation (at the q of [`Self::evaluate`]).
    pub fn data(&self) -> &ChainData {
        &self.data
    }

    /// M(q), b(q, q̇) and the gravity forces g(q) (the generalized force gravity exerts,
    /// Σ Jᵥᵢᵀ mᵢ g) at the state (q, q̇).
    pub fn evaluate(&mut self, q: &[f64], dq: &[f64]) -> Result<(), DynamicsError> {
        self.chain.forward_kinematics(q, &mut self.data)?;
        let n = self.chain.dof();
        self.mass.fill(0.0);
        self.bias.fill(0.0);
        self.gravity_force.fill(0.0);
        for lm in &self.masses {
            self.chain
                .point_jacobian(&self.data, lm.link, &lm.com, &mut self.jacobian);
            let acc = self
                .chain
                .point_bias_acceleration(&self.data, lm.link, &lm.com, dq)?;
            let r = self.data.link_pose(lm.link).rotation.matrix();
            let inertia = r * lm.inertia * r.transpose();
            let moving = self.chain.dofs_moving(lm.link);
            let j = &self.jacobian;
            let mut omega = Vector3::zeros();
            for (c, &v) in dq.iter().enumerate().take(moving) {
                omega += j.fixed_view::<3, 1>(3, c) * v;
            }
            let torque = inertia * acc.fixed_rows::<3>(3) + omega.cross(&(inertia * omega));
            let force = acc.fixed_rows::<3>(0) * lm.mass_kg;
            let weight = self.gravity * lm.mass_kg;
            for c in 0..moving {
                let jv = j.fixed_view::<3, 1>(0, c);
                let jw = j.fixed_view::<3, 1>(3, c);
                self.bias[c] += jv.dot(&force) + jw.dot(&torque);
                self.gravity_force[c] += jv.dot(&weight);
                let iw = inertia * jw;
                for k in 0..=c {
                    let m = lm.mass_kg * jv.dot(&j.fixed_view::<3, 1>(0, k))
                        + iw.dot(&j.fixed_view::<3, 1>(3, k));
                    self.mass[(c, k)] += m;
                }
            }
        }
        for c in 0..n {
            for k in 0..c {
                self.mass[(k, c)] = self.mass[(c, k)];
            }
        }
        Ok(())
    }

    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass
    }

    pub fn velocity_product_forces(&self) -> &DVector<f64> {
        &self.bias
    }

    pub fn gravity_forces(&self) -> &DVector<f64> {
        &self.gravity_force
    }

    /// One step of `h` seconds from the state (`q`, `dq`), updated in place: the motors
    /// drive to the target (`target_q`, `target_dq`) with `gains`, `torque` (N m or N)
    /// acts besides them and gravity. Implicit in the motors' stiffness and damping; a
    /// motor whose force would pass its largest is held at it and the step solved again.
    pub fn step(
        &mut self,
        (q, dq): (&mut [f64], &mut [f64]),
        (target_q, target_dq): (&[f64], &[f64]),
        gains: &[MotorGains],
        torque: &[f64],
        h: f64,
    ) -> Result<StepReport, DynamicsError> {
        self.evaluate(q, dq)?;
        let n = q.len();
        self.held.fill(None);
        let mut report = StepReport::default();
        // An active set: hold the motors whose law passes their largest force, release
        // the held ones whose law falls back within it, until neither changes (bounded).
        for _ in 0..=2 * n {
            self.system.copy_from(&self.mass);
            for i in 0..n {
                let mut free = torque[i] + self.gravity_force[i] - self.bias[i];
                free += (0..n).map(|k| self.mass[(i, k)] * dq[k]).sum::<f64>() / h;
                match self.held[i] {
                    Some(f) => free += f,
                    None => {
                        let g = gains[i];
                        self.system[(i, i)] += h * g.damping + h * h * g.stiffness;
                        free += g.stiffness * (target_q[i] - q[i]) + g.damping * target_dq[i];
                    }
                }
                self.rhs[i] = h * free;
            }
            cholesky_solve(&mut self.system, &mut self.rhs)?;
            // The motor forces this velocity implies; hold any beyond its largest.
            let mut changed = false;
            for i in 0..n {
                let g = gains[i];
                let v = self.rhs[i];
                let f = g.stiffness * (target_q[i] - q[i] - h * v) + g.damping * (target_dq[i] - v);
                let beyond = f.abs() > g.max_force;
                match self.held[i] {
                    None if beyond => {
                        self.held[i] = Some(g.max_force.copysign(f));
                        changed = true;
                    }
                    Some(held) if !beyond || held.signum() != f.signum() => {
                        self.held[i] = None;
                        changed = true;
                    }
                    _ => {}
                }
            }
            if !changed {
                break;
            }
        }
        for i in 0..n {
            dq[i] = self.rhs[i];
            q[i] += h * dq[i];
        }
        report.saturated = self.held.iter().filter(|h| h.is_some()).count();
        Ok(report)
    }
}

/// Solves A x = b in place for a symmetric positive-definite A (lower Cholesky factor
/// written over A; b becomes x). No allocation.
fn cholesky_solve(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> Result<(), DynamicsError> {
    let n = b.len();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d <= 0.0 || !d.is_finite() {
            return Err(DynamicsError::NotPositiveDefinite);
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[(i, k)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[(k, i)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    Ok(())
}
