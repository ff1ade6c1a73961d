//! Hooks for whoever watches a run period by period: an observer (the video recorder)
//! sees what really happened, after the plant has stepped, and may stop the run with a
//! message; a period sink (a recording) gets every period's full record.

use nalgebra::Isometry3;

/// The state after one period, in the base frame.
#[derive(Clone, Copy, Debug)]
pub struct PeriodState<'a> {
    /// Simulated time at the end of the period (s); 0 at the start.
    pub t_s: f64,
    /// Joint positions of the robot (rad or m, chain order): the plant's truth, or the
    /// command on the ideal plant.
    pub q: &'a [f64],
    /// The cannula's actual pose, when the plant simulates one.
    pub cannula: Option<Isometry3<f64>>,
    /// What the controller did this period (`None` before the first).
    pub status: Option<Status>,
}

/// The controller's period in a few numbers, for a status line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// Task scales: RCM, tip (1 = met, 0 = dropped).
    pub scales: [f64; 2],
    /// Task statuses: RCM, tip.
    pub statuses: [pivot_sns::TaskStatus; 2],
    /// The controller's model RCM error (m).
    pub rcm_error_m: f64,
    /// Joints commanded at a bound of their box.
    pub saturated: usize,
    /// The software e-stop braked the robot.
    pub estop: bool,
}

/// Called with the state at the start (`status: None`), after every period, and once at
/// the end (also when a run is cut short, so that a recorder can close its file).
pub trait Observer {
    fn period(&mut self, state: &PeriodState) -> Result<(), String>;
    fn finish(&mut self) -> Result<(), String>;
}

/// Receives every period's full record as log.csv does, before a bounded trace thins its
/// rows (an MCAP recording): the trace's last row is the period, `cannula` the plant's
/// cannula pose when it simulates one. Its error stops the run.
pub trait PeriodSink {
    fn period(
        &mut self,
        trace: &crate::record::trace::Trace,
        cannula: Option<&Isometry3<f64>>,
    ) -> Result<(), String>;
    /// Makes what was written so far readable (also when the run is cut short).
    fn flush(&mut self) -> Result<(), String>;
}

/// Several sinks as one: each period goes to each, in order; the first error stops.
#[derive(Default)]
pub struct Sinks<'a>(pub Vec<&'a mut dyn PeriodSink>);

impl PeriodSink for Sinks<'_> {
    fn period(
        &mut self,
        trace: &crate::record::trace::Trace,
        cannula: Option<&Isometry3<f64>>,
    ) -> Result<(), String> {
        self.0.iter_mut().try_for_each(|s| s.period(trace, cannula))
    }

    fn flush(&mut self) -> Result<(), String> {
        // Every sink gets its flush, whatever an earlier one said.
        let mut first = Ok(());
        for s in &mut self.0 {
            let r = s.flush();
            if first.is_ok() {
                first = r;
            }
        }
        first
    }
}
