//! The paper's two controllers, one period at a time. At velocity level (Section II,
//! `controller.rs`): joint box constraints from the commanded state and the limits in force,
//! the RCM task (priority 1) and the tool-tip task (priority 2) at the measured
//! configuration, SNS, and integration of q̇ into the joint position command the robot
//! receives. At acceleration level (Section III, `acceleration.rs`): the extended
//! acceleration box, the biased tasks, SNS on q̈, the software e-stop and the look-ahead.
//! Both keep the insertion range (`insertion.rs`) and can stop on the path (`braking.rs`).
//!
//! Physics-free and IO-free: a plant (ideal or simulated) and the scene runner sit around
//! it. After construction a step allocates nothing.

mod acceleration;
mod acceleration_policy;
mod braking;
mod config_rules;
mod controller;
mod insertion;
mod period_solve;
mod rcm_outlook;
mod stack;
mod tip_stop;

pub use acceleration::{
    AccelerationConfig, AccelerationController, AccelerationStepReport, EstopKind, VelocityFeedback,
};
pub use config_rules::{
    check_period, ConfigError, Rule, MAX_ANGULAR_WEIGHT_M, MAX_LOOK_AHEAD, MAX_SCALE_GAIN,
};
pub use controller::{
    ControllerConfig, ControllerError, StepReport, TipInfeasible, VelocityController,
};
pub use insertion::InsertionRange;
pub use rcm_outlook::RcmOutlook;
