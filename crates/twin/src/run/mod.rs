//! The run: the loop (`periods.rs`: pace, read, step, watch, record, once per period), the
//! plants it drives, the surgeon's input, the RCM watch, and what it writes as it goes
//! (`outputs.rs`) and at the end (the summary and figures).

pub mod input;
pub mod observe;
mod outputs;
mod pacing;
mod periods;
pub mod physics_plant;
pub mod plant;
pub mod rcm_watch;
mod session;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
#[cfg(feature = "plots")]
use std::sync::atomic::Ordering;

use pivot_control::{Controller, ControllerError, Level};

use crate::record::summary::{RunFacts, Summary};
use crate::record::trace::{Retention, Tolerances, Trace, TraceConfig};
use crate::run::physics_plant::PhysicsPlant;
use crate::run::plant::{IdealPlant, Plant};
use crate::run::rcm_watch::StopKind;
use crate::scene::Scene;

pub use observe::Observer;
pub use session::Session;

/// What to write and how to report progress.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Output directory; `None` writes nothing.
    pub out_dir: Option<PathBuf>,
    pub log: bool,
    /// Draw the figures (with the `plots` feature; a build without it draws none).
    pub plots: bool,
    /// Also write timing.csv (wall-clock controller step times; not reproducible).
    pub timing: bool,
    /// Set from outside (Ctrl-C) to stop after the current period.
    pub stop: Option<&'a AtomicBool>,
    /// Called with (periods done, periods planned) about a hundred times per run.
    pub progress: Option<&'a mut dyn FnMut(usize, usize)>,
    /// Watches every period (a video recorder); its error stops the run.
    pub observer: Option<&'a mut dyn Observer>,
    /// Gets every period's record beside log.csv (an MCAP recording); its error stops
    /// the run.
    pub sink: Option<&'a mut dyn observe::PeriodSink>,
    /// A live input (tele-operation) in place of the scene's `[input]`.
    pub live: Option<&'a mut dyn LiveInput>,
    /// Run each period at its wall-clock time (start + k T) instead of as fast as possible.
    pub paced: bool,
    /// Which periods keep their row in memory for the figures (a live run of hours keeps
    /// a bounded number); the log and the summary see every period either way.
    pub retention: Retention,
}

/// A source of the commanded twist read once per period, at time `t_s` (s): a hand
/// controller. `late` says the period started more than one period after its wall-clock
/// time (paced runs only).
pub trait LiveInput {
    fn twist(&mut self, t_s: f64, late: bool) -> nalgebra::Vector6<f64>;
    /// What the summary's `teleop` field says at the end, given the paced loop's timing.
    fn report(&self, timing: &PacedTiming) -> serde_json::Value;
}

/// The wall-clock timing of a paced run: how far each period started from one period
/// after the previous (µs), and the periods that ended after their deadline.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PacedTiming {
    pub period_jitter_us: Jitter,
    pub overruns: usize,
}

