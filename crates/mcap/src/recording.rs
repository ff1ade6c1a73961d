//! A run recorded as MCAP while it goes. The run's thread only copies each period's
//! numbers into the next row of a block of rows and hands each full block over; a writer
//! thread builds the messages, compresses the chunks and writes the file, and hands the
//! block back. Handing over blocks rather than rows wakes the writer once per 64 periods,
//! not every period. With no block free the run waits for the writer: memory stays
//! bounded, nothing is dropped.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use nalgebra::Isometry3;
use pivot_twin::record::trace::Trace;
use pivot_twin::run::observe::PeriodSink;
use pivot_twin::Scene;

use crate::row::PeriodRow;
use crate::writer::McapFile;

/// Periods in flight between the run and the writer (about 1.5 MB of rows for 9 joints).
const ROWS: usize = 1024;
/// Rows handed to the writer at once.
const BLOCK: usize = 64;

/// Rows filled in order; `len` of them hold periods.
struct Block {
    rows: Vec<PeriodRow>,
    len: usize,
}

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct RecordingError {
    pub path: String,
    pub message: String,
}

/// What the run's thread asks of the writer.
enum Job {
    /// Rows are boxed once at the start and recycled: moving one moves a pointer.
    Periods(Box<Block>),
    /// End the chunk, then answer.
    Flush(SyncSender<Result<(), String>>),
    /// The summary's time and JSON text, if the run has one; then the index and the end.
    Close(Option<(f64, String)>),
}

/// An MCAP file being written as a run goes (a [`PeriodSink`]).
///
/// ```
/// use pivot_mcap::McapRecording;
/// use pivot_twin::{run, RunOptions, Scene};
///
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/paper-velocity.toml");
/// let set = ["duration_s=1.5".to_string(), "plant=\"ideal\"".to_string()];
/// let scene = Scene::load(std::path::Path::new(dir), &set)?;
/// let path = std::env::temp_dir().join(format!("pivot-doc-{}.mcap", std::process::id()));
/// let mut recording = McapRecording::create(&path, &scene)?;
/// let options = RunOptions { sink: Some(&mut recording), ..RunOptions::default() };
/// let result = run(&scene, options)?;
/// recording.close(Some(&serde_json::to_value(&result.summary)?))?;
/// assert!(std::fs::metadata(&path)?.len() > 1000);
/// # std::fs::remove_file(&path)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct McapRecording {
    jobs: SyncSender<Job>,
    free: Receiver<Box<Block>>,
    /// The block being filled, if one is.
    filling: Option<Box<Block>>,
    writer: Option<JoinHandle<Result<(), RecordingError>>>,
    path: PathBuf,
    /// Stamp each period with the wall clock as its publish time (a live run).
    wall_clock: bool,
    /// Tele-op: the live input's watchdog, read into every period's row.
    watchdog: Option<Arc<AtomicBool>>,
}

impl McapRecording {
    /// Creates `path` and writes what a viewer needs first (the URDF, the static frames,
    /// the scene's markers) before the writer thread takes the file over.
    pub fn create(path: &Path, scene: &Scene) -> Result<McapRecording, RecordingError> {
        let file = McapFile::create(path, scene)?;
        let blocks = ROWS / BLOCK;
        let (jobs, queue) = sync_channel(blocks + 2);
        let (give_back, free) = sync_channel(blocks);
        for _ in 0..blocks {
            let rows = (0..BLOCK)
                .map(|_| PeriodRow::new(scene.chain.dof()))
                .collect();
            let _ = give_back.send(Box::new(Block { rows, len: 0 }));
        }
        let writer = std::thread::Builder::new()
            .name("pivot mcap".into())
            .spawn(move || write_jobs(file, queue, give_back))
            .map_err(|e| RecordingError {
                path: path.display().to_string(),
                message: format!("cannot start the writer thread: {e}"),
            })?;
        Ok(McapRecording {
            jobs,
            free,
            filling: None,
            writer: Some(writer),
            path: path.to_path_buf(),
            wall_clock: false,
            watchdog: None,
        })
    }

    /// Stamps every period from now on with the wall clock as its publish time (log time
    /// stays simulated time): a live run's recording.
    pub fn with_wall_clock(mut self) -> McapRecording {
        self.wall_clock = true;
        self
    }

