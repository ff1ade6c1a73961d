//! The digital twin around the controller, in rooms: the scene format ([`scene`]); the run
//! ([`mod@run`]: the loop, the plants, the surgeon's input, the RCM watch); what a run leaves
//! behind ([`record`]: trace, log.csv, summary.json with assertion verdicts, figures);
//! campaigns and sweeps ([`campaign`]); live tele-operation ([`teleop`]).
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

pub mod campaign;
pub mod record;
pub mod run;
pub mod scene;
pub mod teleop;
pub mod text;

pub use record::summary::Summary;
pub use run::{run, RunError, RunOptions, RunResult, Session};
pub use scene::{Scene, SceneError};
