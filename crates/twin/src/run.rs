//! The loop: input → plant reading → controller → plant command, once per period, with the
//! trace, the log and (at the end) the summary and plots.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use pivot_control::{AccelerationController, ControllerError, VelocityController};

use crate::input::InputCursor;
use crate::log;
use crate::observe::{Observer, PeriodState, Status};
use crate::physics_plant::PhysicsPlant;
use crate::plant::{IdealPlant, Plant, Truth};
use crate::rcm_watch::{OnRcmLost, StopKind, Verdict, REST_SPEED};
use crate::scene::Scene;
use crate::summary::{RunFacts, Summary};
use crate::trace::{Period, Retention, Tolerances, Trace, TraceConfig};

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
pub use crate::tally::Spread as Jitter;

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
    Plot(#[from] crate::plot::PlotError),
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

/// Either level's controller behind one step.
enum Controller {
    Velocity(Box<VelocityController>),
    Acceleration(Box<AccelerationController>),
}

impl Controller {
    fn new(scene: &Scene) -> Result<Self, ControllerError> {
        let (chain, limits) = (scene.chain.clone(), scene.limits.clone());
        Ok(match &scene.acceleration {
            Some(cfg) => Controller::Acceleration(Box::new(AccelerationController::new(
                chain,
                limits,
                cfg.clone(),
            )?)),
            None => Controller::Velocity(Box::new(VelocityController::new(
                chain,
                limits,
                scene.controller.clone(),
            )?)),
        })
    }

    /// Starts the command at `q`: where the plant really starts, not a noisy reading.
    fn reset(&mut self, q: &[f64]) {
        match self {
            Controller::Velocity(c) => c.reset(q),
            Controller::Acceleration(c) => c.reset(q),
        }
    }

    /// The RCM watch asked for a stop: the tip command is zero from now on, and at
    /// acceleration level the controller brakes to rest (see
    /// [`AccelerationController::brake_to_rest`]).
    fn stop(&mut self) {
        if let Controller::Acceleration(c) = self {
            c.brake_to_rest();
        }
    }

    fn step(
        &mut self,
        q: &[f64],
        dq: &[f64],
        trocar: &nalgebra::Point3<f64>,
        input: &nalgebra::Vector6<f64>,
    ) -> Result<Period<'_>, ControllerError> {
        Ok(match self {
            Controller::Velocity(c) => c.step(q, dq, trocar, input)?.into(),
            Controller::Acceleration(c) => c.step(q, dq, trocar, input)?.into(),
        })
    }
}

