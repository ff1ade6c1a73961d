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
