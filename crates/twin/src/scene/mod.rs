//! Scene files: the format (`schema`), locating faults in them (`source`), and resolving a
//! file into a runnable [`Scene`] (`resolve`).

mod asserts;
mod checks;
mod controller;
mod editor_schema;
mod error;
mod limits;
mod locate;
mod motion;
mod physics;
mod policy_keys;
mod resolve;
mod safety;
pub mod schema;
pub mod source;
mod twist_csv;
mod video;

pub use crate::run::physics_plant::PhysicsSetup;
pub use checks::{
    readable, MAX_CAPSULES, MAX_JOINTS, MAX_NAME_BYTES, MAX_PERIODS, MAX_SOLVER_ITERATIONS,
};
pub use editor_schema::scene_json_schema;
pub use error::SceneError;
pub use limits::DEFAULT_ACCELERATION;
pub use pivot_control::MAX_LOOK_AHEAD;
pub use resolve::{CannulaShape, Scene};
pub use safety::{DEFAULT_INSERTION_DECELERATION_M_S2, DEFAULT_INSERTION_MARGIN_M};
pub use video::{CameraSettings, DrawnGeometry, MissingMesh, VideoSettings};
