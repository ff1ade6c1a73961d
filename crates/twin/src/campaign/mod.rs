//! Campaigns: thousands of seeded random variations of one scene, run in parallel, each
//! case reproducible from (seed, index) alone, with statistics and assertions over the
//! cases (`pivot campaign`). This module runs cases and aggregates them; `output` writes
//! and reads the files.

pub mod aggregate;
pub mod kept;
pub mod output;
pub mod report;
pub mod sample;
pub mod spec;
pub mod sweep;
mod units;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::record::assertions::Metric;
use crate::{run, RunOptions, Scene};
pub use aggregate::Aggregate;
pub use sample::case_overrides;
pub use spec::CampaignSpec;

/// What one case showed: enough to aggregate, judge and reproduce it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseRecord {
    pub case: u64,
    pub seed: u64,
    /// The `--set` overrides the case applied to the base scene, in order.
    pub overrides: Vec<String>,
    /// The spec's metrics (null: not measured on this plant, or the scene was refused).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// The run completed and the scene's own assertions passed.
    pub passed: bool,
    pub completed: bool,
    /// How the run stopped (`rcm-lost`, `non-finite`, …), `refused` when the scene did not
    /// load, `error` when the run could not start.
    pub stop_kind: Option<String>,
    /// Why it was refused or stopped, or which of the scene's assertions failed.
    pub message: Option<String>,
    pub periods: u64,
}

/// Which cases a process runs: all, or a shard (index ≡ `index` mod `count`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    All,
    Shard { index: u64, count: u64 },
}

impl Selection {
    pub fn cases(self, total: u64) -> Vec<u64> {
        match self {
            Selection::All => (0..total).collect(),
            Selection::Shard { index, count } => (index..total).step_by(count as usize).collect(),
        }
    }
}

/// Runs case `case` of `spec` (headless, nothing written) and records it.
pub fn run_case(spec: &CampaignSpec, case: u64, stop: Option<&AtomicBool>) -> CaseRecord {
    run_case_into(spec, case, stop, None)
}

/// [`run_case`], writing the run's log, summary and figures into `out_dir` when given
/// (the same numbers: a run does not depend on what it writes).
pub fn run_case_into(
    spec: &CampaignSpec,
    case: u64,
    stop: Option<&AtomicBool>,
    out_dir: Option<std::path::PathBuf>,
) -> CaseRecord {
    let overrides = case_overrides(spec, case);
    let mut record = CaseRecord {
        case,
        seed: spec.seed,
        metrics: spec.metrics.iter().map(|m| (m.clone(), None)).collect(),
        overrides,
        passed: false,
        completed: false,
        stop_kind: None,
        message: None,
        periods: 0,
    };
    let scene = match Scene::load(&spec.scene, &record.overrides) {
        Ok(s) => s,
        Err(e) => {
            record.stop_kind = Some("refused".into());
            record.message = Some(e.to_string());
            return record;
        }
    };
    let writes = out_dir.is_some();
    let options = RunOptions {
        stop,
        out_dir,
        log: writes,
        plots: writes && scene.file.outputs.plots,
        ..RunOptions::default()
    };
    match run(&scene, options) {
        Ok(r) => {
            let s = &r.summary;
            for (name, slot) in record.metrics.iter_mut() {
                let value = Metric::parse(name).map(|m| s.reading(m).value);
                *slot = value.filter(|v| v.is_finite());
            }
            record.passed = s.passed();
            record.completed = s.completed;
            record.stop_kind = s.stop_kind.map(|k| {
                serde_json::to_value(k)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default()
            });
            record.message = s.stopped.clone().or_else(|| units::failed_assertions(s));
            record.periods = s.steps as u64;
        }
        Err(e) => {
            record.stop_kind = Some("error".into());
            record.message = Some(e.to_string());
        }
    }
    record
}

/// Runs `cases` on `workers` threads, each taking the next case when it is free; the
/// records come back in case order whatever the timing. `done` is told the count after
/// each case; `stop` ends the campaign after the cases under way (they are cut short).
pub fn run_cases(
    spec: &CampaignSpec,
    cases: &[u64],
    workers: usize,
    stop: Option<&AtomicBool>,
    done: &(dyn Fn(usize) + Sync),
) -> Vec<CaseRecord> {
    let next = AtomicU64::new(0);
    let finished = AtomicU64::new(0);
    let records = Mutex::new(Vec::with_capacity(cases.len()));
    std::thread::scope(|scope| {
        for _ in 0..workers.max(1) {
            scope.spawn(|| loop {
                if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::Relaxed) as usize;
                let Some(&case) = cases.get(k) else { break };
                let record = run_case(spec, case, stop);
                records
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push(record);
                done(finished.fetch_add(1, Ordering::Relaxed) as usize + 1);
            });
        }
    });
    let mut records = records.into_inner().unwrap_or_else(|p| p.into_inner());
    records.sort_by_key(|r| r.case);
    records
}
