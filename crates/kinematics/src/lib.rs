//! Serial kinematic chains read from URDF: forward kinematics of every link, the geometric
//! Jacobian of any point fixed on a link, and the bias acceleration J̇q̇ of that point.
//!
//! The split follows Pinocchio: a [`Chain`] is the constant model built once from a URDF;
//! a [`ChainData`] is the per-call workspace it fills. After set-up no call allocates.
//!
//! Conventions: SI units; every vector is expressed in the chain's base-link frame;
//! Jacobians are 6×n with the linear rows first (twists are `[v; ω]`); joint order is the
//! URDF chain order from base to tip.
//!
//! ```
//! use nalgebra::{Matrix6xX, Point3, Vector3};
//! use pivot_kinematics::Chain;
//!
//! // A planar arm: two joints about z, links of 0.3 m and 0.2 m along x.
//! let urdf = r#"<robot name="planar">
//!   <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
//!   <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
//!     <axis xyz="0 0 1"/><limit effort="10" velocity="2"/></joint>
//!   <joint name="elbow" type="continuous"><parent link="upper"/><child link="fore"/>
//!     <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit effort="10" velocity="2"/></joint>
//!   <joint name="end" type="fixed"><parent link="fore"/><child link="tip"/>
//!     <origin xyz="0.2 0 0"/></joint>
//! </robot>"#;
//! let chain = Chain::from_urdf_str(urdf, "planar.urdf", "base", "tip")?;
//! let mut data = chain.new_data();
//! // Shoulder at 90°, elbow straight: the tip is 0.5 m along y.
//! chain.forward_kinematics(&[std::f64::consts::FRAC_PI_2, 0.0], &mut data)?;
//! let tip = data.link_pose(chain.tip()).translation.vector;
//! assert!((tip - Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
//! // Turning the shoulder at 1 rad/s moves the tip at ω × r = (−0.5, 0, 0) m/s.
//! let mut j = Matrix6xX::zeros(chain.dof());
//! chain.point_jacobian(&data, chain.tip(), &Point3::origin(), &mut j);
//! assert!((j.column(0).fixed_rows::<3>(0) - Vector3::new(-0.5, 0.0, 0.0)).norm() < 1e-12);
//! # Ok::<(), pivot_kinematics::KinematicsError>(())
//! ```
// Index loops mirror the subscripts of the math they implement.
#![allow(clippy::needless_range_loop)]

mod axes;
mod chain;
mod description;
mod error;
mod lint;
pub use lint::joint_limit_line;
mod load;
mod segments;
pub mod text;
mod trig;

pub use axes::z_onto;
pub use chain::{Chain, ChainData, JointKind, JointSpec, LinkId};
pub use description::{
    Inertial, JointDescription, JointMotion, LinkDescription, RobotDescription, Shape, Visual,
};
pub use error::KinematicsError;
pub use segments::SegmentFrame;
