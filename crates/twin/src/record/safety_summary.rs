//! The safety part of summary.json: RCM-loss episodes and the insertion depth against its
//! range.

use pivot_control::InsertionRange;
use serde::Serialize;

use crate::record::trace::RunTally;

/// One episode of RCM loss.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct RcmLostEvent {
    pub start_s: f64,
    /// The last period of the episode; `null` if the run ended in it.
    pub end_s: Option<f64>,
    /// The largest model RCM error in the episode (m).
    pub max_m: f64,
}

/// The RCM-loss episodes of a run.
pub fn rcm_lost_events(tally: &RunTally) -> Vec<RcmLostEvent> {
    tally
        .rcm_lost
        .list
        .iter()
        .map(|e| RcmLostEvent {
            start_s: e.start_s,
            end_s: e.end_s,
            max_m: e.max,
        })
        .collect()
}

/// The insertion depth (model, at the measured state) over the run.
#[derive(Clone, Debug, Serialize)]
pub struct Insertion {
    /// The range in force (m), `null` when unlimited.
    pub range_m: Option<[f64; 2]>,
    pub min_m: f64,
    pub max_m: f64,
    /// Periods in which the range held back the insertion part of the input.
    pub periods_at_bound: usize,
}

impl Insertion {
    pub fn new(tally: &RunTally, range: Option<InsertionRange>) -> Self {
        Self {
            range_m: range.map(|r| [r.min_m, r.max_m]),
            min_m: tally.insertion_min(),
            max_m: tally.insertion_max_m,
            periods_at_bound: tally.insertion_limited_periods,
        }
    }
}
