//! A run already on disk recorded as MCAP (`pivot export RUN_DIR --mcap FILE`): its
//! log.csv row by row and its summary.json, with the scene it ran. The log does not hold
//! the cannula's pose, so an export's `/tf` has no `cannula` frame.

use std::path::Path;

use pivot_twin::Scene;

use crate::log_file::LogFile;
use crate::{McapRecording, RecordingError};

/// Writes `out` from `run_dir`'s log.csv (and summary.json when there is one); the number
/// of periods recorded.
pub fn export(run_dir: &Path, scene: &Scene, out: &Path) -> Result<usize, RecordingError> {
    let mut log = LogFile::open(&run_dir.join("log.csv"), &scene.joint_names())?;
    let mut recording = McapRecording::create(out, scene)?;
    let mut cells = Vec::new();
    let mut periods = 0;
    while let Some(line) = log.next_line() {
        let (n, line) = line?;
        recording
            .record(|row| log.columns.fill(&line, row, &mut cells))
            .map_err(|m| log.error(n, m))?;
        periods += 1;
    }
    let summary = std::fs::read_to_string(run_dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    recording.close(summary.as_ref())?;
    Ok(periods)
}
