//! What the browser views are in a build without the `render` feature: a sink that
//! cannot exist, so that the code around the replay and the live view reads the same in
//! both builds.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use pivot_twin::record::trace::Trace;
use pivot_twin::run::observe::PeriodSink;

/// No value of it exists: without `render` neither view starts.
pub enum Unavailable {}

impl Unavailable {
    pub fn with_watchdog(self, _: Arc<AtomicBool>) -> Unavailable {
        match self {}
    }
}

impl PeriodSink for Unavailable {
    fn period(&mut self, _: &Trace, _: Option<&nalgebra::Isometry3<f64>>) -> Result<(), String> {
        match *self {}
    }

    fn flush(&mut self) -> Result<(), String> {
        match *self {}
    }
}
