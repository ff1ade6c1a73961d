//! One period as the views show it: the pose drawn, the command's pose for the ghost, and
//! the numbers the plots and the readout carry.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use nalgebra::Isometry3;
use pivot_sns::TaskStatus;
use pivot_twin::record::trace::Trace;

/// Bits of [`ViewPeriod::flags`].
pub mod flag {
    pub const ESTOP: u8 = 1;
    pub const HELD: u8 = 2;
    pub const RCM_LOST: u8 = 4;
    pub const INSERTION_LIMITED: u8 = 8;
    /// Tele-op: the watchdog held the command at zero.
    pub const WATCHDOG: u8 = 16;
    /// A commanded joint value beyond its limit this period.
    pub const CROSSED: u8 = 32;
}

/// A period's numbers, borrowed from whoever holds them (the trace, a row of log.csv).
#[derive(Clone, Copy, Debug)]
pub struct ViewPeriod<'a> {
    /// Simulated time at the end of the period (s).
    pub t_s: f64,
    /// Joint positions drawn (rad or m, chain order): the plant's truth, or the command
    /// on the ideal plant.
    pub q: &'a [f64],
    /// The commanded joint positions (the ghost).
    pub q_cmd: &'a [f64],
    /// The cannula's simulated pose (base frame), when the plant simulates one.
    pub cannula: Option<Isometry3<f64>>,
    /// Task scales and statuses: RCM, tip.
    pub scale: [f64; 2],
    pub status: [TaskStatus; 2],
    /// Bit j: joint j commanded at a bound of its box.
    pub saturated: u64,
    /// The controller's model RCM error (m).
    pub rcm_error_m: f64,
    /// The measured lateral offset of the shaft at the port (m), on the physics plant.
    pub rcm_measured_m: Option<f64>,
    pub insertion_depth_m: f64,
    /// Angle between the commanded and achieved tip twists (rad).
    pub deviation_rad: f64,
    /// [`flag`] bits.
    pub flags: u8,
}

impl<'a> ViewPeriod<'a> {
    /// The trace's last row (the period just run). `crossed` and `watchdog` come from
    /// outside the row: the trace counts crossings, the tele-op input owns the watchdog.
    pub fn last_of(
        trace: &'a Trace,
        cannula: Option<&Isometry3<f64>>,
        crossed: bool,
        watchdog: bool,
    ) -> ViewPeriod<'a> {
        let k = trace.len() - 1;
        let n = trace.joints;
        let row = k * n..(k + 1) * n;
        let q_cmd = &trace.q_cmd[row.clone()];
        let q = trace.q_true.get(row).unwrap_or(q_cmd);
        let port = trace.port.get(k);
        let bits = [
            (trace.estop[k], flag::ESTOP),
            (trace.held[k], flag::HELD),
            (trace.rcm_lost[k], flag::RCM_LOST),
            (trace.insertion_limited[k], flag::INSERTION_LIMITED),
            (watchdog, flag::WATCHDOG),
            (crossed, flag::CROSSED),
        ];
        ViewPeriod {
            t_s: trace.t_s[k],
            q,
            q_cmd,
            cannula: cannula.copied(),
            scale: trace.scale[k],
            status: trace.status[k],
            saturated: trace.saturated[k],
            rcm_error_m: trace.rcm_error_m[k],
            rcm_measured_m: port.map(|p| p.lateral_offset_m),
            insertion_depth_m: trace.insertion_depth_m[k],
            deviation_rad: trace.deviation_rad[k],
            flags: bits
                .iter()
                .filter(|(on, _)| *on)
                .fold(0, |acc, (_, bit)| acc | bit),
        }
    }
}

/// What a sink needs besides the trace's last row to make its [`ViewPeriod`]: the
/// crossings counted so far (a new one marks the period) and the tele-op watchdog's flag.
#[derive(Debug, Default)]
pub struct PeriodReader {
    crossings: usize,
    watchdog: Option<Arc<AtomicBool>>,
}

impl PeriodReader {
    /// Marks the periods the tele-op watchdog held (its flag, shared with the input).
    pub fn with_watchdog(flag: Arc<AtomicBool>) -> PeriodReader {
        PeriodReader {
            crossings: 0,
            watchdog: Some(flag),
        }
    }

    /// The period just run (call once per period: it counts the crossings).
    pub fn read<'a>(
        &mut self,
        trace: &'a Trace,
        cannula: Option<&Isometry3<f64>>,
    ) -> ViewPeriod<'a> {
        let crossings: usize = trace.violations.iter().map(|c| c.periods).sum();
        let crossed = crossings > self.crossings;
        self.crossings = crossings;
        let watchdog = self
            .watchdog
            .as_ref()
            .is_some_and(|w| w.load(Ordering::Relaxed));
        ViewPeriod::last_of(trace, cannula, crossed, watchdog)
    }
}

/// A status as the page's number for it: met 0, scaled 1, conflict 2, infeasible 3.
pub fn status_code(status: TaskStatus) -> u8 {
    match status {
        TaskStatus::Met => 0,
        TaskStatus::Scaled(_) => 1,
        TaskStatus::Conflict => 2,
        TaskStatus::Infeasible => 3,
    }
}
