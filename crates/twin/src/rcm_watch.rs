//! Watching the port: the RCM is lost when its task cannot be met at full scale, or when
//! the model RCM error passes the alarm after the settling time. A loss is never silent:
//! the period is marked, the summary lists the episode, and the run reacts as the scene
//! says.

use pivot_sns::TaskStatus;

/// What the run does when the RCM is lost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnRcmLost {
    /// Bring the robot to rest (the tip command goes to zero, the RCM task stays first)
    /// and end the run once at rest.
    #[default]
    Stop,
    /// Mark and report the loss, carry on.
    Warn,
}

/// The alarm's settings (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcmWatch {
    /// Model RCM error (m) above which the RCM counts as lost.
    pub alarm_m: f64,
    /// From the start of the run, the error alarm is off for this long (s), while a
    /// start off the registered point settles. The task's status counts from the start.
    pub settling_s: f64,
    pub on_lost: OnRcmLost,
}

impl Default for RcmWatch {
    fn default() -> Self {
        Self {
            alarm_m: 1e-3,
            settling_s: 0.5,
            on_lost: OnRcmLost::Stop,
        }
    }
}

/// A commanded speed below this (rad/s or m/s, every joint) counts as at rest.
pub const REST_SPEED: f64 = 1e-4;

impl RcmWatch {
    /// Whether the RCM is lost in the period starting at `t_s`, given the RCM task's
    /// status and the model error at the period's start.
    pub fn lost(&self, t_s: f64, status: TaskStatus, error_m: f64) -> bool {
        status != TaskStatus::Met || (t_s >= self.settling_s && error_m > self.alarm_m)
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
    fn status_counts_at_once_and_error_after_settling() {
        let w = RcmWatch::default();
        assert!(w.lost(0.0, TaskStatus::Scaled(0.5), 0.0));
        assert!(w.lost(0.0, TaskStatus::Infeasible, 0.0));
        assert!(w.lost(0.0, TaskStatus::Conflict, 0.0));
        assert!(!w.lost(0.1, TaskStatus::Met, 5e-3));
        assert!(w.lost(0.5, TaskStatus::Met, 1.0001e-3));
        assert!(!w.lost(0.6, TaskStatus::Met, 1e-3));
    }
}
