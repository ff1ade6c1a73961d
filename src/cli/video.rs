//! `pivot run --video/--frames`: the flags, a recorder around one run, and its report.

use std::path::{Path, PathBuf};

use pivot_twin::Scene;

use super::{input_error, CliError};

/// Rendering flags; they override the scene's `[video]` section.
#[derive(clap::Args, Debug, Default)]
pub struct VideoArgs {
    /// Render the run into an H.264 MP4 (video time = simulated time).
    #[arg(long, value_name = "FILE.mp4")]
    pub(super) video: Option<PathBuf>,
    /// Also (or only) write every frame as a PNG into this directory.
    #[arg(long, value_name = "DIR")]
    pub(super) frames: Option<PathBuf>,
    /// Frames per second of simulated time (default: the scene's, else 30).
    #[arg(long)]
    pub(super) fps: Option<f64>,
    /// Picture size, e.g. 1280x720 (default: the scene's, else 1280x720).
    #[arg(long, value_parser = parse_size, value_name = "WxH")]
    pub(super) size: Option<(u32, u32)>,
}

impl VideoArgs {
    pub(super) fn wanted(&self) -> bool {
        self.video.is_some() || self.frames.is_some()
    }

    /// The flags as scene overrides, so that the scene's checks name them; a value TOML
    /// cannot carry is refused here, naming the flag.
    pub(super) fn overrides(&self) -> Result<Vec<String>, CliError> {
        let mut v = Vec::new();
        if let Some(fps) = self.fps {
            // TOML cannot carry NaN as Rust prints it: refuse it here, naming the flag.
            if !fps.is_finite() {
                return Err(input_error(format!(
                    "--fps {fps}: must be a positive number of frames per second"
                )));
            }
            v.push(format!("video.fps={fps:?}"));
        }
        if let Some((w, h)) = self.size {
            v.push(format!("video.size=[{w}, {h}]"));
        }
        Ok(v)
    }
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("\"{text}\": expected WIDTHxHEIGHT in pixels, e.g. 1280x720");
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok((
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    ))
}

/// The file for one run: `out.mp4`, or `out-LABEL.mp4` for a sweep's run (`out.mcap`
/// likewise).
pub(super) fn per_run(path: &Path, label: Option<&str>, extension: bool) -> PathBuf {
    let Some(label) = label else {
        return path.to_path_buf();
    };
    let stem = path
        .file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().into_owned());
    let name = match (extension, path.extension()) {
        (true, Some(ext)) => format!("{stem}-{label}.{}", ext.to_string_lossy()),
        _ => format!("{stem}-{label}"),
    };
    path.with_file_name(name)
}

#[cfg(feature = "render")]
pub struct Recording {
    recorder: pivot_render::Recorder,
    video: Option<PathBuf>,
    frames: Option<PathBuf>,
    started: std::time::Instant,
}

#[cfg(feature = "render")]
impl Recording {
    /// Opens the adapter and the output files before the run starts, so that a machine
    /// without graphics fails at once.
    pub fn start(scene: &Scene, args: &VideoArgs, label: Option<&str>) -> Result<Self, CliError> {
        let video = args.video.as_deref().map(|p| per_run(p, label, true));
        let frames = args.frames.as_deref().map(|p| per_run(p, label, false));
        if let Some(parent) = video.as_deref().and_then(Path::parent) {
            if !parent.as_os_str().is_empty() {
                std::fs::create_dir_all(parent)
                    .map_err(|e| CliError::Run(format!("{}: {e}", parent.display())))?;
            }
        }
        let options = pivot_render::RecorderOptions {
            video: video.clone(),
            frames_dir: frames.clone(),
        };
        let recorder = pivot_render::Recorder::new(scene, options)
            .map_err(|e| CliError::Run(format!("cannot render: {e}")))?;
        for warning in recorder.warnings() {
            eprintln!("warning: {warning}");
        }
        Ok(Recording {
            recorder,
            video,
            frames,
            started: std::time::Instant::now(),
        })
    }

    pub fn observer(&mut self) -> &mut (dyn pivot_twin::run::observe::Observer + 'static) {
        &mut self.recorder
    }

    pub fn report(&self, scene: &Scene) {
        let v = &scene.video;
        let wall = self.started.elapsed().as_secs_f64();
        let frames = self.recorder.frames();
        let place = [&self.video, &self.frames]
            .into_iter()
            .flatten()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" and ");
        println!(
            "  {:<36} {frames} frames {}x{} at {} fps in {wall:.1} s ({:.1} frames/s, {}) → {place}",
            "video",
            v.width,
            v.height,
            v.fps,
            frames as f64 / wall,
            self.recorder.adapter(),
        );
    }
}

#[cfg(not(feature = "render"))]
pub struct Recording;

#[cfg(not(feature = "render"))]
impl Recording {
    pub fn start(_: &Scene, _: &VideoArgs, _: Option<&str>) -> Result<Self, CliError> {
        Err(super::input_error(
            "this pivot was built without the `render` feature; rebuild with default features \
             to use --video or --frames",
        ))
    }

    pub fn observer(&mut self) -> &mut (dyn pivot_twin::run::observe::Observer + 'static) {
        unreachable!("a recording never starts without the render feature")
    }

    pub fn report(&self, _: &Scene) {}
}
