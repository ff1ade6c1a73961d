//! Paced runs (tele-operation): each period starts at its wall-clock time start + k T, and
//! how well it kept to that is measured in fixed memory.

use std::time::{Duration, Instant};

use super::PacedTiming;
use crate::record::tally::Histogram;

pub(super) struct Pacer {
    started: Instant,
    period_s: f64,
    /// How far each period started from one period after the previous (µs).
    jitter: Histogram,
    last_start: Option<Instant>,
    /// Periods that started after their deadline.
    overruns: usize,
}

impl Pacer {
    pub fn new(period_s: f64) -> Self {
        Self {
            started: Instant::now(),
            period_s,
            jitter: Histogram::new(),
            last_start: None,
            overruns: 0,
        }
    }

    /// Waits for period `k`'s start; true when it starts more than one period late.
    pub fn wait(&mut self, k: usize) -> bool {
        let due = self.started + Duration::from_secs_f64(k as f64 * self.period_s);
        let now = Instant::now();
        let mut late = false;
        match due.checked_duration_since(now) {
            Some(wait) => std::thread::sleep(wait),
            None => late = now - due > Duration::from_secs_f64(self.period_s),
        }
        // The previous period ended (this one starts) after its deadline: an overrun.
        self.overruns += usize::from(k > 0 && now > due);
        let start = Instant::now();
        if let Some(last) = self.last_start {
            let off_s = ((start - last).as_secs_f64() - self.period_s).abs();
            self.jitter.add(off_s * 1e6);
        }
        self.last_start = Some(start);
        late
    }

    /// Wall-clock time since the run started (s).
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    pub fn timing(&self) -> PacedTiming {
        PacedTiming {
            period_jitter_us: self.jitter.spread(),
            overruns: self.overruns,
        }
    }
}
