//! The digital twin around the controller: scene files, the surgeon's input motion, the
//! plant interface, the control loop, and what a run leaves behind (trace, log.csv,
//! summary.json with assertion verdicts, figures).
//!
//! The SNS solver, the tasks and the controllers stay IO-free in their own crates. The
//! kinematics crate reads the URDF; the render crate writes frames and videos; the CLI
//! only makes the directories they go in. The rest of a run's files — scenes, inputs,
//! campaign specs, logs, summaries, figures, recordings — are read and written here.
//!
//! ```
//! use std::path::Path;
//! use pivot_twin::{run, RunOptions, Scene};
//!
//! // The paper's velocity-level scene, its first 1.2 s on the ideal plant (overrides are
//! // `key=value` as on the command line's `--set`).
//! let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
//! let sets = ["duration_s=1.2".to_string(), r#"plant="ideal""#.to_string()];
//! let scene = Scene::load(&file, &sets)?;
//! let result = run(&scene, RunOptions::default())?;
//! let s = &result.summary;
//! assert_eq!(s.steps, 1200);
//! assert_eq!(s.violations.position, 0);
//! assert!(s.rcm.model_max_m < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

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
