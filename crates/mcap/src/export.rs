//! A run already on disk recorded as MCAP (`pivot export RUN_DIR --mcap FILE`): its
//! log.csv row by row and its summary.json, with the scene it ran. The log does not hold
//! the cannula's pose, so an export's `/tf` has no `cannula` frame.

use std::io::{BufRead, BufReader};
use std::path::Path;

use pivot_twin::Scene;

use crate::log_rows::LogColumns;
use crate::{McapRecording, RecordingError};

/// Writes `out` from `run_dir`'s log.csv (and summary.json when there is one); the number
/// of periods recorded.
pub fn export(run_dir: &Path, scene: &Scene, out: &Path) -> Result<usize, RecordingError> {
    let log_path = run_dir.join("log.csv");
    let at = |line: usize, message: String| RecordingError {
        path: match line {
            0 => log_path.display().to_string(),
            n => format!("{}:{n}", log_path.display()),
        },
        message,
    };
    let file = std::fs::File::open(&log_path).map_err(|e| at(0, e.to_string()))?;
    let mut lines = BufReader::new(file).lines();
    let header = match lines.next() {
        Some(Ok(h)) => h,
        _ => return Err(at(1, "no header line".into())),
    };
    let columns = LogColumns::new(&header, &scene.joint_names()).map_err(|m| at(1, m))?;
    let mut recording = McapRecording::create(out, scene)?;
    let mut cells = Vec::new();
    let mut periods = 0;
    for (i, line) in lines.enumerate() {
        let line = line.map_err(|e| at(i + 2, e.to_string()))?;
        recording
            .record(|row| columns.fill(&line, row, &mut cells))
            .map_err(|m| at(i + 2, m))?;
        periods += 1;
    }
    let summary = std::fs::read_to_string(run_dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    recording.close(summary.as_ref())?;
    Ok(periods)
}
