//! The digital twin around the controller: scene files, the surgeon's input motion, the
//! plant interface, the control loop, and what a run leaves behind (trace, log.csv,
//! summary.json with assertion verdicts, figures).
//!
//! The SNS solver, the tasks and the controllers stay IO-free in their own crates; the
//! kinematics crate reads the URDF (its only file); every other file read or written —
//! scenes, inputs, specs, logs, summaries, figures — is here.

pub mod assertions;
pub mod campaign;
pub mod font;
pub mod input;
pub mod log;
pub mod metrics;
pub mod observe;
pub mod path_summary;
pub mod physics_plant;
pub mod plant;
#[cfg(feature = "plots")]
pub mod plot;
pub mod rcm_watch;
pub mod run;
mod run_tally;
pub mod safety_summary;
pub mod scene;
pub mod summary;
pub mod sweep;
pub mod tally;
pub mod teleop;
pub mod text;
pub mod trace;

pub use run::{run, RunError, RunOptions, RunResult};
pub use scene::{Scene, SceneError};
pub use summary::Summary;
