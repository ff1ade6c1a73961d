//! `replay.html` beside a run's outputs (unless `outputs.replay = false`), and
//! `pivot replay RUN_DIR` for a run already on disk.

use std::path::{Path, PathBuf};

use pivot_twin::campaign::kept::{case_dir_name, KeptCase};
use pivot_twin::campaign::sample::case_overrides;
use pivot_twin::campaign::CampaignSpec;
use pivot_twin::record::summary::Summary;
use pivot_twin::Scene;

use super::CliError;

#[cfg(feature = "render")]
pub use pivot_view::ReplayRecorder as Recorder;

/// Without the `render` feature there is no replay to make.
#[cfg(not(feature = "render"))]
pub use super::without_render::Unavailable as Recorder;

/// The run's replay recorder, when the scene wants one. A scene whose robot cannot be
/// drawn still runs: the warning says why it has no page.
pub fn start(scene: &Scene, dir: &Path) -> Option<Recorder> {
    if !scene.file.outputs.replay {
        // An earlier run's page would pass for this run's.
        let _ = std::fs::remove_file(dir.join("replay.html"));
        return None;
    }
    #[cfg(feature = "render")]
    match Recorder::new(scene, dir.join("replay.html")) {
        Ok(r) => Some(r),
        Err(e) => {
            eprintln!("warning: no replay.html for {}: {e}", scene.name);
            None
        }
    }
    #[cfg(not(feature = "render"))]
    {
        let _ = dir;
        eprintln!(
            "note: no replay.html: this pivot was built without the `render` feature \
             (outputs.replay = false silences this)"
        );
        None
    }
}

/// Writes the page with the run's summary (none when the run failed).
pub fn close(recorder: Option<Recorder>, summary: Option<&Summary>) -> Result<(), CliError> {
    let Some(r) = recorder else {
        return Ok(());
    };
    #[cfg(feature = "render")]
    {
        let value = summary.and_then(|s| serde_json::to_value(s).ok());
        r.finish(value.as_ref())
            .map(|_| ())
            .map_err(|e| CliError::Run(format!("cannot write the replay: {e}")))
    }
    #[cfg(not(feature = "render"))]
    {
        let _ = summary;
        match r {}
    }
}

/// `pivot replay RUN_DIR`: the page of a run on disk, from its log.csv and summary.json.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// A run's output directory (its log.csv, and summary.json when it has one).
    run_dir: PathBuf,
    /// Where the page goes (default: RUN_DIR/replay.html).
    #[arg(long, value_name = "FILE.html")]
    out: Option<PathBuf>,
    /// The scene the run ran (default: summary.json's `scene_file`).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// The overrides the run had (repeatable), as for `pivot run`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
}

pub fn replay(args: ReplayArgs) -> Result<(), CliError> {
    let scene_path = match &args.scene {
        Some(p) => p.clone(),
        None => super::recording::scene_file_of(&args.run_dir)?,
    };
    let scene =
        Scene::load(&scene_path, &args.set).map_err(|e| super::input_error(e.to_string()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run_dir.join("replay.html"));
    let periods = from_log(&args.run_dir, &scene, &out)?;
    println!(
        "{periods} periods of {} → {}",
        args.run_dir.display(),
        out.display()
    );
    Ok(())
}

/// The replay page of each kept case of a campaign, from its log (the cases were rerun
/// by the campaign, which draws nothing); a case whose page cannot be made is warned of
/// and linked by its summary.
pub fn case_pages(spec: &CampaignSpec, kept: &mut [KeptCase], dir: &Path) {
    for k in kept {
        k.replay = case_page(spec, k.case, &dir.join(case_dir_name(k.case)));
    }
}

/// `case_dir/replay.html` for case `case` of a campaign, from the log the case wrote
/// there; whether it was written.
pub fn case_page(spec: &CampaignSpec, case: u64, case_dir: &Path) -> bool {
    let scene = match Scene::load(&spec.scene, &case_overrides(spec, case)) {
        Ok(s) if s.file.outputs.replay && case_dir.join("log.csv").exists() => s,
        _ => return false,
    };
    match from_log(case_dir, &scene, &case_dir.join("replay.html")) {
        Ok(_) => true,
        Err(e) => {
            eprintln!("warning: no replay.html for case {case}: {e}");
            false
        }
    }
}

#[cfg(feature = "render")]
fn from_log(run_dir: &Path, scene: &Scene, out: &Path) -> Result<usize, CliError> {
    let replay = pivot_view::Replay::new(scene).map_err(|e| CliError::Run(e.to_string()))?;
    let (replay, periods) = super::replay_log::read(run_dir, scene, replay)?;
    let summary = std::fs::read_to_string(run_dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    replay
        .write(out, summary.as_ref())
        .map_err(|e| CliError::Run(e.to_string()))?;
    Ok(periods)
}

#[cfg(not(feature = "render"))]
fn from_log(_: &Path, _: &Scene, _: &Path) -> Result<usize, CliError> {
    Err(super::input_error(
        "this pivot was built without the `render` feature; rebuild with default features \
         to write replay pages",
    ))
}
