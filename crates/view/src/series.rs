//! The plots' series at the control rate (thinned evenly when a run is longer than the
//! store holds): f32 is ample for a plot and its readout; time stays f64.

use crate::period::{status_code, ViewPeriod};
use crate::thinning::{keep_even, Take, Thinning};

/// Periods of the plots' series a page carries at most (1 kHz: the first 40 s in full).
pub const SERIES_ROWS: usize = 40_000;

/// One column per quantity; joint positions are row-major (row × joint).
#[derive(Clone, Debug)]
pub struct Series {
    joints: usize,
    measured: bool,
    thin: Thinning,
    pub t_s: Vec<f64>,
    pub rcm_error_m: Vec<f32>,
    /// Empty when the plant measures no port.
    pub rcm_measured_m: Vec<f32>,
    pub scale_rcm: Vec<f32>,
    pub scale_tip: Vec<f32>,
    pub status_rcm: Vec<u8>,
    pub status_tip: Vec<u8>,
    pub q: Vec<f32>,
    pub deviation_rad: Vec<f32>,
    pub insertion_depth_m: Vec<f32>,
    pub saturated: Vec<u8>,
    pub flags: Vec<u8>,
}

impl Series {
    /// Room for `periods` periods (at most [`SERIES_ROWS`]) of a chain of `joints`.
    pub fn new(joints: usize, periods: usize, measured: bool) -> Series {
        let rows = periods.clamp(2, SERIES_ROWS);
        let f = || Vec::with_capacity(rows);
        Series {
            joints,
            measured,
            thin: Thinning::new(rows),
            t_s: Vec::with_capacity(rows),
            rcm_error_m: f(),
            rcm_measured_m: if measured { f() } else { Vec::new() },
            scale_rcm: f(),
            scale_tip: f(),
            status_rcm: Vec::with_capacity(rows),
            status_tip: Vec::with_capacity(rows),
            q: Vec::with_capacity(rows * joints),
            deviation_rad: f(),
            insertion_depth_m: f(),
            saturated: Vec::with_capacity(rows),
            flags: Vec::with_capacity(rows),
        }
    }

    pub fn len(&self) -> usize {
        self.thin.len()
    }

    pub fn is_empty(&self) -> bool {
        self.thin.is_empty()
    }

    /// Every how many periods one is kept.
    pub fn stride(&self) -> usize {
        self.thin.stride()
    }

    pub fn push(&mut self, p: &ViewPeriod) {
        match self.thin.offer() {
            Take::Skip => {}
            Take::Halve => self.halve(),
            Take::Keep { halve } => {
                if halve {
                    self.halve();
                }
                self.append(p);
            }
        }
    }

    fn append(&mut self, p: &ViewPeriod) {
        self.t_s.push(p.t_s);
        self.rcm_error_m.push(p.rcm_error_m as f32);
        if self.measured {
            self.rcm_measured_m
                .push(p.rcm_measured_m.unwrap_or(f64::NAN) as f32);
        }
        self.scale_rcm.push(p.scale[0] as f32);
        self.scale_tip.push(p.scale[1] as f32);
        self.status_rcm.push(status_code(p.status[0]));
        self.status_tip.push(status_code(p.status[1]));
        self.q
            .extend(p.q.iter().take(self.joints).map(|&v| v as f32));
        self.deviation_rad.push(p.deviation_rad as f32);
        self.insertion_depth_m.push(p.insertion_depth_m as f32);
        self.saturated.push(p.saturated.count_ones() as u8);
        self.flags.push(p.flags);
    }

    fn halve(&mut self) {
        keep_even(&mut self.t_s, 1);
        for c in [
            &mut self.rcm_error_m,
            &mut self.rcm_measured_m,
            &mut self.scale_rcm,
            &mut self.scale_tip,
            &mut self.deviation_rad,
            &mut self.insertion_depth_m,
        ] {
            keep_even(c, 1);
        }
        for c in [
            &mut self.status_rcm,
            &mut self.status_tip,
            &mut self.saturated,
            &mut self.flags,
        ] {
            keep_even(c, 1);
        }
        keep_even(&mut self.q, self.joints.max(1));
    }
}