/// Runs a scene. A run cut short (Ctrl-C, a controller error mid-run) still flushes its
/// log and writes a summary with `completed = false`.
pub fn run(scene: &Scene, mut options: RunOptions) -> Result<RunResult, RunError> {
    let n = scene.chain.dof();
    let period = scene.period_s;
    let mut ctl = Controller::new(scene)?;
    let mut plant: Box<dyn Plant> = match &scene.physics {
        Some(setup) => Box::new(PhysicsPlant::new(setup, &scene.robot, &scene.initial_q)?),
        None => Box::new(IdealPlant::new(&scene.initial_q)),
    };
    let tolerances = scene.physics.as_ref().map(|p| Tolerances {
        position_rad: p.position_tolerance_rad,
        velocity: p.velocity_tolerance,
    });

    let (mut log_out, mut timing_out) = (None, None);
    if let Some(dir) = &options.out_dir {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        // A directory with an old summary would look like a finished run of this one.
        let summary_path = dir.join("summary.json");
        if summary_path.exists() {
            std::fs::remove_file(&summary_path).map_err(io_error(&summary_path))?;
        }
        if options.log {
            let path = dir.join("log.csv");
            let mut w = BufWriter::new(File::create(&path).map_err(io_error(&path))?);
            let names: Vec<String> = scene
                .chain
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect();
            let header = log::header(&names, tolerances.is_some(), scene.acceleration.is_some());
            writeln!(w, "{header}").map_err(io_error(&path))?;
            log_out = Some((w, path));
        }
        if options.timing {
            let path = dir.join("timing.csv");
            let mut w = BufWriter::new(File::create(&path).map_err(io_error(&path))?);
            writeln!(w, "{}", log::TIMING_HEADER).map_err(io_error(&path))?;
            timing_out = Some((w, path));
        }
    }

    let mut trace = Trace::new(TraceConfig {
        limits: scene.limits.clone(),
        steps: scene.steps,
        tolerances,
        period_s: period,
        settling_s: scene.rcm_watch.settling_s,
        off_direction_deg: scene.file.outputs.off_direction_deg,
        retention: options.retention,
    });
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let mut cursor = InputCursor::default();
    let mut stopped: Option<(StopKind, String)> = None;
    // The limits hold for the command: it starts where the plant starts, within them.
    ctl.reset(&scene.initial_q);
    // Set when the RCM is lost with `on_rcm_lost = "stop"`: (time, model error).
    let mut stopping: Option<(f64, f64)> = None;
    let every = (scene.steps / 100).max(1);
    if let Some(obs) = options.observer.as_mut() {
        // The start as it is, without reading the plant (a read advances its encoder).
        let state = watched(plant.as_ref(), 0.0, &scene.initial_q, None);
        obs.period(&state).map_err(RunError::Observer)?;
    }
    let started = Instant::now();
    // Paced runs: how far each period started from one period after the previous (µs),
    // in fixed memory, and the overruns.
    let (mut jitter, mut last_start) = (crate::tally::Histogram::new(), None::<Instant>);
    let mut overruns = 0usize;
    for k in 0..scene.steps {
        if options.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            let why = format!("interrupted at t = {:.3} s", k as f64 * period);
            stopped = Some((StopKind::Interrupted, why));
            break;
        }
        let t = k as f64 * period;
        let mut late = false;
        if options.paced {
            let due = started + std::time::Duration::from_secs_f64(t);
            let now = Instant::now();
            match due.checked_duration_since(now) {
                Some(wait) => std::thread::sleep(wait),
                None => late = now - due > std::time::Duration::from_secs_f64(period),
            }
            // The previous period ended (this one starts) after its deadline: an overrun.
            overruns += usize::from(k > 0 && now > due);
            let start = Instant::now();
            if let Some(last) = last_start {
                jitter.add(((start - last).as_secs_f64() - period).abs() * 1e6);
            }
            last_start = Some(start);
        }
        let mut input = match options.live.as_mut() {
            Some(live) => live.twist(t, late),
            None => scene.input.twist(t, &mut cursor),
        };
        if stopping.is_some() {
            input = nalgebra::Vector6::zeros();
            ctl.stop();
        }
        plant.read(&mut q, &mut dq);
        let clock = Instant::now();
        let mut report: Period = match ctl.step(&q, &dq, &scene.trocar, &input) {
            Ok(r) => r,
            Err(e) if e.is_non_finite() => {
                let why = format!("non-finite value at t = {t:.3} s (period {k}): {e}");
                stopped = Some((StopKind::NonFinite, why));
                break;
            }
            Err(e) => {
                let why = format!("controller failed at t = {t:.3} s: {e}");
                stopped = Some((StopKind::Controller, why));
                break;
            }
        };
        let rcm_status = report
            .tasks
            .first()
            .map_or(pivot_sns::TaskStatus::Met, |r| r.status);
        let rcm_error = report.rcm.error.norm();
        let predicted = report.rcm_outlook.predicted_error_m;
        let verdict = scene.rcm_watch.judge(t, rcm_status, rcm_error, predicted);
        report.rcm_lost = verdict == Verdict::Lost;
        report.rcm_short = verdict == Verdict::Short;
        if report.rcm_lost && stopping.is_none() && scene.rcm_watch.on_lost == OnRcmLost::Stop {
            stopping = Some((t, rcm_error));
        }
        let solve_us = clock.elapsed().as_secs_f64() * 1e6;
        plant.command(report.q_command, report.dq);
        let truth = plant.truth();
        if let Some(what) = truth.as_ref().and_then(non_finite_truth) {
            let why = format!("non-finite value at t = {t:.3} s (period {k}): plant {what}");
            stopped = Some((StopKind::NonFinite, why));
            break;
        }
        trace.push(t, &report, solve_us);
        let at_rest = report.dq.iter().all(|v| v.abs() < REST_SPEED);
        if let Some(truth) = truth {
            trace.push_truth(&truth);
        }
        if let Some((w, path)) = &mut log_out {
            log::write_row(w, &trace, trace.len() - 1).map_err(io_error(path))?;
        }
        if let Some((w, path)) = &mut timing_out {
            writeln!(w, "{t},{solve_us}").map_err(io_error(path))?;
        }
        trace.settle();
        if let Some(obs) = options.observer.as_mut() {
            let status = Status {
                scales: [0, 1].map(|k| report.tasks.get(k).map_or(1.0, |t| t.scale)),
                statuses: [0, 1].map(|k| {
                    report
                        .tasks
                        .get(k)
                        .map_or(pivot_sns::TaskStatus::Met, |t| t.status)
                }),
                rcm_error_m: report.rcm.error.norm(),
                saturated: report.saturated.len(),
                estop: report.estop,
            };
            let t_end = (k + 1) as f64 * period;
            let state = watched(plant.as_ref(), t_end, report.q_command, Some(status));
            if let Err(e) = obs.period(&state) {
                stopped = Some((StopKind::Observer, format!("stopped at t = {t:.3} s: {e}")));
                break;
            }
        }
        if let Some((since, error)) = stopping.filter(|_| at_rest) {
            let why = format!(
                "RCM lost at t = {since:.3} s (model error {:.3} mm): brought to rest at t = {:.3} s",
                error * 1e3,
                (k + 1) as f64 * period
            );
            stopped = Some((StopKind::RcmLost, why));
            if let Some(p) = options.progress.as_mut() {
                p(k + 1, scene.steps);
            }
            break;
        }
        if let Some(p) = options.progress.as_mut() {
            if (k + 1) % every == 0 || k + 1 == scene.steps {
                p(k + 1, scene.steps);
            }
        }
    }
    if let (Some((since, error)), None) = (stopping, &stopped) {
        let why = format!(
            "RCM lost at t = {since:.3} s (model error {:.3} mm): stopping, not at rest when the scene ended",
            error * 1e3
        );
        stopped = Some((StopKind::RcmLost, why));
    }
    let wall_s = started.elapsed().as_secs_f64();
    if let Some((mut w, path)) = log_out {
        w.flush().map_err(io_error(&path))?;
    }
    if let Some((mut w, path)) = timing_out {
        w.flush().map_err(io_error(&path))?;
    }
    let observer_result = match options.observer.as_mut() {
        Some(obs) => obs.finish(),
        None => Ok(()),
    };

    let mut summary = Summary::new(
        RunFacts {
            scene: &scene.name,
            scene_file: &scene.path.display().to_string(),
            joints: scene
                .chain
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect(),
            planned_steps: scene.steps,
            wall_s,
            stopped,
            rcm_watch: scene.rcm_watch,
            insertion: scene.controller.insertion,
            off_direction_deg: scene.file.outputs.off_direction_deg,
            notes: scene.notes.clone(),
            level: if scene.acceleration.is_some() {
                "acceleration"
            } else {
                "velocity"
            },
        },
        &trace,
    );
    summary.judge(&scene.assertions, trace.measured());
    if let Some(live) = options.live.as_ref() {
        let timing = PacedTiming {
            period_jitter_us: jitter.spread(),
            overruns,
        };
        summary.teleop = Some(live.report(&timing));
    }
    if let Some(dir) = &options.out_dir {
        // The summary first: figures take a while, and a stop asked for meanwhile (or a
        // failing figure) must not cost the run its summary. A stopped run gets no figures.
        write_json(&dir.join("summary.json"), &summary)?;
        #[cfg(feature = "plots")]
        if options.plots && !trace.is_empty() {
            let stop_asked = || options.stop.is_some_and(|s| s.load(Ordering::Relaxed));
            crate::plot::run_figures(&trace, &summary, dir, &stop_asked)?;
        }
    }
    observer_result.map_err(RunError::Observer)?;
    Ok(RunResult { summary, trace })
}

