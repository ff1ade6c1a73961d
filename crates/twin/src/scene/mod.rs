//! Scene files: the format (`schema`), locating faults in them (`source`), and resolving a
//! file into a runnable [`Scene`] (`resolve`).

mod error;
mod resolve;
mod safety;
pub mod schema;
pub mod source;
mod video;

pub use error::SceneError;
pub use resolve::{PhysicsSetup, Scene, DEFAULT_ACCELERATION};
pub use safety::{DEFAULT_INSERTION_DECELERATION_M_S2, DEFAULT_INSERTION_MARGIN_M};
pub use video::{CameraSettings, VideoSettings};
