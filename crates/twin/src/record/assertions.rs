//! Bounds a scene asserts on its summary metrics, and their verdicts.

use crate::record::metrics::{MetricInfo, Reading, METRICS};
use crate::record::summary::Summary;

pub use crate::record::summary::Verdict;
pub use crate::record::trace::TASK_NAMES;

/// A summary metric a scene can bound: a row of [`crate::record::metrics::METRICS`]. All are
/// deterministic for a given scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Metric(usize);

impl Metric {
    /// Every metric, in the table's order.
    pub fn all() -> Vec<Metric> {
        (0..METRICS.len()).map(Metric).collect()
    }

    pub(crate) fn info(&self) -> &'static MetricInfo {
        &METRICS[self.0]
    }

    /// Whether the metric exists only with the physics plant.
    pub fn needs_physics(&self) -> bool {
        self.info().physics
    }

    /// The name as in summary.json (`scaling.min_scale.tip` for element 1 of the array).
    pub fn name(&self) -> String {
        self.info().name.to_string()
    }

    pub fn parse(name: &str) -> Option<Metric> {
        METRICS.iter().position(|m| m.name == name).map(Metric)
    }
}

impl Summary {
    /// A metric's value in this summary.
    pub fn reading(&self, metric: Metric) -> Reading {
        (metric.info().read)(self)
    }

    /// The verdicts of `assertions` on this summary (`measured`: the plant measured the
    /// port, so the physics-only metrics are judged, not skipped).
    pub fn judge(&mut self, assertions: &[Assertion], measured: bool) {
        self.assertions = assertions
            .iter()
            .map(|a| a.judge(self.reading(a.metric), measured))
            .collect();
    }
}

/// `metric ≤ max` and/or `metric ≥ min`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assertion {
    pub metric: Metric,
    pub max: Option<f64>,
    pub min: Option<f64>,
}

impl Assertion {
    pub fn bound_text(&self) -> String {
        let mut parts = Vec::new();
        if let Some(max) = self.max {
            parts.push(format!("<= {max}"));
        }
        if let Some(min) = self.min {
            parts.push(format!(">= {min}"));
        }
        parts.join(" and ")
    }

    /// The verdict on a reading; `measured` says whether the run had the physics plant.
    pub fn judge(&self, reading: Reading, measured: bool) -> Verdict {
        let v = reading.value;
        if self.metric.needs_physics() && !measured {
            return Verdict {
                name: self.metric.name(),
                bound: self.bound_text(),
                value: v,
                at_s: None,
                passed: true,
                excess: 0.0,
                skipped: true,
            };
        }
        let over = self.max.map_or(0.0, |m| (v - m).max(0.0));
        let under = self.min.map_or(0.0, |m| (m - v).max(0.0));
        let passed = !v.is_nan() && over == 0.0 && under == 0.0;
        Verdict {
            name: self.metric.name(),
            bound: self.bound_text(),
            value: v,
            at_s: reading.at_s,
            passed,
            excess: if v.is_nan() { f64::NAN } else { over + under },
            skipped: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_metric_name_parses_back_and_names_a_task_as_the_logs_do() {
        for m in Metric::all() {
            assert_eq!(Metric::parse(&m.name()), Some(m));
        }
        assert_eq!(Metric::parse("rcm.max"), None);
        for (i, task) in TASK_NAMES.iter().enumerate() {
            let m = Metric::parse(&format!("scaling.min_scale.{task}")).unwrap();
            assert_eq!(m, Metric::all()[7 + i]);
        }
        let physics: Vec<String> = Metric::all()
            .iter()
            .filter(|m| m.needs_physics())
            .map(Metric::name)
            .collect();
        assert_eq!(physics.len(), 7, "{physics:?}");
        assert!(physics.iter().all(|n| n.starts_with("rcm.measured")
            || n.starts_with("trocar.")
            || n.starts_with("tracking.")
            || n.starts_with("measured_violations.")));
    }

    #[test]
    fn verdicts_measure_the_excess() {
        let a = Assertion {
            metric: Metric::parse("rcm.model_max_m").unwrap(),
            max: Some(1.0),
            min: Some(0.5),
        };
        let r = |value| Reading { value, at_s: None };
        let judge = |r: Reading| a.judge(r, true);
        assert!(judge(r(0.7)).passed);
        assert!(judge(r(1.0)).passed);
        let v = judge(r(1.25));
        assert!(!v.passed && v.excess == 0.25);
        let v = judge(r(0.25));
        assert!(!v.passed && v.excess == 0.25);
        assert!(!judge(r(f64::NAN)).passed);
        assert_eq!(a.bound_text(), "<= 1 and >= 0.5");
        let measured = Assertion {
            metric: Metric::parse("rcm.measured_max_m").unwrap(),
            max: Some(1e-3),
            min: None,
        };
        let v = measured.judge(r(f64::NAN), false);
        assert!(v.skipped && v.passed);
        assert!(!measured.judge(r(f64::NAN), true).passed);
    }
}
