//! SNS — Saturation in the Null Space — for a stack of prioritized tasks under hard joint
//! limits (Flacco, De Luca, Khatib; the surgical variant of Kana et al.). Pure math on
//! nalgebra: no IO, deterministic, and no allocation per solve once sized.
//!
//! Velocity level: given joint-velocity bounds (see [`velocity_box`]) and tasks
//! (J_k, ẋ_k), highest priority first, [`Solver::solve`] returns q̇ with, per task, the
//! largest scale s_k ≤ 1 it can achieve without moving any higher-priority task, and an
//! honest status: a task is reported met or scaled only when J_k q̇ = s_k ẋ_k holds to
//! 1e-9 (relative to max(1, |ẋ_k|∞)).
// Index loops mirror the subscripts of the math they implement.
#![allow(clippy::needless_range_loop)]

mod acceleration_box;
mod box_lsq;
mod dense;
mod error;
mod limits;
mod lp;
mod lsq;
mod readable;
mod solution;
mod solver;
mod synchronized;

pub use acceleration_box::{
    acceleration_box, joint_acceleration_bounds, trigger_distance, AccelerationBounds,
    AccelerationBoxConfig, AccelerationBoxKind, TriggerPoints,
};
pub use error::SnsError;
pub use limits::{
    braking_speed, joint_velocity_bounds, velocity_box, JointLimits, LimitError, VelocityBounds,
    VelocityBoxConfig,
};
pub use readable::readable;
pub use solution::{Solution, TaskReport, TaskStatus};
pub use solver::{Rest, Solver, SolverConfig, Task};
pub use synchronized::{
    capped_horizon, room, synchronized_acceleration_bounds, synchronized_horizon,
    synchronized_speeds, synchronized_stop_bound, synchronized_stop_time,
    synchronized_velocity_bounds,
};
