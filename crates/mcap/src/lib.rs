//! pivot's runs as MCAP recordings: ROS 2 messages in CDR that Foxglove, Lichtblick and
//! `ros2 bag` read without a ROS install, chunked and zstd-compressed, written as the run
//! goes ([`McapRecording`], a run's [`pivot_twin::run::observe::PeriodSink`]; the file is
//! built on a writer thread of its own).
//!
//! Channels: `/robot_description` (the URDF, first), `/tf_static` (the registered RCM
//! point, links on fixed joints), `/pivot/markers` (body wall, RCM point, cannula), then
//! every period `/joint_states` (measured; the command on the ideal plant),
//! `/joint_commands`, `/tf` (each link on a moving joint in its parent's frame, the
//! cannula in the base frame), `/pivot/tip_twist/commanded` and `/achieved`,
//! `/pivot/period` (pivot's own `pivot_msgs/Period`, its definition in the file),
//! `/pivot/trocar/wrench` (physics plant), `/pivot/events` (`pivot_msgs/Event`) on
//! changes, `/pivot/summary` (summary.json as a `std_msgs/String`) at the end. Every
//! channel is CDR, so the file is also a ROS 2 bag.

pub mod cdr;
pub mod export;
pub mod log_file;
pub mod log_rows;
pub mod messages;
pub mod recording;
pub mod row;
pub mod scene_markers;
pub mod schemas;
mod writer;

pub use export::export;
pub use recording::{McapRecording, RecordingError};
