//! The rules a controller's settings must meet, written once. The controller refuses a
//! config that breaks one with a [`ConfigError`] naming the setting by its field
//! (`rcm_kp`, `damping_max`, `insertion.max_m`): in a scene's `[controller]` section the
//! same name is the key. Only the running level's settings are checked; the other
//! level's are not used.

use crate::{ControllerConfig, InsertionRange, Level};
use pivot_sns::numbers::readable;

/// The largest dimensionless gain (motion scaling, velocity feedback) a controller takes:
/// beyond it, one period's correction of any error a robot meets overflows.
pub const MAX_SCALE_GAIN: f64 = 1e3;
/// The most periods the acceleration level's look-ahead may simulate each period.
pub const MAX_LOOK_AHEAD: usize = 1_000;

/// What a setting must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// At most `max`, in the setting's unit; `unit` follows the number in the message.
    AtMost { max: f64, unit: &'static str },
    /// A feedback gain K whose correction in one period, K·T^power, must be ≤ 1: a
    /// larger correction than the error overshoots.
    PerPeriod { period_s: f64, power: i32 },
    /// The insertion range: finite, 0 ≤ min < max.
    InsertionRange { min_m: f64, max_m: f64 },
    /// A filter time constant τ on an error fed back at gain K: τ·K ≤ 1/4 keeps the
    /// filtered loop (τ s² + s + K) overdamped; a slower filter makes it ring.
    Overdamped { gain: f64 },
}

/// A setting that breaks its rule.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("{setting}: {}", self.message())]
pub struct ConfigError {
    /// The setting's field path in the config.
    pub setting: &'static str,
    pub value: f64,
    pub rule: Rule,
}

impl ConfigError {
    /// What is wrong, without the setting's name (the scene puts its key in front).
    pub fn message(&self) -> String {
        let v = readable(self.value);
        match self.rule {
            Rule::Positive => format!("{v} must be a positive number"),
            Rule::NonNegative => format!("{v} must be a finite number ≥ 0"),
            Rule::AtMost { max, unit } => {
                format!("{v}{unit} must be at most {}{unit}", readable(max))
            }
            Rule::PerPeriod { period_s, power } => {
                let product = self.value * period_s.powi(power);
                let name = if power == 1 { "K·T" } else { "K·T²" };
                format!(
                    "with a period of {} s, {name} = {} must be ≤ 1: a correction larger than the error in one period overshoots",
                    readable(period_s),
                    readable(product)
                )
            }
            Rule::Overdamped { gain } => format!(
                "with a gain of {} 1/s, τ·K = {} must be ≤ 0.25: a slower filter makes the correction ring",
                readable(gain),
                readable(self.value * gain)
            ),
            Rule::InsertionRange { min_m, max_m } => format!(
                "insertion range [{}, {}] m must be finite with 0 ≤ min < max",
                readable(min_m),
                readable(max_m)
            ),
        }
    }
}

fn check(setting: &'static str, value: f64, rule: Rule) -> Result<(), ConfigError> {
    let ok = match rule {
        Rule::Positive => value.is_finite() && value > 0.0,
        Rule::NonNegative => value.is_finite() && value >= 0.0,
        Rule::AtMost { max, .. } => value <= max,
        Rule::PerPeriod { period_s, power } => value * period_s.powi(power) <= 1.0,
        Rule::Overdamped { gain } => value * gain <= 0.25,
        Rule::InsertionRange { min_m, max_m } => {
            min_m.is_finite() && max_m.is_finite() && 0.0 <= min_m && min_m < max_m
        }
    };
    if ok {
        Ok(())
    } else {
        Err(ConfigError {
            setting,
            value,
            rule,
        })
    }
}

