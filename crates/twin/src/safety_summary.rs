//! The safety part of summary.json: RCM-loss episodes and the insertion depth against its
//! range.

use pivot_control::InsertionRange;
use serde::Serialize;

use crate::trace::Trace;

/// Runs of consecutive set flags: (first period, last period), the last `None` while the
/// run ends inside one.
pub fn episodes(flags: &[bool]) -> Vec<(usize, Option<usize>)> {
    let mut out: Vec<(usize, Option<usize>)> = Vec::new();
    for (k, &on) in flags.iter().enumerate() {
        let open = out.last().is_some_and(|e| e.1.is_none());
        if on && !open {
            out.push((k, None));
        } else if !on && open {
            out.last_mut().unwrap().1 = Some(k - 1);
        }
    }
    out
}

/// One episode of RCM loss.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct RcmLostEvent {
    pub start_s: f64,
    /// The last period of the episode; `null` if the run ended in it.
    pub end_s: Option<f64>,
    /// The largest model RCM error in the episode (m).
    pub max_m: f64,
}

/// The RCM-loss episodes of a trace.
pub fn rcm_lost_events(trace: &Trace) -> Vec<RcmLostEvent> {
    episodes(&trace.rcm_lost)
        .into_iter()
        .map(|(a, b)| RcmLostEvent {
            start_s: trace.t_s[a],
            end_s: b.map(|b| trace.t_s[b]),
            max_m: trace.rcm_error_m[a..=b.unwrap_or(trace.len() - 1)]
                .iter()
                .fold(0.0, |m, &e| m.max(e)),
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
    pub fn new(trace: &Trace, range: Option<InsertionRange>) -> Self {
        let d = &trace.insertion_depth_m;
        Self {
            range_m: range.map(|r| [r.min_m, r.max_m]),
            min_m: match d.is_empty() {
                true => 0.0,
                false => d.iter().copied().fold(f64::INFINITY, f64::min),
            },
            max_m: d.iter().copied().fold(0.0, f64::max),
            periods_at_bound: trace.insertion_limited.iter().filter(|&&l| l).count(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episodes_open_and_close() {
        let flags = [false, true, true, false, true];
        assert_eq!(episodes(&flags), vec![(1, Some(2)), (4, None)]);
        assert!(episodes(&[]).is_empty());
    }
}