/// Median, p99 (each to 1 %, from a fixed histogram) and largest period jitter (µs).
pub use crate::record::tally::Spread as Jitter;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
    #[cfg(feature = "plots")]
    #[error("{0}")]
    Plot(#[from] crate::record::plot::PlotError),
    #[error("physics plant: {0}")]
    Plant(#[from] pivot_physics::PlantError),
    #[error("{0}")]
    Observer(String),
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

pub struct RunResult {
    pub summary: Summary,
    pub trace: Trace,
}

/// Runs a scene. A run cut short (Ctrl-C, a controller error mid-run) still flushes its
/// log and writes a summary with `completed = false`.
pub fn run(scene: &Scene, mut options: RunOptions) -> Result<RunResult, RunError> {
    let (controller, plant) = start(scene)?;
    let mut files = outputs::Files::open(scene, &mut options, scene.physics.is_some())?;
    let mut trace = new_trace(scene, options.retention);
    if let Some(obs) = options.observer.as_mut() {
        // The start as it is, without reading the plant (a read advances its encoder).
        let state = periods::watched(plant.as_ref(), 0.0, &scene.initial_q, None);
        obs.period(&state).map_err(RunError::Observer)?;
    }
    let mut periods = periods::Periods::new(scene, controller, plant);
    let ran = periods.run(&mut options, &mut trace, &mut files);
    let (stopped, timing, wall_s) = (periods.stopped(), periods.timing(), periods.wall_s());
    files.flush()?;
    let observer_result = match options.observer.as_mut() {
        Some(obs) => obs.finish(),
        None => Ok(()),
    };
    ran?;
    let summary = summarize(scene, &options, &trace, stopped, timing, wall_s);
    if let Some(dir) = &options.out_dir {
        // The summary first: figures take a while, and a stop asked for meanwhile (or a
        // failing figure) must not cost the run its summary. A stopped run gets no figures.
        write_json(&dir.join("summary.json"), &summary)?;
        #[cfg(feature = "plots")]
        if options.plots && !trace.is_empty() {
            let stop_asked = || options.stop.is_some_and(|s| s.load(Ordering::Relaxed));
            crate::record::plot::run_figures(&trace, &summary, dir, &stop_asked)?;
        }
    }
    observer_result.map_err(RunError::Observer)?;
    Ok(RunResult { summary, trace })
}

/// The controller and the plant at the scene's start: the command starts where the plant
/// starts, within the limits.
fn start(scene: &Scene) -> Result<(Controller, Box<dyn Plant>), RunError> {
    let (chain, limits) = (scene.chain.clone(), scene.limits.clone());
    let mut controller = Controller::new(chain, limits, scene.controller.clone())?;
    controller.reset(&scene.initial_q);
    let plant: Box<dyn Plant> = match &scene.physics {
        Some(setup) => Box::new(PhysicsPlant::new(setup, &scene.robot, &scene.initial_q)?),
        None => Box::new(IdealPlant::new(&scene.initial_q)),
    };
    Ok((controller, plant))
}

/// An empty trace for the scene's periods, judged by its limits and tolerances.
fn new_trace(scene: &Scene, retention: Retention) -> Trace {
    let tolerances = scene.physics.as_ref().map(|p| Tolerances {
        position_rad: p.position_tolerance_rad,
        velocity: p.velocity_tolerance,
    });
    Trace::new(TraceConfig {
        limits: scene.limits.clone(),
        steps: scene.steps,
        tolerances,
        period_s: scene.period_s(),
        settling_s: scene.rcm_watch.settling_s,
        off_direction_deg: scene.file.outputs.off_direction_deg,
        retention,
    })
}

/// The run's summary: its facts, the trace's figures, the assertions' verdicts and, live,
/// the tele-op report.
fn summarize(
    scene: &Scene,
    options: &RunOptions,
    trace: &Trace,
    stopped: Option<(StopKind, String)>,
    timing: PacedTiming,
    wall_s: f64,
) -> Summary {
    let facts = RunFacts {
        scene: &scene.name,
        scene_file: &scene.path.display().to_string(),
        joints: scene.joint_names(),
        planned_steps: scene.steps,
        wall_s,
        stopped,
        rcm_watch: scene.rcm_watch,
        insertion: scene.controller.insertion,
        off_direction_deg: scene.file.outputs.off_direction_deg,
        notes: scene.notes.clone(),
        level: match scene.controller.level {
            Level::Velocity => "velocity",
            Level::Acceleration => "acceleration",
        },
    };
    let mut summary = Summary::new(facts, trace);
    summary.judge(&scene.assertions, trace.measured());
    if let Some(live) = options.live.as_ref() {
        summary.teleop = Some(live.report(&timing));
    }
    summary
}

/// Writes pretty JSON with a trailing newline.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), RunError> {
    let mut text = serde_json::to_string_pretty(value).expect("summaries serialize");
    text.push('\n');
    std::fs::write(path, text).map_err(io_error(path))
}
