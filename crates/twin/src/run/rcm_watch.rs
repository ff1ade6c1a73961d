//! Watching the port. The RCM is lost when the model RCM error is above the alarm, or
//! when a period leaves the RCM task short by enough that, staying as short while the arm
//! comes to rest, it would carry the error past the alarm (`RcmOutlook`). A short period
//! below that is counted and reported, never a stop. A start off the registered point
//! first gets the time its RCM gain needs to converge ([`Convergence`]). A loss is never
//! silent: the period is marked, the summary lists the episode, and the run reacts as the
//! scene says.

use pivot_sns::TaskStatus;

/// What the run does when the RCM is lost.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    serde::Deserialize,
    serde::Serialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum OnRcmLost {
    /// Bring the robot to rest (the tip command goes to zero, the RCM task stays first)
    /// and end the run once at rest.
    #[default]
    Stop,
    /// Mark and report the loss, carry on.
    Warn,
}

/// How the start's RCM error is allowed to close: the model error at the start and the
/// rate at which the RCM gain closes it.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Convergence {
    /// Model RCM error at the start pose (m).
    pub initial_error_m: f64,
    /// The rate (1/s) the RCM task closes an error at: K_p at velocity level, the slower
    /// root of s² + K_d s + K_p at acceleration level.
    pub rate_per_s: f64,
}

impl Convergence {
    /// The rate of a velocity-level RCM gain K_p (1/s): ė = −K_p e. The error filter only
    /// makes the loop faster while it stays overdamped (τ K ≤ 1/4).
    pub fn velocity(initial_error_m: f64, kp: f64) -> Self {
        Self {
            initial_error_m,
            rate_per_s: kp,
        }
    }

    /// The rate of an acceleration-level PD (ë = −K_p e − K_d ė): the slower root's
    /// magnitude when the loop is overdamped, else its decay rate K_d / 2.
    pub fn acceleration(initial_error_m: f64, kp: f64, kd: f64) -> Self {
        let disc = kd * kd - 4.0 * kp;
        let rate_per_s = if disc >= 0.0 {
            // Written so that a small K_p does not cancel: (K_d − √disc)/2 = 2K_p/(K_d + √disc).
            2.0 * kp / (kd + disc.sqrt())
        } else {
            kd / 2.0
        };
        Self {
            initial_error_m,
            rate_per_s,
        }
    }
}

/// The alarm's settings (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcmWatch {
    /// Model RCM error (m) above which the RCM counts as lost.
    pub alarm_m: f64,
    /// From the start of the run, this long (s) the error may stay where it started (see
    /// [`RcmWatch::threshold_m`]).
    pub settling_s: f64,
    pub on_lost: OnRcmLost,
    pub start: Convergence,
}

impl Default for RcmWatch {
    fn default() -> Self {
        Self {
            alarm_m: 1e-3,
            settling_s: 0.5,
            on_lost: OnRcmLost::Stop,
            start: Convergence::default(),
        }
    }
}

/// A commanded speed below this (rad/s or m/s, every joint) counts as at rest.
pub const REST_SPEED: f64 = 1e-4;

/// A start more than this many alarms off the registered point is refused at load: the
/// RCM task would drag the port that far through the body wall to converge.
pub const MAX_START_ALARMS: f64 = 10.0;

/// What the watch makes of one period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Held,
    /// The RCM task was short, but not by enough to reach the alarm within a stop.
    Short,
    Lost,
}

impl RcmWatch {
    /// The error (m) above which the RCM counts as lost at time `t_s`. Until the settling
    /// time: where the start was, plus half the alarm. Then an envelope closing at half
    /// the gain's rate, e(t) = (e₀ + alarm/2)·exp(−(rate/2)(t − settling)), never below
    /// the alarm. A start within half the alarm is held to the alarm from the first
    /// period on; a start that converges more slowly than half its gain's rate is a loss.
    pub fn threshold_m(&self, t_s: f64) -> f64 {
        let from = self.start.initial_error_m + 0.5 * self.alarm_m;
        let after = (t_s - self.settling_s).max(0.0);
        let envelope = from * (-0.5 * self.start.rate_per_s * after).exp();
        envelope.max(self.alarm_m)
    }

    /// When the threshold has come down to the alarm (s; 0 for a start within half the
    /// alarm).
    pub fn converged_by_s(&self) -> f64 {
        let from = self.start.initial_error_m + 0.5 * self.alarm_m;
        if from <= self.alarm_m {
            return 0.0;
        }
        self.settling_s + 2.0 * (from / self.alarm_m).ln() / self.start.rate_per_s
    }

