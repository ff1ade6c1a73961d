//! `replay.html`: a run as one self-contained page. [`ReplayRecorder`] watches the run (a
//! [`PeriodSink`]: every period, before a bounded trace thins it) and writes the page when
//! the run ends, also when it was cut short.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use nalgebra::Isometry3;
use pivot_render::RobotView;
use pivot_twin::record::trace::Trace;
use pivot_twin::run::observe::PeriodSink;
use pivot_twin::Scene;
use serde_json::{json, Value};

use crate::encode::array;
use crate::events::Events;
use crate::frames::Frames;
use crate::period::{PeriodReader, ViewPeriod};
use crate::series::Series;
use crate::ViewError;

/// A run's replay as it is gathered.
pub struct Replay {
    scene: Value,
    series: Series,
    events: Events,
    frames: Frames,
    /// A frame could not be posed; the first failure, reported when the page is written.
    failed: Option<String>,
}

impl Replay {
    /// An empty replay of `scene`, its meshes read as the video reads them.
    pub fn new(scene: &Scene) -> Result<Replay, ViewError> {
        let view = RobotView::new(scene)?;
        let duration_s = scene.steps as f64 * scene.period_s();
        Ok(Replay {
            scene: crate::scene_data::scene_data(scene, &view),
            series: Series::new(scene.chain.dof(), scene.steps, scene.physics.is_some()),
            events: Events::default(),
            frames: Frames::new(view, duration_s),
            failed: None,
        })
    }

    /// Takes one period (allocates nothing).
    pub fn push(&mut self, p: &ViewPeriod) {
        self.series.push(p);
        self.events.push(p);
        if let Err(e) = self.frames.push(p) {
            self.failed.get_or_insert(e.to_string());
        }
    }

    /// The page's data: the scene, the frames, the series, the events and the summary.
    pub fn data(&self, summary: Option<&Value>) -> Value {
        let s = &self.series;
        let events: Vec<Value> = self
            .events
            .events
            .iter()
            .map(|e| json!({"kind": e.kind, "start_s": e.start_s, "end_s": e.end_s}))
            .collect();
        json!({
            "scene": self.scene,
            "frames": {
                "count": self.frames.len(),
                "width": self.frames.width(),
                "t_s": array(&self.frames.t_s),
                "poses": array(&self.frames.poses),
            },
            "series": {
                "count": s.len(),
                "stride": s.stride(),
                "t_s": array(&s.t_s),
                "rcm_error_m": array(&s.rcm_error_m),
                "rcm_measured_m": (!s.rcm_measured_m.is_empty()).then(|| array(&s.rcm_measured_m)),
                "scale_rcm": array(&s.scale_rcm),
                "scale_tip": array(&s.scale_tip),
                "status_rcm": array(&s.status_rcm),
                "status_tip": array(&s.status_tip),
                "q": array(&s.q),
                "deviation_rad": array(&s.deviation_rad),
                "insertion_depth_m": array(&s.insertion_depth_m),
                "saturated": array(&s.saturated),
                "flags": array(&s.flags),
            },
            "events": events,
            "events_dropped": self.events.dropped,
            "summary": summary,
        })
    }

    /// Writes the page to `path`.
    pub fn write(&self, path: &Path, summary: Option<&Value>) -> Result<(), ViewError> {
        if let Some(e) = &self.failed {
            return Err(ViewError::Pose(e.clone()));
        }
        let html = crate::page::page(&self.data(summary));
        std::fs::write(path, html).map_err(|e| ViewError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}

/// A [`Replay`] fed by the run itself.
pub struct ReplayRecorder {
    replay: Replay,
    path: PathBuf,
    reader: PeriodReader,
}

impl ReplayRecorder {
    /// A recorder whose page goes to `path` when [`ReplayRecorder::finish`] is called.
    pub fn new(scene: &Scene, path: PathBuf) -> Result<ReplayRecorder, ViewError> {
        Ok(ReplayRecorder {
            replay: Replay::new(scene)?,
            path,
            reader: PeriodReader::default(),
        })
    }

    /// Marks the periods the tele-op watchdog held (its flag, shared with the input).
    pub fn with_watchdog(mut self, flag: Arc<AtomicBool>) -> ReplayRecorder {
        self.reader = PeriodReader::with_watchdog(flag);
        self
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the page with the run's summary (none when the run failed).
    pub fn finish(self, summary: Option<&Value>) -> Result<PathBuf, ViewError> {
        self.replay.write(&self.path, summary)?;
        Ok(self.path)
    }
}

impl PeriodSink for ReplayRecorder {
    fn period(&mut self, trace: &Trace, cannula: Option<&Isometry3<f64>>) -> Result<(), String> {
        let p = self.reader.read(trace, cannula);
        self.replay.push(&p);
        Ok(())
    }

    fn flush(&mut self) -> Result<(), String> {
        Ok(())
    }
}
