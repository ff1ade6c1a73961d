//! Reading a metric off a summary: what assertions judge.

use crate::assertions::{Metric, Reading};
use crate::summary::Summary;

impl Summary {
    /// A metric's value in this summary.
    pub fn reading(&self, metric: Metric) -> Reading {
        let count = |n: usize, first: Option<f64>| Reading {
            value: n as f64,
            at_s: first,
        };
        match metric {
            Metric::RcmModelMax => Reading {
                value: self.rcm.model_max_m,
                at_s: Some(self.rcm.model_max_at_s),
            },
            Metric::RcmModelRms => Reading {
                value: self.rcm.model_rms_m,
                at_s: None,
            },
            Metric::TipDeviationMax => Reading {
                value: self.tip.deviation_max_rad,
                at_s: Some(self.tip.deviation_max_at_s),
            },
            Metric::TipDeviationRms => Reading {
                value: self.tip.deviation_rms_rad,
                at_s: None,
            },
            Metric::ViolationsPosition => {
                count(self.violations.position, self.violations.first_s[0])
            }
            Metric::ViolationsVelocity => {
                count(self.violations.velocity, self.violations.first_s[1])
            }
            Metric::ViolationsAcceleration => {
                count(self.violations.acceleration, self.violations.first_s[2])
            }
            Metric::MinScale(t) => Reading {
                value: self.scaling.min_scale[t],
                at_s: Some(self.scaling.min_scale_at_s[t]),
            },
            Metric::ScaledPeriods(t) => count(self.scaling.scaled_periods[t], None),
            Metric::PeriodsWithSaturation => count(self.saturation.periods_with_saturation, None),
            Metric::AccelerationBeyondAmax => {
                count(self.acceleration_beyond_amax, self.violations.first_s[2])
            }
            Metric::EstopEvents => count(
                self.estop.events.len(),
                self.estop.events.first().map(|e| e.start_s),
            ),
            Metric::EstopPeriods => count(self.estop.periods, None),
            Metric::RcmLostEvents => count(
                self.rcm.lost.len(),
                self.rcm.lost.first().map(|e| e.start_s),
            ),
            Metric::RcmAfterSettlingMax => Reading {
                value: self.rcm.after_settling_max_m,
                at_s: None,
            },
            Metric::InsertionMin => Reading {
                value: self.insertion.min_m,
                at_s: None,
            },
            Metric::InsertionMax => Reading {
                value: self.insertion.max_m,
                at_s: None,
            },
            Metric::InsertionPeriodsAtBound => count(self.insertion.periods_at_bound, None),
            Metric::TipOffDirectionPeriods => count(self.tip.path.off_direction_periods, None),
            Metric::TipMaxOffPath => Reading {
                value: self.tip.path.max_off_path_m,
                at_s: self.tip.path.max_off_path_at_s,
            },
            Metric::TipFrozenPeriods => count(self.tip.path.frozen_periods, None),
            Metric::EstopRcmMax => Reading {
                value: self.estop.rcm_max_m,
                at_s: None,
            },
            Metric::ScaleOscillations => count(self.scale_oscillations, None),
            // NaN (never passes) when the plant measured nothing; scenes are checked for this.
            Metric::RcmMeasuredMax => Reading {
                value: self.rcm.measured_max_m.unwrap_or(f64::NAN),
                at_s: self.rcm.measured_max_at_s,
            },
            Metric::RcmMeasuredRms => Reading {
                value: self.rcm.measured_rms_m.unwrap_or(f64::NAN),
                at_s: None,
            },
            Metric::TrocarMaxForce => Reading {
                value: self.trocar.as_ref().map_or(f64::NAN, |t| t.max_force_n),
                at_s: self.trocar.as_ref().map(|t| t.max_force_at_s),
            },
            Metric::TrocarMaxDisplacement => Reading {
                value: self
                    .trocar
                    .as_ref()
                    .map_or(f64::NAN, |t| t.max_displacement_m),
                at_s: self.trocar.as_ref().map(|t| t.max_displacement_at_s),
            },
            Metric::TrackingMaxJointError => Reading {
                value: self
                    .tracking
                    .as_ref()
                    .map_or(f64::NAN, |t| t.max_joint_error_rad),
                at_s: self.tracking.as_ref().map(|t| t.max_joint_error_at_s),
            },
            Metric::MeasuredViolationsPosition => match &self.measured_violations {
                Some(m) => count(m.position, m.first_s[0]),
                None => Reading {
                    value: f64::NAN,
                    at_s: None,
                },
            },
            Metric::MeasuredViolationsVelocity => match &self.measured_violations {
                Some(m) => count(m.velocity, m.first_s[1]),
                None => Reading {
                    value: f64::NAN,
                    at_s: None,
                },
            },
        }
    }
}