    /// The verdict on the period starting at `t_s`: the RCM task's `status`, the model
    /// error at the period's start and the error `predicted_m` the task's shortfall could
    /// lead to before the arm is at rest (`RcmOutlook::predicted_error_m`).
    pub fn judge(&self, t_s: f64, status: TaskStatus, error_m: f64, predicted_m: f64) -> Verdict {
        let threshold = self.threshold_m(t_s);
        if error_m > threshold || (status != TaskStatus::Met && predicted_m > threshold) {
            Verdict::Lost
        } else if status != TaskStatus::Met {
            Verdict::Short
        } else {
            Verdict::Held
        }
    }
}

/// Why a run ended before its planned duration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopKind {
    /// Ctrl-C or a signal.
    Interrupted,
    /// The controller refused a period (an error other than a non-finite value).
    Controller,
    /// A non-finite value in a reading, a box, a target, a command or the plant's truth.
    NonFinite,
    /// The RCM was lost and the scene says `on_rcm_lost = "stop"`: brought to rest.
    RcmLost,
    /// An observer (the video recorder) failed.
    Observer,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_period_is_a_loss_only_when_its_prediction_passes_the_alarm() {
        let w = RcmWatch::default();
        let short = TaskStatus::Scaled(0.5);
        assert_eq!(w.judge(1.0, short, 4e-8, 1e-7), Verdict::Short);
        assert_eq!(
            w.judge(1.0, TaskStatus::Infeasible, 0.0, 0.9e-3),
            Verdict::Short
        );
        assert_eq!(
            w.judge(1.0, TaskStatus::Infeasible, 0.0, 1.1e-3),
            Verdict::Lost
        );
        assert_eq!(w.judge(1.0, TaskStatus::Met, 1.0001e-3, 0.0), Verdict::Lost);
        assert_eq!(w.judge(1.0, TaskStatus::Met, 0.9e-3, 5e-3), Verdict::Held);
    }

    /// A start within half the alarm is held to the alarm at once; the old rule's blind
    /// settling time is gone.
    #[test]
    fn a_start_at_the_port_is_watched_from_the_first_period() {
        let w = RcmWatch {
            start: Convergence::velocity(2e-4, 10.0),
            ..RcmWatch::default()
        };
        assert_eq!(w.threshold_m(0.0), 1e-3);
        assert_eq!(w.converged_by_s(), 0.0);
        assert_eq!(w.judge(0.1, TaskStatus::Met, 1.01e-3, 0.0), Verdict::Lost);
    }

    /// Closed form: from 2.9 mm at K_p = 20/s the envelope starts at 3.4 mm, holds it
    /// until 0.5 s, then reaches the 1 mm alarm after 2 ln(3.4)/20 s.
    #[test]
    fn a_start_off_the_port_gets_the_time_its_gain_needs() {
        let w = RcmWatch {
            start: Convergence::velocity(2.9e-3, 20.0),
            ..RcmWatch::default()
        };
        assert!((w.threshold_m(0.0) - 3.4e-3).abs() < 1e-15);
        assert!((w.threshold_m(0.5) - 3.4e-3).abs() < 1e-15);
        let by = 0.5 + 2.0 * 3.4f64.ln() / 20.0;
        assert!((w.converged_by_s() - by).abs() < 1e-12);
        assert!((w.threshold_m(by) - 1e-3).abs() < 1e-12);
        assert_eq!(w.threshold_m(by + 1.0), 1e-3);
        assert_eq!(
            w.judge(0.0, TaskStatus::Scaled(0.3), 2.9e-3, 2.95e-3),
            Verdict::Short
        );
        // Not converging: still at 2.9 mm half-way down the envelope.
        assert_eq!(
            w.judge(0.5 + by / 2.0, TaskStatus::Met, 2.9e-3, 0.0),
            Verdict::Lost
        );
    }

    /// The acceleration level's rate: roots of s² + 40 s + 400 (critically damped) are
    /// both −20; of s² + 50 s + 400, −10 and −40.
    #[test]
    fn the_acceleration_rate_is_the_slower_root() {
        assert!((Convergence::acceleration(0.0, 400.0, 40.0).rate_per_s - 20.0).abs() < 1e-12);
        assert!((Convergence::acceleration(0.0, 400.0, 50.0).rate_per_s - 10.0).abs() < 1e-12);
        assert!((Convergence::acceleration(0.0, 400.0, 10.0).rate_per_s - 5.0).abs() < 1e-12);
    }
}
