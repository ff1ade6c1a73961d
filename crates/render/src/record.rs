//! Watches a run and turns it into pictures: a frame every 1/fps of simulated time, into
//! an MP4 and/or numbered PNG files.

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use pivot_twin::run::observe::{Observer, PeriodState};
use pivot_twin::scene::VideoSettings;
use pivot_twin::Scene;

use crate::camera::Camera;
use crate::content::FrameContent;
use crate::gpu::Gpu;
use crate::hud::Hud;
use crate::renderer::{RenderSize, Renderer};
use crate::robot_view::{RobotView, BACKGROUND_SRGB};
use crate::video::{Mp4Writer, VideoFormat};
use crate::RenderError;

/// Where frames go; at least one of the two.
#[derive(Clone, Debug, Default)]
pub struct RecorderOptions {
    pub video: Option<PathBuf>,
    pub frames_dir: Option<PathBuf>,
}

/// Renders a run as it goes (a [`pivot_twin::run::observe::Observer`]).
pub struct Recorder {
    renderer: Renderer,
    view: RobotView,
    camera: Camera,
    content: FrameContent,
    video: Option<Mp4Writer>,
    frames_dir: Option<PathBuf>,
    fps: f64,
    next_frame: u64,
    /// Frames in the whole run: the video lasts as long as the simulation.
    total_frames: u64,
    tip_path: Vec<Point3<f64>>,
    png: Vec<u8>,
    written: u64,
    /// The first failure, which ends recording and is what `finish` reports.
    failed: Option<String>,
    hud: Option<Hud>,
    line: String,
}

impl Recorder {
    pub fn new(scene: &Scene, options: RecorderOptions) -> Result<Recorder, RenderError> {
        let settings: &VideoSettings = &scene.video;
        // Everything that can fail without touching the disk comes first: no adapter or
        // an undrawable URDF leaves no empty files behind.
        let renderer = Renderer::new(
            Gpu::headless()?,
            RenderSize {
                width: settings.width,
                height: settings.height,
                msaa: settings.msaa,
            },
            BACKGROUND_SRGB,
        )?;
        let view = RobotView::new(scene)?;
        if let Some(dir) = &options.frames_dir {
            std::fs::create_dir_all(dir).map_err(|e| RenderError::File {
                path: dir.display().to_string(),
                message: e.to_string(),
            })?;
        }
        let video = match &options.video {
            Some(path) => Some(Mp4Writer::create(
                path,
                VideoFormat {
                    width: settings.width,
                    height: settings.height,
                    fps: settings.fps,
                    bitrate_bps: settings.bitrate_bps,
                },
            )?),
            None => None,
        };
        let duration_s = scene.steps as f64 * scene.period_s();
        // Frame i shows t = i / fps, for every i with t < duration (one at least).
        let total_frames = ((duration_s * settings.fps - 1e-6).ceil() as u64).max(1);
        Ok(Recorder {
            renderer,
            view,
            camera: Camera::new(&settings.camera, settings.width, settings.height),
            content: FrameContent::default(),
            video,
            frames_dir: options.frames_dir,
            fps: settings.fps,
            next_frame: 0,
            total_frames,
            tip_path: Vec::with_capacity(total_frames as usize),
            png: Vec::new(),
            written: 0,
            failed: None,
            hud: match settings.hud {
                true => Some(Hud::new(settings.width, settings.height)?),
                false => None,
            },
            line: String::new(),
        })
    }

    /// Mesh files that could not be read and were drawn as collision shapes instead.
    pub fn warnings(&self) -> &[String] {
        self.view.warnings()
    }

    /// The adapter frames are rendered on.
    pub fn adapter(&self) -> &str {
        self.renderer.adapter()
    }

    /// Frames rendered so far.
    pub fn frames(&self) -> u64 {
        self.written
    }

    fn frame(&mut self, state: &PeriodState) -> Result<(), RenderError> {
        self.view.set_pose(state.q)?;
        self.tip_path
            .push(Point3::from(self.view.tip().translation.vector));
        self.view
            .fill(&mut self.content, state.cannula.as_ref(), &self.tip_path);
        let mut rgba = match &self.video {
            Some(v) => v.buffer(),
            None => std::mem::take(&mut self.png),
        };
        self.renderer
            .render(&self.camera, &mut self.content, &mut rgba)?;
        if let Some(hud) = &self.hud {
            status_line(&mut self.line, state);
            hud.draw(&mut rgba, &self.line);
        }
        if let Some(dir) = &self.frames_dir {
            let size = self.renderer.size();
            let path = dir.join(format!("frame_{:05}.png", self.written));
            write_png(&path, size.width, size.height, &rgba)?;
        }
        match &mut self.video {
            Some(v) => v.push(rgba)?,
            None => self.png = rgba,
        }
        self.written += 1;
        Ok(())
    }

    fn due(&self, t_s: f64) -> bool {
        // Half a microsecond of slack: frame times are not multiples of the period in f64.
        self.next_frame < self.total_frames && t_s + 5e-7 >= self.next_frame as f64 / self.fps
    }

    /// Every frame due by `state.t_s` (several when a period is longer than a frame).
    fn catch_up(&mut self, state: &PeriodState) -> Result<(), RenderError> {
        while self.due(state.t_s) {
            self.frame(state)?;
            self.next_frame += 1;
        }
        Ok(())
    }
}

impl Observer for Recorder {
    fn period(&mut self, state: &PeriodState) -> Result<(), String> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        self.catch_up(state).map_err(|e| {
            let message = e.to_string();
            self.failed = Some(message.clone());
            message
        })
    }

    /// Closes the video (also after a failure, so that the frames so far stay playable
    /// when the encoder itself is fine) and reports the first failure.
    fn finish(&mut self) -> Result<(), String> {
        let closed = match self.video.take() {
            Some(v) => v.finish().map(|_| ()).map_err(|e| e.to_string()),
            None => Ok(()),
        };
        match self.failed.take() {
            Some(e) => Err(e),
            None => closed,
        }
    }
}

/// `t = 4.060 s   RCM 1.00  tip 0.00   RCM error 0.224 mm   3 joints at a bound   E-STOP`
fn status_line(line: &mut String, state: &PeriodState) {
    use std::fmt::Write;
    line.clear();
    let _ = write!(line, "t = {:.3} s", state.t_s);
    if let Some(s) = &state.status {
        let _ = write!(
            line,
            "   RCM {:.2}  tip {:.2}   RCM error {:.3} mm   {} joint{} at a bound",
            s.scales[0],
            s.scales[1],
            s.rcm_error_m * 1e3,
            s.saturated,
            if s.saturated == 1 { "" } else { "s" }
        );
        if s.estop {
            line.push_str("   E-STOP");
        }
    }
}

/// An 8-bit RGBA PNG.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), RenderError> {
    let fail = |e: &dyn std::fmt::Display| RenderError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(|e| fail(&e))?;
    writer.write_image_data(rgba).map_err(|e| fail(&e))?;
    writer.finish().map_err(|e| fail(&e))
}
