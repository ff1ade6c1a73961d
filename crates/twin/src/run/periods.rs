//! The loop, one control period at a time, in its phases: pace (a live run keeps to the
//! wall clock), read (the input and the plant's joint readings), step (the controller),
//! watch (the RCM), record (the plant's command, the trace, the log, the observer).

use std::ops::Deref;
use std::sync::atomic::Ordering;
use std::time::Instant;

use nalgebra::Vector6;
use pivot_control::{Controller, StepReport};

use super::input::InputCursor;
use super::observe::{PeriodState, Status};
use super::outputs::Files;
use super::pacing::Pacer;
use super::plant::{Plant, Truth};
use super::rcm_watch::{OnRcmLost, StopKind, Verdict, REST_SPEED};
use super::{PacedTiming, RunError, RunOptions};
use crate::record::trace::Trace;
use crate::scene::Scene;

/// The loop's state between periods. It owns the controller and the plant; the scene is
/// borrowed by a run (`&Scene`) and owned by a stepped session (`Box<Scene>`).
pub(super) struct Periods<S: Deref<Target = Scene>> {
    scene: S,
    controller: Controller,
    plant: Box<dyn Plant>,
    q: Vec<f64>,
    dq: Vec<f64>,
    cursor: InputCursor,
    pacer: Pacer,
    /// Set when the RCM is lost with `on_rcm_lost = "stop"`: (time, model error).
    stopping: Option<(f64, f64)>,
    /// Why the run ended early, once it has.
    stopped: Option<(StopKind, String)>,
    wall_s: f64,
}

/// After a period: go on, or end the run for this reason.
type Flow = Option<(StopKind, String)>;

impl<S: Deref<Target = Scene>> Periods<S> {
    pub fn new(scene: S, controller: Controller, plant: Box<dyn Plant>) -> Self {
        let (n, period_s) = (scene.chain.dof(), scene.period_s());
        Self {
            scene,
            controller,
            plant,
            q: vec![0.0; n],
            dq: vec![0.0; n],
            cursor: InputCursor::default(),
            pacer: Pacer::new(period_s),
            stopping: None,
            stopped: None,
            wall_s: 0.0,
        }
    }

    /// Every period of the scene, until one ends the run. An error is a file that could
    /// not be written; the reason a run ended early is [`Self::stopped`]. The wall clock
    /// of a paced run starts when the loop is made.
    pub fn run(
        &mut self,
        options: &mut RunOptions,
        trace: &mut Trace,
        files: &mut Files,
    ) -> Result<(), RunError> {
        let result = self.each_period(options, trace, files);
        self.wall_s = self.pacer.elapsed_s();
        if let (Some((since, error)), None) = (self.stopping, &self.stopped) {
            let why = format!(
                "RCM lost at t = {since:.3} s (model error {:.3} mm): stopping, not at rest when the scene ended",
                error * 1e3
            );
            self.stopped = Some((StopKind::RcmLost, why));
        }
        result
    }

    fn each_period(
        &mut self,
        options: &mut RunOptions,
        trace: &mut Trace,
        files: &mut Files,
    ) -> Result<(), RunError> {
        let steps = self.scene.steps;
        let every = (steps / 100).max(1);
        for k in 0..steps {
            if let Some(flow) = self.period(k, options, trace, files)? {
                self.stopped = Some(flow);
                break;
            }
            if let Some(p) = options.progress.as_mut() {
                if (k + 1) % every == 0 || k + 1 == steps {
                    p(k + 1, steps);
                }
            }
        }
        Ok(())
    }

    pub fn stopped(&mut self) -> Option<(StopKind, String)> {
        self.stopped.take()
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn timing(&self) -> PacedTiming {
        self.pacer.timing()
    }

    pub fn wall_s(&self) -> f64 {
        self.wall_s
    }

    /// Period `k`: its phases in order.
    pub fn period(
        &mut self,
        k: usize,
        options: &mut RunOptions,
        trace: &mut Trace,
        files: &mut Files,
    ) -> Result<Flow, RunError> {
        let (period_s, steps) = (self.scene.period_s(), self.scene.steps);
        let t = k as f64 * period_s;
        if options.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            let why = format!("interrupted at t = {t:.3} s");
            return Ok(Some((StopKind::Interrupted, why)));
        }
        let late = options.paced && self.pacer.wait(k);
        let input = self.read(options, t, late);
        let clock = Instant::now();
        let report = match self
            .controller
            .step(&self.q, &self.dq, &self.scene.trocar, &input)
        {
            Ok(r) => r,
            Err(e) if e.is_non_finite() => {
                let why = format!("non-finite value at t = {t:.3} s (period {k}): {e}");
                return Ok(Some((StopKind::NonFinite, why)));
            }
            Err(e) => {
                let why = format!("controller failed at t = {t:.3} s: {e}");
                return Ok(Some((StopKind::Controller, why)));
            }
        };
        let verdict = watch(&self.scene, &mut self.stopping, t, report);
        let solve_us = clock.elapsed().as_secs_f64() * 1e6;
        let plant = &mut *self.plant;
        if let Some(flow) = record(plant, trace, files, (t, k), report, verdict, solve_us)? {
            return Ok(Some(flow));
        }
        let t_end = (k + 1) as f64 * period_s;
        if let Some(obs) = options.observer.as_mut() {
            let state = watched(&*self.plant, t_end, &report.q_command, Some(status(report)));
            if let Err(e) = obs.period(&state) {
                let why = format!("stopped at t = {t:.3} s: {e}");
                return Ok(Some((StopKind::Observer, why)));
            }
        }
        let at_rest = report.dq_command.iter().all(|v| v.abs() < REST_SPEED);
        let Some((since, error)) = self.stopping.filter(|_| at_rest) else {
            return Ok(None);
        };
        let why = format!(
            "RCM lost at t = {since:.3} s (model error {:.3} mm): brought to rest at t = {t_end:.3} s",
            error * 1e3,
        );
        if let Some(p) = options.progress.as_mut() {
            p(k + 1, steps);
        }
        Ok(Some((StopKind::RcmLost, why)))
    }

