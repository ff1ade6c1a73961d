//! What a run leaves behind: the per-period trace, the log, the tallies the summary is
//! made of, the summary and its assertions, the figures.

pub mod assertions;
pub mod font;
pub mod log;
pub mod log_columns;
pub mod metrics;
pub mod path_summary;
#[cfg(feature = "plots")]
pub mod plot;
mod run_tally;
pub mod safety_summary;
pub mod summary;
pub mod tally;
pub mod trace;
