//! A pivot run in the browser. [`ReplayRecorder`] gathers a run as it goes and writes
//! `replay.html` beside its outputs: one self-contained page (its scripts are pivot's own,
//! nothing is fetched) with a WebGL2 view of the robot, the cannula, the body wall and the
//! tip's path at every display frame, a timeline with the run's events, and plots synced
//! to it. [`live`] serves the same page during `pivot teleop`, fed over a WebSocket.
//!
//! The poses are the wgpu renderer's own ([`pivot_render::RobotView`]): both renderers
//! draw the same meshes at the same places.
//!
//! ```
//! use pivot_twin::{run, RunOptions, Scene};
//! use pivot_view::ReplayRecorder;
//!
//! let file = std::path::Path::new("../../scenes/gen3-6dof-translation.toml");
//! let scene = Scene::load(file, &["duration_s=0.2".to_string()]).unwrap();
//! let page = std::env::temp_dir().join(format!("pivot-doc-{}.html", std::process::id()));
//! let mut replay = ReplayRecorder::new(&scene, page.clone()).unwrap();
//! let options = RunOptions { sink: Some(&mut replay), ..RunOptions::default() };
//! let result = run(&scene, options).unwrap();
//! let summary = serde_json::to_value(&result.summary).unwrap();
//! replay.finish(Some(&summary)).unwrap();
//! let html = std::fs::read_to_string(&page).unwrap();
//! assert!(html.starts_with("<!DOCTYPE html>") && html.contains("id=\"pivot-data\""));
//! # std::fs::remove_file(page).unwrap();
//! ```

pub mod encode;
pub mod events;
pub mod frames;
pub mod live;
pub mod page;
pub mod period;
pub mod replay;
pub mod scene_data;
pub mod series;
pub mod thinning;

pub use period::ViewPeriod;
pub use replay::{Replay, ReplayRecorder};

/// Why a page could not be made or served.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("{0}")]
    Render(#[from] pivot_render::RenderError),
    #[error("pose of a frame: {0}")]
    Pose(String),
    #[error("{path}: {message}")]
    File { path: String, message: String },
    #[error("live view on {address}: {message}")]
    Serve { address: String, message: String },
}
