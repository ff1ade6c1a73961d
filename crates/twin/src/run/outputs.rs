//! The files a run writes as it goes: log.csv (every period) and timing.csv (on request),
//! opened at the start in a directory cleared of an old summary, flushed at the end even
//! when the run is cut short.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use nalgebra::Isometry3;

use super::observe::PeriodSink;
use super::{io_error, RunError, RunOptions};
use crate::record::log;
use crate::record::trace::Trace;
use crate::scene::Scene;

/// A buffered file and where it is, for located errors.
struct Out {
    w: BufWriter<File>,
    path: PathBuf,
}

impl Out {
    fn create(path: PathBuf, header: &str) -> Result<Self, RunError> {
        let file = File::create(&path).map_err(io_error(&path))?;
        let mut w = BufWriter::new(file);
        writeln!(w, "{header}").map_err(io_error(&path))?;
        Ok(Self { w, path })
    }
}

/// The run's streaming outputs; any may be absent.
#[derive(Default)]
pub(super) struct Files<'a> {
    log: Option<Out>,
    timing: Option<Out>,
    /// The caller's recording, fed every period beside the log.
    sink: Option<&'a mut dyn PeriodSink>,
}

impl<'a> Files<'a> {
    /// Opens what `options` asks for in its output directory (none without one), and
    /// takes its period sink.
    pub fn open(
        scene: &Scene,
        options: &mut RunOptions<'a>,
        measured: bool,
    ) -> Result<Self, RunError> {
        let sink = options.sink.take();
        let Some(dir) = &options.out_dir else {
            return Ok(Self {
                sink,
                ..Self::default()
            });
        };
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        // A directory with an old summary would look like a finished run of this one.
        let summary_path = dir.join("summary.json");
        if summary_path.exists() {
            std::fs::remove_file(&summary_path).map_err(io_error(&summary_path))?;
        }
        let mut files = Self {
            sink,
            ..Self::default()
        };
        if options.log {
            let acceleration = scene.controller.level == pivot_control::Level::Acceleration;
            let header = log::header(&scene.joint_names(), measured, acceleration);
            files.log = Some(Out::create(dir.join("log.csv"), &header)?);
        }
        if options.timing {
            files.timing = Some(Out::create(dir.join("timing.csv"), log::TIMING_HEADER)?);
        }
        Ok(files)
    }

    /// The trace's last period as a log row, its controller time, and to the sink.
    pub fn record(
        &mut self,
        trace: &Trace,
        (t, solve_us): (f64, f64),
        cannula: Option<&Isometry3<f64>>,
    ) -> Result<(), RunError> {
        if let Some(sink) = &mut self.sink {
            sink.period(trace, cannula).map_err(RunError::Observer)?;
        }
        if let Some(o) = &mut self.log {
            log::write_row(&mut o.w, trace, trace.len() - 1).map_err(io_error(&o.path))?;
        }
        if let Some(o) = &mut self.timing {
            writeln!(o.w, "{t},{solve_us}").map_err(io_error(&o.path))?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<(), RunError> {
        for o in [&mut self.log, &mut self.timing].into_iter().flatten() {
            o.w.flush().map_err(io_error(&o.path))?;
        }
        if let Some(sink) = &mut self.sink {
            sink.flush().map_err(RunError::Observer)?;
        }
        Ok(())
    }
}
