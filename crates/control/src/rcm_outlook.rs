//! What the RCM error may become while the arm stops, from what a period left undone: a
//! period whose RCM task is short is a loss only if, staying as short until the arm is
//! at rest, it would carry the error past the alarm.

use pivot_sns::synchronized;
use pivot_sns::JointLimits;

/// The RCM task's shortfall this period and the error it leads to within a stop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RcmOutlook {
    /// |J x − b − ẋ| for the command sent (m/s at velocity level, m/s² at acceleration
    /// level): how much faster than the task asks the lateral error can change.
    pub shortfall: f64,
    /// The time the command needs to come to rest with every joint braking together at
    /// its acceleration limit, plus one period (s).
    pub stop_time_s: f64,
    /// The model RCM error now plus what the shortfall adds over the stop time (m): at
    /// velocity level shortfall × time, at acceleration level shortfall × time² / 2.
    pub predicted_error_m: f64,
}

impl RcmOutlook {
    /// `acceleration`: the shortfall is an acceleration (m/s²), integrated twice.
    pub(crate) fn new(
        limits: &[JointLimits],
        dq_command: &[f64],
        period_s: f64,
        error_m: f64,
        shortfall: f64,
        acceleration: bool,
    ) -> Self {
        let stop_time_s = synchronized::stop_time(limits, dq_command) + period_s;
        let growth = if acceleration {
            0.5 * shortfall * stop_time_s * stop_time_s
        } else {
            shortfall * stop_time_s
        };
        Self {
            shortfall,
            stop_time_s,
            predicted_error_m: error_m + growth,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed forms: a joint at 0.4 rad/s braking at 2 rad/s² stops in 0.2 s; with the
    /// period, 0.201 s. A 1 mm/s shortfall adds 0.201 mm; a 1 mm/s² one adds
    /// 0.201²/2 mm.
    #[test]
    fn the_prediction_against_the_closed_form() {
        let l = JointLimits {
            position_min: -3.0,
            position_max: 3.0,
            velocity_max: 1.0,
            acceleration_max: 2.0,
        };
        let v = RcmOutlook::new(&[l, l], &[0.4, -0.1], 1e-3, 2e-4, 1e-3, false);
        assert!((v.stop_time_s - 0.201).abs() < 1e-15);
        assert!((v.predicted_error_m - (2e-4 + 0.201e-3)).abs() < 1e-15);
        let a = RcmOutlook::new(&[l, l], &[0.4, -0.1], 1e-3, 2e-4, 1e-3, true);
        assert!((a.predicted_error_m - (2e-4 + 0.5e-3 * 0.201 * 0.201)).abs() < 1e-15);
    }
}
