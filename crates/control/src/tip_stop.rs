//! Keeping the tip stoppable within a distance. A tip moving at |v| whose joints
//! can only decelerate at their acceleration limits needs a stopping distance, and when the
//! command turns or reverses, the tip drifts that far off its new direction whatever the
//! controller does in that period. Capping the distance slows the tip ahead of any turn,
//! so no turn costs more than the cap. Two parts: the synchronized stop's horizon is held to
//! the time in which the tip, at its present speed, covers twice the cap (the joints slow
//! down); and while that horizon cannot shrink so far this period (the slowest joint already
//! braking at its limit), the tip's command is held to the speed that stops within the cap
//! in the horizon it has.

use pivot_sns::synchronized;
use pivot_sns::{JointLimits, TaskReport, TaskStatus};

/// The longest synchronized stop (s) in which a tip at `tip_speed_m_s` stops within
/// `cap_m`: 2 cap / |v|. Infinite with the cap off (0) or the tip at rest.
pub(crate) fn stop_time_cap_s(tip_speed_m_s: f64, cap_m: f64) -> f64 {
    if cap_m > 0.0 && tip_speed_m_s > 0.0 {
        2.0 * cap_m / tip_speed_m_s
    } else {
        f64::INFINITY
    }
}

/// What the cap asks of one period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StopCap {
    /// The longest synchronized stop (s) the box may allow (infinite: no cap).
    pub horizon_cap_s: f64,
    /// The factor the tip's commanded twist is scaled by (1: unchanged).
    pub command_factor: f64,
}

impl StopCap {
    pub const NONE: StopCap = StopCap {
        horizon_cap_s: f64::INFINITY,
        command_factor: 1.0,
    };

    /// The cap `cap_m` (m; 0: none) for a period starting from the joint state (`q`,
    /// `dq_prev`) whose motion moves the tip at `tip_speed_m_s`, with the tip commanded at
    /// `commanded_m_s`.
    pub fn of_period(
        limits: &[JointLimits],
        q: &[f64],
        dq_prev: &[f64],
        period_s: f64,
        tip_speed_m_s: f64,
        commanded_m_s: f64,
        cap_m: f64,
    ) -> StopCap {
        if cap_m <= 0.0 {
            return StopCap::NONE;
        }
        let horizon_cap_s = stop_time_cap_s(tip_speed_m_s, cap_m);
        let horizon = synchronized::capped_horizon(limits, q, dq_prev, period_s, horizon_cap_s);
        // While the horizon lags the cap's time, the joints cannot slow enough this period:
        // the tip's command is held to the speed that stops within the cap in the horizon
        // it has. Otherwise the horizon alone keeps the distance.
        let speed_within_cap = 2.0 * cap_m / horizon;
        let command_factor = if horizon > horizon_cap_s && commanded_m_s > speed_within_cap {
            speed_within_cap / commanded_m_s
        } else {
            1.0
        };
        StopCap {
            horizon_cap_s,
            command_factor,
        }
    }
}

/// A tip report solved against the command scaled by `factor`, restated against the full
/// command: the scale is multiplied and a met task is scaled. The residual is unchanged:
/// |J q̇ − s·g·ẋ| is the same number either way.
pub(crate) fn restated(report: TaskReport, factor: f64) -> TaskReport {
    if factor >= 1.0 {
        return report;
    }
    let scale = report.scale * factor;
    let status = match report.status {
        TaskStatus::Met | TaskStatus::Scaled(_) => TaskStatus::Scaled(scale),
        other => other,
    };
    TaskReport {
        status,
        scale,
        ..report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed form: a tip at 0.05 m/s whose slowest joint needs 0.4 rad/s / 2 rad/s² =
    /// 0.2 s to stop travels 0.05 × 0.2 / 2 = 5 mm; the time in which it covers 1 mm at that
    /// speed, stopping uniformly, is 2 × 1 mm / 0.05 m/s = 40 ms.
    #[test]
    fn the_cap_time_against_the_closed_form() {
        let cap_s = stop_time_cap_s(0.05, 1e-3);
        assert!((cap_s - 0.04).abs() < 1e-15);
        assert!((0.05 * cap_s / 2.0 - 1e-3).abs() < 1e-15);
        assert_eq!(stop_time_cap_s(0.05, 0.0), f64::INFINITY);
        assert_eq!(stop_time_cap_s(0.0, 1e-3), f64::INFINITY);
    }

    #[test]
    fn a_capped_report_states_the_scale_of_the_full_command() {
        let met = TaskReport {
            status: TaskStatus::Met,
            scale: 1.0,
            residual: 1e-12,
            lp_solved: false,
            exact_fallback: false,
        };
        let r = restated(met, 0.8);
        assert_eq!(r.status, TaskStatus::Scaled(0.8));
        assert_eq!((r.scale, r.residual), (0.8, 1e-12));
        let scaled = TaskReport {
            status: TaskStatus::Scaled(0.5),
            scale: 0.5,
            ..met
        };
        assert_eq!(restated(scaled, 0.5).status, TaskStatus::Scaled(0.25));
        let dropped = TaskReport {
            status: TaskStatus::Infeasible,
            scale: 0.0,
            ..met
        };
        assert_eq!(restated(dropped, 0.5).status, TaskStatus::Infeasible);
        assert_eq!(restated(met, 1.0), met);
    }

    /// The command is held back only while the horizon cannot reach the cap's time: one
    /// joint (1 rad/s at 2 rad/s², τ = 0.5 s) moving the tip at 0.1 m/s needs 25 mm; the
    /// horizon can only come down to 0.5 − T, so the command is held to 2 cap / (0.5 − T).
    #[test]
    fn the_command_is_held_back_only_while_the_horizon_lags_the_cap() {
        let l = [JointLimits {
            position_min: -100.0,
            position_max: 100.0,
            velocity_max: 2.0,
            acceleration_max: 2.0,
        }];
        let t = 1e-3;
        let c = StopCap::of_period(&l, &[0.0], &[1.0], t, 0.1, 0.1, 1e-3);
        assert!((c.horizon_cap_s - 0.02).abs() < 1e-15);
        assert!((c.command_factor - 2e-3 / (0.5 - t) / 0.1).abs() < 1e-12);
        // Slow enough that the horizon reaches the cap's time: the command is untouched.
        let c = StopCap::of_period(&l, &[0.0], &[0.01], t, 0.001, 0.1, 1e-3);
        assert_eq!(c.command_factor, 1.0);
        assert_eq!(
            StopCap::of_period(&l, &[0.0], &[1.0], t, 0.1, 0.1, 0.0),
            StopCap::NONE
        );
    }
}