/// The first non-finite quantity of the plant's truth, by name.
fn non_finite_truth(truth: &Truth) -> Option<&'static str> {
    let p = &truth.port;
    if !truth.q.iter().all(|v| v.is_finite()) {
        Some("joint positions")
    } else if !truth.dq.iter().all(|v| v.is_finite()) {
        Some("joint velocities")
    } else if ![
        p.lateral_offset_m,
        p.insertion_depth_m,
        p.contact_force_n,
        p.trocar_displacement_m,
    ]
    .iter()
    .all(|v| v.is_finite())
    {
        Some("port measurement")
    } else {
        None
    }
}

/// What an observer sees: the plant's truth where it has one, else `q` (the ideal plant
/// is where it was commanded).
fn watched<'a>(
    plant: &'a dyn Plant,
    t_s: f64,
    q: &'a [f64],
    status: Option<Status>,
) -> PeriodState<'a> {
    let truth = plant.truth();
    PeriodState {
        t_s,
        q: truth.as_ref().map_or(q, |t| t.q),
        cannula: truth.map(|t| t.cannula),
        status,
    }
}

/// Writes pretty JSON with a trailing newline.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), RunError> {
    let mut text = serde_json::to_string_pretty(value).expect("summaries serialize");
    text.push('\n');
    std::fs::write(path, text).map_err(io_error(path))
}
