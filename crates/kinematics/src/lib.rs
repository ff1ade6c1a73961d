//! Serial kinematic chains read from URDF: forward kinematics of every link, the geometric
//! Jacobian of any point fixed on a link, and the bias acceleration J̇q̇ of that point.
//!
//! The split follows Pinocchio: a [`Chain`] is the constant model built once from a URDF;
//! a [`ChainData`] is the per-call workspace it fills. After set-up no call allocates.
//!
//! Conventions: SI units; every vector is expressed in the chain's base-link frame;
//! Jacobians are 6×n with the linear rows first (twists are `[v; ω]`); joint order is the
//! URDF chain order from base to tip.
// Index loops mirror the subscripts of the math they implement.
#![allow(clippy::needless_range_loop)]

mod chain;
mod description;
mod error;
mod lint;
pub use lint::joint_limit_line;
mod load;
pub mod text;
mod trig;

pub use chain::{Chain, ChainData, JointKind, JointSpec, LinkId};
pub use description::{
    Inertial, JointDescription, JointMotion, LinkDescription, RobotDescription, Shape, Visual,
};
pub use error::KinematicsError;
