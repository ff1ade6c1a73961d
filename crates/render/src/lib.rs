//! Offline rendering of pivot runs: a headless wgpu renderer (Vulkan or GL, GPU or Mesa's
//! software drivers), the robot drawn from its URDF's visuals (primitives and STL meshes)
//! at the plant's poses with the trocar, body wall, RCM point and tip path, a status line in each frame,
//! PNG frames, and H.264 video in an MP4 file encoded in-process (openh264, mp4).
//!
//! Nothing here feeds back into the run: a recorder only watches it.

pub mod camera;
pub mod colour;
pub mod content;
pub mod gpu;
pub mod hud;
pub mod mesh;
pub mod mesh_file;
pub mod record;
pub mod renderer;
pub mod robot_parts;
pub mod robot_view;
pub mod video;

pub use camera::Camera;
pub use content::{FrameContent, Solid};
pub use gpu::Gpu;
pub use record::{Recorder, RecorderOptions};
pub use renderer::{RenderSize, Renderer};
pub use robot_view::RobotView;
pub use video::Mp4Writer;

/// Why a picture or a video could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter: {0}. Install a Vulkan driver (on Debian: apt-get install \
         mesa-vulkan-drivers) or an EGL one (libegl-mesa0)"
    )]
    NoAdapter(String),
    #[error("picture size: {0}")]
    Size(String),
    #[error("GPU: {0}")]
    Gpu(String),
    #[error("{path}: {message}")]
    File { path: String, message: String },
    #[error("video encoder: {0}")]
    Encoder(String),
    #[error("forward kinematics of the pose to draw: {0}")]
    Kinematics(String),
}
