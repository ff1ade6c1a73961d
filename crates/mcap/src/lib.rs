//! pivot's runs as MCAP recordings: ROS 2 messages in CDR that Foxglove, Lichtblick and
//! `ros2 bag` read without a ROS install, chunked and zstd-compressed, written as the run
//! goes ([`McapRecording`], a run's [`pivot_twin::run::observe::PeriodSink`]).
//!
//! Channels: `/robot_description` (the URDF, first), `/tf_static` (the registered RCM
//! point), `/pivot/markers` (body wall, RCM point, cannula), then every period
//! `/joint_states` (measured; the command on the ideal plant), `/joint_commands`, `/tf`
//! (each chain link in its parent's frame, the cannula in the base frame),
//! `/pivot/tip_twist/commanded` and `/achieved`, `/pivot/period` (JSON, schema
//! [`recording::PERIOD_SCHEMA`]), `/pivot/events` on changes, `/pivot/summary` at the end.

pub mod cdr;
pub mod messages;
pub mod recording;
pub mod scene_markers;
pub mod schemas;

pub use recording::{McapRecording, RecordingError};
