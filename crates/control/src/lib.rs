//! The velocity-level controller of the paper's Section II, one period at a time:
//! joint box constraints from the commanded state and the limits in force, the RCM task
//! (priority 1) and the tool-tip task (priority 2) at the measured configuration, SNS, and
//! integration of q̇ into the joint position command the robot receives.
//!
//! Physics-free and IO-free: a plant (ideal or simulated) and the scene runner sit around
//! it. After construction a step allocates nothing.

mod acceleration;
mod braking;
mod controller;
mod insertion;
mod stack;

pub use acceleration::{
    AccelerationConfig, AccelerationController, AccelerationStepReport, EstopKind,
};
pub use controller::{
    ControllerConfig, ControllerError, StepReport, TipInfeasible, VelocityController,
};
pub use insertion::InsertionRange;
