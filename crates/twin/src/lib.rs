//! The digital twin around the controller: scene files, the surgeon's input motion, the
//! plant interface, the control loop, and what a run leaves behind (trace, log.csv,
//! summary.json with assertion verdicts, figures).
//!
//! The SNS solver, the tasks and the controllers stay IO-free in their own crates. The
//! kinematics crate reads the URDF; the render crate writes frames and videos; the CLI
//! only makes the directories they go in. The rest of a run's files — scenes, inputs,
//! campaign specs, logs, summaries, figures, recordings — are read and written here.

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