    /// Records the tele-op watchdog's hold (the flag the live input keeps) as events on
    /// `/pivot/events`.
    pub fn with_watchdog(mut self, flag: Arc<AtomicBool>) -> McapRecording {
        self.watchdog = Some(flag);
        self
    }

    /// Writes the summary (summary.json's value), the index, and closes the file; the
    /// first error the writer met, if any.
    pub fn close(mut self, summary: Option<&serde_json::Value>) -> Result<(), RecordingError> {
        let summary = summary.map(|s| (s["duration_s"].as_f64().unwrap_or(0.0), s.to_string()));
        self.finish(summary)
    }

    fn finish(&mut self, summary: Option<(f64, String)>) -> Result<(), RecordingError> {
        let Some(writer) = self.writer.take() else {
            return Ok(());
        };
        let _ = self.hand_over();
        let _ = self.jobs.send(Job::Close(summary));
        writer
            .join()
            .unwrap_or_else(|_| Err(self.error("the writer thread panicked")))
    }

    fn error(&self, message: impl Into<String>) -> RecordingError {
        RecordingError {
            path: self.path.display().to_string(),
            message: message.into(),
        }
    }

    /// The writer's error once it has stopped (it stops at its first one).
    fn writer_failed(&mut self) -> String {
        match self.finish(None) {
            Err(e) => e.to_string(),
            Ok(()) => self.error("the writer stopped").to_string(),
        }
    }
}

/// The writer thread: each job in turn until the close. It stops at its first error;
/// the run then finds no row handed back and reports that error.
fn write_jobs(
    mut file: McapFile,
    queue: Receiver<Job>,
    give_back: SyncSender<Box<Block>>,
) -> Result<(), RecordingError> {
    for job in queue {
        match job {
            Job::Periods(mut block) => {
                for row in &block.rows[..block.len] {
                    file.period(row)?;
                }
                block.len = 0;
                let _ = give_back.send(block);
            }
            Job::Flush(answer) => {
                let result = file.flush();
                let _ = answer.send(result.as_ref().map(|_| ()).map_err(|e| e.to_string()));
                result?;
            }
            Job::Close(summary) => return file.close(summary),
        }
    }
    file.close(None)
}

impl McapRecording {
    /// Records one period: `fill` writes it into the next row of the block being filled
    /// (waiting for a free block when the writer is behind); a full block goes to the
    /// writer, a part-filled one at a flush or the close.
    pub fn record(
        &mut self,
        fill: impl FnOnce(&mut PeriodRow) -> Result<(), String>,
    ) -> Result<(), String> {
        let mut block = match self.filling.take() {
            Some(block) => block,
            None => match self.free.recv() {
                Ok(block) => block,
                Err(_) => return Err(self.writer_failed()),
            },
        };
        let k = block.len;
        let filled = fill(&mut block.rows[k]);
        if filled.is_ok() {
            block.len += 1;
        }
        self.filling = Some(block);
        filled?;
        if k + 1 == BLOCK {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Sends the block being filled to the writer, full or not.
    fn hand_over(&mut self) -> Result<(), String> {
        let Some(block) = self.filling.take() else {
            return Ok(());
        };
        if self.jobs.send(Job::Periods(block)).is_err() {
            return Err(self.writer_failed());
        }
        Ok(())
    }
}

impl PeriodSink for McapRecording {
    fn period(&mut self, trace: &Trace, cannula: Option<&Isometry3<f64>>) -> Result<(), String> {
        let wall_ns = self.wall_clock.then(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64)
        });
        let watchdog = self
            .watchdog
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed));
        self.record(|row| {
            row.copy_from(trace, cannula);
            row.wall_ns = wall_ns;
            row.watchdog = watchdog;
            Ok(())
        })
    }

    fn flush(&mut self) -> Result<(), String> {
        self.hand_over()?;
        let (answer, done) = sync_channel(1);
        if self.jobs.send(Job::Flush(answer)).is_err() {
            return Err(self.writer_failed());
        }
        match done.recv() {
            Ok(result) => result,
            Err(_) => Err(self.writer_failed()),
        }
    }
}

impl Drop for McapRecording {
    /// A recording dropped without [`McapRecording::close`] is still finished (without a
    /// summary), so that it stays readable.
    fn drop(&mut self) {
        let _ = self.finish(None);
    }
}
