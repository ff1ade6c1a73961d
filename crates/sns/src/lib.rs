//! SNS — Saturation in the Null Space — for a stack of prioritized tasks under hard joint
//! limits (Flacco, De Luca, Khatib; the surgical variant of Kana et al.). Pure math on
//! nalgebra: no IO, deterministic, and no allocation per solve once sized.
//!
//! Velocity level: given joint-velocity bounds (see [`velocity_box`]) and tasks
//! (J_k, ẋ_k), highest priority first, [`Solver::solve`] returns q̇ with, per task, the
//! largest scale s_k ≤ 1 it can achieve without moving any higher-priority task, and an
//! honest status: a task is reported met or scaled only when J_k q̇ = s_k ẋ_k holds to
//! 1e-9 (relative to max(1, |ẋ_k|∞)).
//!
//! ```
//! use nalgebra::{DMatrix, DVector};
//! use pivot_sns::{Solver, Task, TaskStatus};
//!
//! // Three joints, each within ±0.5 rad/s. Task 1 keeps joint 1 still; task 2 asks the
//! // three joints to sum to 2 rad/s, more than the two free joints can give.
//! let (j1, x1) = (DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]), DVector::zeros(1));
//! let (j2, x2) = (DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 1.0]), DVector::from_element(1, 2.0));
//! let (lo, hi) = ([-0.5; 3], [0.5; 3]);
//! let mut solver = Solver::default();
//! let sol = solver.solve(&[Task::new(&j1, &x1), Task::new(&j2, &x2)], &lo, &hi)?;
//! assert_eq!(sol.tasks[0].status, TaskStatus::Met);
//! // Joints 2 and 3 give 1 rad/s together: task 2 is met at half its target.
//! assert!(matches!(sol.tasks[1].status, TaskStatus::Scaled(s) if (s - 0.5).abs() < 1e-12));
//! assert!((sol.dq[1] - 0.5).abs() < 1e-12 && (sol.dq[2] - 0.5).abs() < 1e-12);
//! # Ok::<(), pivot_sns::SnsError>(())
//! ```
// Index loops mirror the subscripts of the math they implement.
#![allow(clippy::needless_range_loop)]

mod acceleration_box;
mod box_lsq;
mod dense;
mod error;
mod limits;
mod lp;
mod lsq;
pub mod numbers;
mod solution;
mod solver;
pub mod synchronized;

pub use acceleration_box::{
    acceleration_box, joint_acceleration_bounds, trigger_distance, AccelerationBounds,
    AccelerationBoxConfig, AccelerationBoxKind, TriggerPoints,
};
pub use error::SnsError;
pub use limits::{
    braking_speed, joint_velocity_bounds, velocity_box, JointLimits, LimitError, VelocityBounds,
    VelocityBoxConfig,
};
pub use solution::{Solution, TaskReport, TaskStatus};
pub use solver::{Rest, Solver, SolverConfig, Task};
