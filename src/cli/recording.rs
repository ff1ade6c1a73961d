//! `--mcap FILE` / `outputs.mcap`: a run recorded as MCAP beside its log, closed with the
//! summary, or without it when the run failed (what was written stays readable).

use std::path::{Path, PathBuf};

use pivot_mcap::McapRecording;
use pivot_twin::record::summary::Summary;
use pivot_twin::Scene;

use super::CliError;

/// Where a run's recording goes: `--mcap FILE` (one per sweep value, `FILE-key=value.mcap`),
/// else `DIR/run.mcap` when the scene asks for it, else nowhere.
pub fn path(
    scene: &Scene,
    flag: Option<&Path>,
    dir: &Path,
    label: Option<&str>,
) -> Option<PathBuf> {
    match flag {
        Some(p) => Some(super::video::per_run(p, label, true)),
        None => scene.file.outputs.mcap.then(|| dir.join("run.mcap")),
    }
}

pub fn start(scene: &Scene, path: Option<&Path>) -> Result<Option<McapRecording>, CliError> {
    let Some(path) = path else {
        return Ok(None);
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| CliError::Run(format!("{}: {e}", parent.display())))?;
    }
    McapRecording::create(path, scene)
        .map(Some)
        .map_err(|e| CliError::Run(format!("cannot record: {e}")))
}

/// Closes the recording with the run's summary (none when the run failed).
pub fn close(recording: Option<McapRecording>, summary: Option<&Summary>) -> Result<(), CliError> {
    let Some(r) = recording else {
        return Ok(());
    };
    let value = summary.and_then(|s| serde_json::to_value(s).ok());
    r.close(value.as_ref())
        .map_err(|e| CliError::Run(format!("cannot close the recording: {e}")))
}

/// `pivot export RUN_DIR --mcap FILE`: a run on disk recorded as MCAP.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// A run's output directory (its log.csv, and summary.json when it has one).
    run_dir: PathBuf,
    /// The MCAP file to write.
    #[arg(long, value_name = "FILE.mcap")]
    mcap: PathBuf,
    /// The scene the run ran (default: summary.json's `scene_file`).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// The overrides the run had (repeatable), as for `pivot run`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
}

pub fn export(args: ExportArgs) -> Result<(), CliError> {
    let scene_path = match &args.scene {
        Some(p) => p.clone(),
        None => scene_file_of(&args.run_dir)?,
    };
    let scene =
        Scene::load(&scene_path, &args.set).map_err(|e| super::input_error(e.to_string()))?;
    let periods = pivot_mcap::export(&args.run_dir, &scene, &args.mcap)
        .map_err(|e| CliError::Input(e.to_string()))?;
    println!(
        "{periods} periods of {} → {}",
        args.run_dir.display(),
        args.mcap.display()
    );
    Ok(())
}

/// The scene file a run's summary.json names.
pub(super) fn scene_file_of(run_dir: &Path) -> Result<PathBuf, CliError> {
    let path = run_dir.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::Input(format!("{}: {e} (or give --scene)", path.display())))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    value["scene_file"]
        .as_str()
        .map(PathBuf::from)
        .ok_or_else(|| CliError::Input(format!("{}: no scene_file (give --scene)", path.display())))
}
