//! What can go wrong in a period or at set-up, and the checks that find it before a
//! command is formed from it.

use nalgebra::{Point3, Vector6};
use pivot_kinematics::Chain;
use pivot_sns::JointLimits;

#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    #[error("{0}")]
    Frame(#[from] pivot_tasks::UnknownFrame),
    #[error("{count} joint limits given, the chain has {dof} joints")]
    LimitCount { count: usize, dof: usize },
    #[error("joint {joint} ({name}): {detail}")]
    Limit {
        joint: usize,
        name: String,
        detail: pivot_sns::LimitError,
    },
    #[error("kinematics: {0}")]
    Kinematics(#[from] pivot_kinematics::KinematicsError),
    #[error("solver: {0}")]
    Solver(#[from] pivot_sns::SnsError),
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{0}")]
    Config(#[from] crate::ConfigError),
}

impl ControllerError {
    /// A non-finite value reached or left the controller (a reading, a target, a box,
    /// a command): the period cannot give a trustworthy command.
    pub fn is_non_finite(&self) -> bool {
        use pivot_sns::SnsError as E;
        matches!(
            self,
            ControllerError::NonFinite { .. }
                | ControllerError::Solver(
                    E::NonFiniteBox { .. }
                        | E::NonFiniteJacobian { .. }
                        | E::NonFiniteTarget { .. }
                        | E::NonFiniteBias { .. }
                        | E::NonFiniteSolution { .. }
                        | E::BadRest { .. }
                        | E::NonFiniteResidual { .. }
                )
        )
    }
}

/// Every value must be finite; the error names the first that is not.
pub(crate) fn check_finite(
    what: &'static str,
    values: impl IntoIterator<Item = f64>,
) -> Result<(), ControllerError> {
    match values.into_iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, value)) => Err(ControllerError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

/// What a period reads must be finite: the joint readings, the trocar, the input.
pub(crate) fn check_inputs(
    q_measured: &[f64],
    dq_measured: &[f64],
    trocar: &Point3<f64>,
    input_twist: &Vector6<f64>,
) -> Result<(), ControllerError> {
    check_finite("q_measured", q_measured.iter().copied())?;
    check_finite("dq_measured", dq_measured.iter().copied())?;
    check_finite("trocar", trocar.iter().copied())?;
    check_finite("input_twist", input_twist.iter().copied())
}

/// Starts a command inside the position limits: a reading a little past a bound (an
/// encoder's noise or quantum) starts on the bound, never beyond it.
pub(crate) fn start_within(limits: &[JointLimits], q: &[f64], out: &mut [f64]) {
    for ((o, &qi), l) in out.iter_mut().zip(q).zip(limits) {
        *o = qi.clamp(l.position_min, l.position_max);
    }
}

/// One valid limit set per joint of the chain.
pub(crate) fn check_limits(chain: &Chain, limits: &[JointLimits]) -> Result<(), ControllerError> {
    if limits.len() != chain.dof() {
        return Err(ControllerError::LimitCount {
            count: limits.len(),
            dof: chain.dof(),
        });
    }
    for (joint, l) in limits.iter().enumerate() {
        l.validate().map_err(|detail| ControllerError::Limit {
            joint,
            name: chain.joints()[joint].name.clone(),
            detail,
        })?;
    }
    Ok(())
}