    /// The input of the period at `t` (zero once the RCM is lost, the controller braking)
    /// and the plant's joint readings.
    fn read(&mut self, options: &mut RunOptions, t: f64, late: bool) -> Vector6<f64> {
        let mut input = match options.live.as_mut() {
            Some(live) => live.twist(t, late),
            None => self.scene.input.twist(t, &mut self.cursor),
        };
        if self.stopping.is_some() {
            input = Vector6::zeros();
            self.controller.brake_to_rest();
        }
        self.plant.read(&mut self.q, &mut self.dq);
        input
    }
}

/// The RCM watch's verdict on the period; a loss with `on_rcm_lost = "stop"` starts the
/// stop (`stopping`: when, and the model error then).
fn watch(scene: &Scene, stopping: &mut Option<(f64, f64)>, t: f64, r: &StepReport) -> Verdict {
    let rcm_status = r
        .tasks
        .first()
        .map_or(pivot_sns::TaskStatus::Met, |t| t.status);
    let rcm_error = r.rcm.error.norm();
    let predicted = r.rcm_outlook.predicted_error_m;
    let verdict = scene.rcm_watch.judge(t, rcm_status, rcm_error, predicted);
    let lost = verdict == Verdict::Lost;
    if lost && stopping.is_none() && scene.rcm_watch.on_lost == OnRcmLost::Stop {
        *stopping = Some((t, rcm_error));
    }
    verdict
}

/// The command sent to the plant, and the period recorded: the trace (with the plant's
/// truth) and the log. A non-finite truth ends the run.
fn record(
    plant: &mut dyn Plant,
    trace: &mut Trace,
    files: &mut Files,
    (t, k): (f64, usize),
    report: &StepReport,
    verdict: Verdict,
    solve_us: f64,
) -> Result<Flow, RunError> {
    plant.command(&report.q_command, &report.dq_command);
    let truth = plant.truth();
    if let Some(what) = truth.as_ref().and_then(non_finite_truth) {
        let why = format!("non-finite value at t = {t:.3} s (period {k}): plant {what}");
        return Ok(Some((StopKind::NonFinite, why)));
    }
    trace.push(t, report, verdict, solve_us);
    if let Some(truth) = &truth {
        trace.push_truth(truth);
    }
    files.record(trace, (t, solve_us), truth.as_ref().map(|t| &t.cannula))?;
    trace.settle();
    Ok(None)
}

/// The period in a few numbers, for a status line.
fn status(report: &StepReport) -> Status {
    let task_status = |k: usize| {
        report
            .tasks
            .get(k)
            .map_or(pivot_sns::TaskStatus::Met, |t| t.status)
    };
    Status {
        scales: report.scales(),
        statuses: [task_status(0), task_status(1)],
        rcm_error_m: report.rcm.error.norm(),
        saturated: report.saturated.len(),
        estop: report.estop,
    }
}

/// The first non-finite quantity of the plant's truth, by name.
fn non_finite_truth(truth: &Truth) -> Option<&'static str> {
    let p = &truth.port;
    let port = [
        p.lateral_offset_m,
        p.insertion_depth_m,
        p.contact_force_n,
        p.trocar_displacement_m,
    ];
    if !truth.q.iter().all(|v| v.is_finite()) {
        Some("joint positions")
    } else if !truth.dq.iter().all(|v| v.is_finite()) {
        Some("joint velocities")
    } else if !port.iter().all(|v| v.is_finite()) {
        Some("port measurement")
    } else {
        None
    }
}

/// What an observer sees: the plant's truth where it has one, else `q` (the ideal plant
/// is where it was commanded).
pub(super) fn watched<'a>(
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
