//! The campaign's aggregate: a pure function of the spec and the case records (sorted by
//! case), so shards merged give exactly what one process gives.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::spec::{CampaignSpec, Stat};
use super::CaseRecord;

/// How many worst cases are listed per metric.
pub const WORST_KEPT: usize = 5;
/// How many failed cases keep their full outputs.
pub const FAILED_KEPT: usize = 3;

/// Count and order statistics of one metric over the cases that measured it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MetricStats {
    pub count: usize,
    pub min: Option<f64>,
    pub median: Option<f64>,
    pub mean: Option<f64>,
    pub p95: Option<f64>,
    pub p99: Option<f64>,
    pub max: Option<f64>,
}

impl MetricStats {
    fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        let n = values.len();
        if n == 0 {
            return Self::default();
        }
        // Nearest rank: the smallest value with at least p % of the cases at or below it.
        let rank = |p: f64| values[((p / 100.0 * n as f64).ceil() as usize).clamp(1, n) - 1];
        Self {
            count: n,
            min: Some(values[0]),
            median: Some(rank(50.0)),
            mean: Some(values.iter().sum::<f64>() / n as f64),
            p95: Some(rank(95.0)),
            p99: Some(rank(99.0)),
            max: Some(values[n - 1]),
        }
    }

    pub fn get(&self, stat: Stat) -> Option<f64> {
        match stat {
            Stat::Min => self.min,
            Stat::Median => self.median,
            Stat::Mean => self.mean,
            Stat::P95 => self.p95,
            Stat::P99 => self.p99,
            Stat::Max => self.max,
            Stat::Fraction => None,
        }
    }
}

/// A campaign assertion judged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AssertionResult {
    pub metric: String,
    pub stat: String,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// None: no case measured the metric (fails).
    pub value: Option<f64>,
    pub passed: bool,
}

/// A case that did not pass, why, and how to rerun it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailedCase {
    pub case: u64,
    pub stop_kind: Option<String>,
    pub message: Option<String>,
    pub command: String,
}

/// One of a metric's worst cases and how to rerun it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorstCase {
    pub case: u64,
    pub value: f64,
    pub command: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    pub name: String,
    pub spec: String,
    pub scene: String,
    pub seed: u64,
    /// Cases in the spec, and cases these records hold.
    pub cases_planned: u64,
    pub cases: usize,
    pub passed: usize,
    pub failed: usize,
    /// Cases refused at load (a variation outside what the scene accepts).
    pub refused: usize,
    pub stop_kinds: BTreeMap<String, usize>,
    pub periods: u64,
    pub metrics: BTreeMap<String, MetricStats>,
    pub assertions: Vec<AssertionResult>,
    pub worst: BTreeMap<String, Vec<WorstCase>>,
    /// The first failed cases (up to 20, by index).
    pub failed_cases: Vec<FailedCase>,
}

impl Aggregate {
    pub fn new(spec: &CampaignSpec, records: &[CaseRecord]) -> Aggregate {
        let passed = records.iter().filter(|r| r.passed).count();
        let mut stop_kinds = BTreeMap::new();
        for r in records {
            if let Some(k) = &r.stop_kind {
                *stop_kinds.entry(k.clone()).or_insert(0) += 1;
            }
        }
        let values = |m: &str| -> Vec<(u64, f64)> {
            records
                .iter()
                .filter_map(|r| r.metrics.get(m).copied().flatten().map(|v| (r.case, v)))
                .collect()
        };
        let mut metrics = BTreeMap::new();
        let mut worst = BTreeMap::new();
        for m in &spec.metrics {
            let v = values(m);
            metrics.insert(m.clone(), MetricStats::of(v.iter().map(|x| x.1).collect()));
            let mut ranked = v;
            let low_is_bad = lower_is_worse(spec, m);
            ranked.sort_by(|a, b| {
                let order = if low_is_bad {
                    a.1.total_cmp(&b.1)
                } else {
                    b.1.total_cmp(&a.1)
                };
                order.then(a.0.cmp(&b.0))
            });
            let kept = ranked
                .into_iter()
                .take(WORST_KEPT)
                .map(|(case, value)| WorstCase {
                    case,
                    value,
                    command: rerun_command(spec, case),
                })
                .collect();
            worst.insert(m.clone(), kept);
        }
        let assertions = spec
            .assertions
            .iter()
            .map(|a| {
                let value = match a.stat {
                    Stat::Fraction if !records.is_empty() => {
                        Some(passed as f64 / records.len() as f64)
                    }
                    Stat::Fraction => None,
                    stat => metrics
                        .get(&a.metric)
                        .and_then(|s: &MetricStats| s.get(stat)),
                };
                let passed = value.is_some_and(|v| {
                    a.min.is_none_or(|lo| v >= lo) && a.max.is_none_or(|hi| v <= hi)
                });
                AssertionResult {
                    metric: a.metric.clone(),
                    stat: a.stat.name().into(),
                    min: a.min,
                    max: a.max,
                    value,
                    passed,
                }
            })
            .collect();
        let failed_cases = records
            .iter()
            .filter(|r| !r.passed)
            .take(20)
            .map(|r| FailedCase {
                case: r.case,
                stop_kind: r.stop_kind.clone(),
                message: r.message.clone(),
                command: rerun_command(spec, r.case),
            })
            .collect();
        Aggregate {
            name: spec.name.clone(),
            spec: spec.path.display().to_string(),
            scene: spec.scene.display().to_string(),
            seed: spec.seed,
            cases_planned: spec.cases,
            cases: records.len(),
            passed,
            failed: records.len() - passed,
            refused: records
                .iter()
                .filter(|r| r.stop_kind.as_deref() == Some("refused"))
                .count(),
            stop_kinds,
            periods: records.iter().map(|r| r.periods).sum(),
            metrics,
            assertions,
            worst,
            failed_cases,
        }
    }

    pub fn passed(&self) -> bool {
        self.assertions.iter().all(|a| a.passed)
    }

    /// The cases whose full outputs a campaign keeps: the worst case of each metric that
    /// varies (one all cases share says nothing) and the first [`FAILED_KEPT`] failed
    /// ones, in case order.
    pub fn kept_cases(&self) -> Vec<u64> {
        let varies = |m: &String| self.metrics.get(m).is_some_and(|s| s.min != s.max);
        let mut kept: Vec<u64> = self
            .worst
            .iter()
            .filter(|(m, _)| varies(m))
            .filter_map(|(_, w)| w.first().map(|w| w.case))
            .chain(self.failed_cases.iter().take(FAILED_KEPT).map(|f| f.case))
            .collect();
        kept.sort_unstable();
        kept.dedup();
        kept
    }
}

/// A metric whose low values are the bad ones: one bounded below by an assertion, or a
/// task scale.
fn lower_is_worse(spec: &CampaignSpec, metric: &str) -> bool {
    let bounded_below = spec
        .assertions
        .iter()
        .any(|a| a.metric == metric && a.min.is_some() && a.max.is_none());
    bounded_below || metric.starts_with("scaling.min_scale")
}

/// The command that reruns one case with its full outputs.
pub fn rerun_command(spec: &CampaignSpec, case: u64) -> String {
    format!(
        "pivot campaign {} --case {case} --out out/{}-case-{case}",
        spec.path.display(),
        spec.name
    )
}
