//! A log.csv on disk opened for reading back: its columns found from the header line, its
//! data lines handed out with their line numbers, and errors located at `log.csv:LINE`
//! (`pivot export`, `pivot replay`).

use std::fs::File;
use std::io::{BufRead, BufReader, Lines};
use std::iter::{Enumerate, Peekable};
use std::path::Path;

use crate::log_rows::LogColumns;
use crate::RecordingError;

/// An open log: its columns and the data lines still to come.
pub struct LogFile {
    path: String,
    pub columns: LogColumns,
    lines: Peekable<Enumerate<Lines<BufReader<File>>>>,
}

impl LogFile {
    /// Opens `path` and finds the columns of the chain's `joints` in its header.
    pub fn open(path: &Path, joints: &[String]) -> Result<LogFile, RecordingError> {
        let shown = path.display().to_string();
        let at = |line: usize, message: String| RecordingError {
            path: match line {
                0 => shown.clone(),
                n => format!("{shown}:{n}"),
            },
            message,
        };
        let file = File::open(path).map_err(|e| at(0, e.to_string()))?;
        let mut lines = BufReader::new(file).lines().enumerate().peekable();
        let header = match lines.next() {
            Some((_, Ok(h))) => h,
            _ => return Err(at(1, "no header line".into())),
        };
        let columns = LogColumns::new(&header, joints).map_err(|m| at(1, m))?;
        Ok(LogFile {
            path: shown,
            columns,
            lines,
        })
    }

    /// The next data line and its line number in the file (the header is line 1).
    pub fn next_line(&mut self) -> Option<Result<(usize, String), RecordingError>> {
        let (i, line) = self.lines.next()?;
        Some(
            line.map(|l| (i + 1, l))
                .map_err(|e| self.error(i + 1, e.to_string())),
        )
    }

    /// No line follows the one read last.
    pub fn at_end(&mut self) -> bool {
        self.lines.peek().is_none()
    }

    /// `message` located at line `line` of the log.
    pub fn error(&self, line: usize, message: String) -> RecordingError {
        RecordingError {
            path: format!("{}:{line}", self.path),
            message,
        }
    }
}