/// Each of `values` meets `rule`, in order (the first that breaks it is named).
fn each(values: &[(&'static str, f64)], rule: Rule) -> Result<(), ConfigError> {
    values.iter().try_for_each(|&(s, v)| check(s, v, rule))
}

fn gain_cap() -> Rule {
    Rule::AtMost {
        max: MAX_SCALE_GAIN,
        unit: "",
    }
}

/// The control period: finite and > 0 (checked on its own where the number of periods is
/// computed before any config exists).
pub fn check_period(period_s: f64) -> Result<(), ConfigError> {
    check("period_s", period_s, Rule::Positive)
}

impl InsertionRange {
    /// A finite range 0 ≤ min < max and a positive deceleration.
    pub fn check(&self) -> Result<(), ConfigError> {
        let range = Rule::InsertionRange {
            min_m: self.min_m,
            max_m: self.max_m,
        };
        check("insertion.max_m", self.max_m, range)?;
        check(
            "insertion.deceleration_m_s2",
            self.deceleration_m_s2,
            Rule::Positive,
        )
    }
}

/// The largest length the tip's angular rows are weighed by (m): beyond it the linear
/// rows no longer count in the closest command.
pub const MAX_ANGULAR_WEIGHT_M: f64 = 10.0;

fn check_tip_weight(weight_m: f64) -> Result<(), ConfigError> {
    check("tip_angular_weight_m", weight_m, Rule::Positive)?;
    check(
        "tip_angular_weight_m",
        weight_m,
        Rule::AtMost {
            max: MAX_ANGULAR_WEIGHT_M,
            unit: " m",
        },
    )
}

impl ControllerConfig {
    /// Every rule of the settings the running level uses.
    ///
    /// ```
    /// use pivot_control::ControllerConfig;
    /// let fast = ControllerConfig { rcm_kp: 2e3, ..ControllerConfig::default() };
    /// let e = fast.validate().unwrap_err();
    /// assert_eq!(e.setting, "rcm_kp"); // K_p T = 2 > 1 at 1 kHz
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_period(self.period_s)?;
        match self.level {
            Level::Velocity => self.velocity_rules()?,
            Level::Acceleration => self.acceleration_rules()?,
        }
        check_tip_weight(self.tip_angular_weight_m)?;
        self.insertion
            .as_ref()
            .map_or(Ok(()), InsertionRange::check)
    }

    fn solver_rules(&self) -> Result<(), ConfigError> {
        each(
            &[
                ("damping_threshold", self.damping_threshold),
                ("damping_max", self.damping_max),
            ],
            Rule::NonNegative,
        )
    }

    fn velocity_rules(&self) -> Result<(), ConfigError> {
        let t = self.period_s;
        let filter_s = self.rcm_error_filter_in_force_s();
        each(
            &[
                ("rcm_kp", self.rcm_kp),
                ("rcm_kv", self.rcm_kv),
                ("rcm_error_filter_s", filter_s),
                ("tip_gain", self.tip_gain),
                ("tip_stop_distance_m", self.tip_stop_distance_m),
                ("null_space_damping_per_s", self.null_space_damping_per_s),
            ],
            Rule::NonNegative,
        )?;
        self.solver_rules()?;
        let per_period = Rule::PerPeriod {
            period_s: t,
            power: 1,
        };
        check("rcm_kp", self.rcm_kp, per_period)?;
        each(
            &[("rcm_kv", self.rcm_kv), ("tip_gain", self.tip_gain)],
            gain_cap(),
        )?;
        let overdamped = Rule::Overdamped { gain: self.rcm_kp };
        check("rcm_error_filter_s", filter_s, overdamped)
    }

    fn acceleration_rules(&self) -> Result<(), ConfigError> {
        let t = self.period_s;
        let k_a = self.tip_accel_gain_in_force();
        each(
            &[
                ("rcm_accel_kp", self.rcm_accel_kp),
                ("rcm_accel_kd", self.rcm_accel_kd),
                ("tip_gain", self.tip_gain),
                ("tip_accel_gain", k_a),
                ("tip_stop_distance_m", self.tip_stop_distance_m),
                ("null_space_damping_per_s", self.null_space_damping_per_s),
            ],
            Rule::NonNegative,
        )?;
        self.solver_rules()?;
        let per_period = |power| Rule::PerPeriod { period_s: t, power };
        let damping = self.null_space_damping_per_s;
        check("null_space_damping_per_s", damping, per_period(1))?;
        check("rcm_accel_kd", self.rcm_accel_kd, per_period(1))?;
        check("tip_accel_gain", k_a, per_period(1))?;
        check("rcm_accel_kp", self.rcm_accel_kp, per_period(2))?;
        check("tip_gain", self.tip_gain, gain_cap())?;
        let most = Rule::AtMost {
            max: MAX_LOOK_AHEAD as f64,
            unit: " periods",
        };
        check("look_ahead", self.look_ahead as f64, most)
    }
}
