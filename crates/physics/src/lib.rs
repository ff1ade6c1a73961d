//! The physics twin: the robot as a Rapier (f64) multibody built from its URDF description
//! (`pivot_kinematics::RobotDescription`), driven by
//! joint motors the way a position-controlled arm is; the trocar as a dynamic cannula held
//! by a compliant body wall; and Parry measurements of what really happens at the port.
//!
//! Nothing here is seen by the controller except the joint readings a real controller
//! would get. Rapier speaks glam; conversion happens in `convert`, the rest is nalgebra.

pub mod arm_dynamics;
mod convert;
pub mod encoder;
mod free_body_contact;
mod joint_space_arm;
pub mod measure;
pub mod model_choice;
pub mod motor;
pub mod plant;
pub mod trocar;

pub use arm_dynamics::ArmDynamics;
pub use encoder::{Encoder, EncoderConfig};
pub use measure::{port_geometry, PortMeasurement};
pub use motor::MotorGains;
pub use plant::{ArmModel, ContactModel, PlantConfig, PlantError, RobotPlant};
pub use trocar::{Trocar, TrocarConfig};
