//! The paper's controller, one period at a time, at either of its levels
//! ([`ControllerConfig::level`]). At velocity level (Section II, `velocity.rs`): joint box
//! constraints from the commanded state and the limits in force, the RCM task (priority 1)
//! and the tool-tip task (priority 2) at the measured configuration, SNS, and integration
//! of q̇ into the joint position command the robot receives. At acceleration level
//! (Section III, `acceleration.rs`): the extended acceleration box, the biased tasks, SNS
//! on q̈, the software e-stop and the look-ahead. Both keep the insertion range
//! (`insertion.rs`) and can stop on the path (`braking.rs`).
//!
//! Physics-free and IO-free: a plant (ideal or simulated) and the scene runner sit around
//! it. After construction a step allocates nothing.
//!
//! ```
//! use nalgebra::{Point3, Vector6};
//! use pivot_control::{Controller, ControllerConfig};
//! use pivot_kinematics::Chain;
//! use pivot_sns::{JointLimits, TaskStatus};
//!
//! // The bundled 9-joint arm and its URDF limits, 5 rad/s² on every joint.
//! let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/robots/gen3_7dof_instrument.urdf");
//! let chain = Chain::from_urdf_file(urdf, "base_link", "tool_tip_link")?;
//! let limits: Vec<JointLimits> = chain
//!     .joints()
//!     .iter()
//!     .map(|j| JointLimits {
//!         position_min: j.lower,
//!         position_max: j.upper,
//!         velocity_max: j.velocity,
//!         acceleration_max: 5.0,
//!     })
//!     .collect();
//! // A working posture, and the port on the shaft 0.1 m above its end.
//! let q = [0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0];
//! let mut data = chain.new_data();
//! chain.forward_kinematics(&q, &mut data)?;
//! let at = |name: &str| data.link_pose(chain.link(name).unwrap()).translation.vector;
//! let (start, end) = (at("shaft_start_link"), at("shaft_end_link"));
//! let trocar = Point3::from(end + (start - end).normalize() * 0.1);
//!
//! // pivot's defaults (1 kHz, every guard on); one period from rest, the surgeon asking
//! // for 2 mm/s along x.
//! let mut controller = Controller::new(chain, limits, ControllerConfig::default())?;
//! let twist = Vector6::new(0.002, 0.0, 0.0, 0.0, 0.0, 0.0);
//! let step = controller.step(&q, &[0.0; 9], &trocar, &twist)?;
//! assert_eq!(step.tasks[0].status, TaskStatus::Met); // the port first
//! let v = step.tip_twist.fixed_rows::<3>(0);
//! assert!(v.x > 0.0 && v.y.abs() < 1e-9 && v.z.abs() < 1e-9); // along the command
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod acceleration;
mod braking;
mod config;
mod config_rules;
mod controller;
mod defaults;
mod error;
mod insertion;
mod period_solve;
mod phases;
mod policy;
mod rcm_outlook;
mod report;
mod stack;
mod tip_stop;
mod velocity;

pub use config::{ControllerConfig, DEFAULT_RCM_ERROR_FILTER_S, DEFAULT_TIP_ACCEL_GAIN_PER_S};
pub use config_rules::{
    check_period, ConfigError, Rule, MAX_ANGULAR_WEIGHT_M, MAX_LOOK_AHEAD, MAX_SCALE_GAIN,
};
pub use controller::Controller;
pub use error::ControllerError;
pub use insertion::InsertionRange;
pub use policy::{EstopKind, Level, TipInfeasible, VelocityFeedback};
pub use rcm_outlook::RcmOutlook;
pub use report::StepReport;
