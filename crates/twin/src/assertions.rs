//! Bounds a scene asserts on its summary metrics, and their verdicts.

use serde::Serialize;

/// The tasks of the stack, in priority order, as they are named in metrics and logs.
pub const TASK_NAMES: [&str; 2] = ["rcm", "tip"];

/// A summary metric a scene can bound. All are deterministic for a given scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    RcmModelMax,
    RcmModelRms,
    TipDeviationMax,
    TipDeviationRms,
    ViolationsPosition,
    ViolationsVelocity,
    ViolationsAcceleration,
    /// Per task index.
    MinScale(usize),
    ScaledPeriods(usize),
    PeriodsWithSaturation,
    AccelerationBeyondAmax,
    EstopEvents,
    EstopPeriods,
    ScaleOscillations,
    RcmLostEvents,
    RcmAfterSettlingMax,
    InsertionMin,
    InsertionMax,
    InsertionPeriodsAtBound,
    TipOffDirectionPeriods,
    TipMaxOffPath,
    TipFrozenPeriods,
    EstopRcmMax,
    // Measured on the physics plant.
    RcmMeasuredMax,
    RcmMeasuredRms,
    TrocarMaxForce,
    TrocarMaxDisplacement,
    TrackingMaxJointError,
    MeasuredViolationsPosition,
    MeasuredViolationsVelocity,
}

impl Metric {
    pub fn all() -> Vec<Metric> {
        let mut v = vec![
            Metric::RcmModelMax,
            Metric::RcmModelRms,
            Metric::TipDeviationMax,
            Metric::TipDeviationRms,
            Metric::ViolationsPosition,
            Metric::ViolationsVelocity,
            Metric::ViolationsAcceleration,
        ];
        for t in 0..TASK_NAMES.len() {
            v.push(Metric::MinScale(t));
        }
        for t in 0..TASK_NAMES.len() {
            v.push(Metric::ScaledPeriods(t));
        }
        v.push(Metric::PeriodsWithSaturation);
        v.extend([
            Metric::AccelerationBeyondAmax,
            Metric::EstopEvents,
            Metric::EstopPeriods,
            Metric::ScaleOscillations,
            Metric::RcmLostEvents,
            Metric::RcmAfterSettlingMax,
            Metric::InsertionMin,
            Metric::InsertionMax,
            Metric::InsertionPeriodsAtBound,
            Metric::TipOffDirectionPeriods,
            Metric::TipMaxOffPath,
            Metric::TipFrozenPeriods,
            Metric::EstopRcmMax,
        ]);
        v.extend([
            Metric::RcmMeasuredMax,
            Metric::RcmMeasuredRms,
            Metric::TrocarMaxForce,
            Metric::TrocarMaxDisplacement,
            Metric::TrackingMaxJointError,
            Metric::MeasuredViolationsPosition,
            Metric::MeasuredViolationsVelocity,
        ]);
        v
    }

    /// Whether the metric exists only with the physics plant.
    pub fn needs_physics(&self) -> bool {
        matches!(
            self,
            Metric::RcmMeasuredMax
                | Metric::RcmMeasuredRms
                | Metric::TrocarMaxForce
                | Metric::TrocarMaxDisplacement
                | Metric::TrackingMaxJointError
                | Metric::MeasuredViolationsPosition
                | Metric::MeasuredViolationsVelocity
        )
    }

    /// The name as in summary.json (`scaling.min_scale.tip` for element 1 of the array).
    pub fn name(&self) -> String {
        match self {
            Metric::RcmModelMax => "rcm.model_max_m".into(),
            Metric::RcmModelRms => "rcm.model_rms_m".into(),
            Metric::TipDeviationMax => "tip.deviation_max_rad".into(),
            Metric::TipDeviationRms => "tip.deviation_rms_rad".into(),
            Metric::ViolationsPosition => "violations.position".into(),
            Metric::ViolationsVelocity => "violations.velocity".into(),
            Metric::ViolationsAcceleration => "violations.acceleration".into(),
            Metric::MinScale(t) => format!("scaling.min_scale.{}", TASK_NAMES[*t]),
            Metric::ScaledPeriods(t) => format!("scaling.scaled_periods.{}", TASK_NAMES[*t]),
            Metric::PeriodsWithSaturation => "saturation.periods_with_saturation".into(),
            Metric::AccelerationBeyondAmax => "acceleration_beyond_amax".into(),
            Metric::EstopEvents => "estop.events".into(),
            Metric::EstopPeriods => "estop.periods".into(),
            Metric::ScaleOscillations => "scale_oscillations".into(),
            Metric::RcmLostEvents => "rcm.lost_events".into(),
            Metric::RcmAfterSettlingMax => "rcm.after_settling_max_m".into(),
            Metric::InsertionMin => "insertion.min_m".into(),
            Metric::InsertionMax => "insertion.max_m".into(),
            Metric::InsertionPeriodsAtBound => "insertion.periods_at_bound".into(),
            Metric::TipOffDirectionPeriods => "tip.off_direction_periods".into(),
            Metric::TipMaxOffPath => "tip.max_off_path_m".into(),
            Metric::TipFrozenPeriods => "tip.frozen_periods".into(),
            Metric::EstopRcmMax => "estop.rcm_max_m".into(),
            Metric::RcmMeasuredMax => "rcm.measured_max_m".into(),
            Metric::RcmMeasuredRms => "rcm.measured_rms_m".into(),
            Metric::TrocarMaxForce => "trocar.max_force_n".into(),
            Metric::TrocarMaxDisplacement => "trocar.max_displacement_m".into(),
            Metric::TrackingMaxJointError => "tracking.max_joint_error_rad".into(),
            Metric::MeasuredViolationsPosition => "measured_violations.position".into(),
            Metric::MeasuredViolationsVelocity => "measured_violations.velocity".into(),
        }
    }

    pub fn parse(name: &str) -> Option<Metric> {
        Metric::all().into_iter().find(|m| m.name() == name)
    }
}

/// `metric ≤ max` and/or `metric ≥ min`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assertion {
    pub metric: Metric,
    pub max: Option<f64>,
    pub min: Option<f64>,
}

/// A metric's value and when it was reached: the time of the extreme, or of the first
/// offending period for counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    pub value: f64,
    pub at_s: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    pub name: String,
    /// `"<= 2e-5"`, `">= 0.5"` or both joined by `" and "`.
    pub bound: String,
    pub value: f64,
    /// When the value was reached (s), if it belongs to one period.
    pub at_s: Option<f64>,
    pub passed: bool,
    /// How far beyond the bound (0 when passed).
    pub excess: f64,
    /// Not judged: the metric is measured on the physics plant and this run used the ideal
    /// one (e.g. `--set plant="ideal"`).
    pub skipped: bool,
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
    fn every_metric_name_parses_back() {
        for m in Metric::all() {
            assert_eq!(Metric::parse(&m.name()), Some(m));
        }
        assert_eq!(Metric::parse("rcm.max"), None);
    }

    #[test]
    fn verdicts_measure_the_excess() {
        let a = Assertion {
            metric: Metric::RcmModelMax,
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
            metric: Metric::RcmMeasuredMax,
            max: Some(1e-3),
            min: None,
        };
        let v = measured.judge(r(f64::NAN), false);
        assert!(v.skipped && v.passed);
        assert!(!measured.judge(r(f64::NAN), true).passed);
    }
}
