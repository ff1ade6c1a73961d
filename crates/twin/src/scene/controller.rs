//! The `[controller]` section's library configs: both levels' settings built from the
//! section, the running level's checked by the library's own rules
//! (`ControllerConfig::validate`, `AccelerationConfig::validate`), and a broken rule
//! located at the scene key that sets it.

use pivot_control::{AccelerationConfig, ConfigError, ControllerConfig, InsertionRange};
use pivot_sns::numbers::readable;
use pivot_sns::{AccelerationBoxKind, SolverConfig};
use pivot_tasks::RcmAccelerationGains;

use super::locate::Locator;
use super::policy_keys::{EstopKey, TipInfeasibleKey, VelocityFeedbackKey};
use super::schema::{AccelerationBox, ControllerSection, Level, RobotSection};
use super::SceneError;

/// The scene key of each library setting a rule names.
const SCENE_KEYS: &[(&str, &str)] = &[
    ("period_s", "controller.period_s"),
    ("rcm_kp", "controller.rcm_kp"),
    ("rcm_kv", "controller.rcm_kv"),
    ("rcm_error_filter_s", "controller.rcm_error_filter_s"),
    ("tip_gain", "controller.tip_gain"),
    ("tip_angular_weight_m", "controller.tip_angular_weight_m"),
    ("tip_stop_distance_m", "controller.tip_stop_distance_m"),
    ("tip_accel_gain", "controller.tip_accel_gain"),
    ("rcm.kp", "controller.rcm_accel_kp"),
    ("rcm.kd", "controller.rcm_accel_kd"),
    ("solver.damping_threshold", "controller.damping_threshold"),
    ("solver.damping_max", "controller.damping_max"),
    ("look_ahead", "controller.look_ahead"),
    (
        "null_space_damping_per_s",
        "controller.null_space_damping_per_s",
    ),
    ("insertion.max_m", "trocar.insertion_range_m"),
    (
        "insertion.deceleration_m_s2",
        "trocar.insertion_deceleration_m_s2",
    ),
];

/// A library rule broken, at the scene key that sets the value.
pub(super) fn located(e: &ConfigError, at: &Locator) -> SceneError {
    let key = SCENE_KEYS
        .iter()
        .find(|(setting, _)| *setting == e.setting)
        .map_or(e.setting, |(_, key)| key);
    at.error(key, e.message())
}

/// The acceleration level's tip gain K_a (1/s) when the scene does not set one: the
/// library's default, held to 0.5 / T so that any period the scene may set keeps the rule
/// K_a T ≤ 1. With the feedback on the command's own velocity the gap it closes is the
/// controller's own, so a fast gain costs no noise; scenes/README.md says what it does to
/// the path.
fn default_tip_accel_gain(period_s: f64) -> f64 {
    AccelerationConfig::default()
        .tip_accel_gain
        .min(0.5 / period_s)
}

/// The RCM error filter's time constant (s) when the scene does not set one: the
/// library's default.
fn default_rcm_error_filter_s() -> f64 {
    ControllerConfig::default().rcm_error_filter_s
}

/// The RCM error filter in force: the scene's, or the default shortened to 1/(4 K_p) so
/// that a gain the user set legally is never refused for a filter the user did not set
/// (with a note saying so).
fn rcm_error_filter_s(c: &ControllerSection, notes: &mut Vec<String>) -> f64 {
    if let Some(tau) = c.rcm_error_filter_s {
        return tau;
    }
    let overdamped = 0.25 / c.rcm_kp;
    let default_s = default_rcm_error_filter_s();
    if c.rcm_kp > 0.0 && overdamped < default_s {
        notes.push(format!(
            "controller.rcm_error_filter_s: the default {default_s} s is shortened \
             to 1/(4 rcm_kp) = {} s so that the filtered RCM loop stays overdamped at \
             rcm_kp = {} 1/s",
            readable(overdamped),
            readable(c.rcm_kp)
        ));
        overdamped
    } else {
        default_s
    }
}

/// The velocity level's config (the scene keeps it at both levels: its insertion range
/// and tip settings are read by the loop and the summary) and, at acceleration level, the
/// acceleration level's. Only the running level's settings are checked: the other level's
/// are not used.
pub(super) fn controller_configs(
    c: &ControllerSection,
    period: f64,
    r: &RobotSection,
    insertion: InsertionRange,
    at: &Locator,
    notes: &mut Vec<String>,
) -> Result<(ControllerConfig, Option<AccelerationConfig>), SceneError> {
    let velocity = c.level == Level::Velocity;
    let controller = ControllerConfig {
        period_s: period,
        rcm_kp: c.rcm_kp,
        rcm_kv: c.rcm_kv,
        rcm_error_filter_s: if velocity {
            rcm_error_filter_s(c, notes)
        } else {
            c.rcm_error_filter_s
                .unwrap_or_else(default_rcm_error_filter_s)
        },
        tip_gain: c.tip_gain,
        translation_only: c.translation_only,
        tip_angular_weight_m: c.tip_angular_weight_m,
        tip_stop_distance_m: c.tip_stop_distance_m,
        braking: c.braking,
        acceleration_window: c.acceleration_window,
        synchronized_stop: c.synchronized_stop,
        tip_infeasible: c.tip_infeasible.into(),
        null_space_damping_per_s: c.null_space_damping_per_s,
        solver: SolverConfig {
            damping_threshold: c.damping_threshold,
            damping_max: c.damping_max,
            exact_scale: c.exact_scale,
            ..SolverConfig::default()
        },
        insertion: Some(insertion),
        shaft_start: r.shaft_start.clone(),
        shaft_end: r.shaft_end.clone(),
        tip: r.tip.clone(),
    };
    let acceleration = (c.level == Level::Acceleration).then(|| AccelerationConfig {
        period_s: period,
        rcm: RcmAccelerationGains {
            kp: c.rcm_accel_kp,
            kd: c.rcm_accel_kd,
        },
        tip_gain: c.tip_gain,
        tip_accel_gain: c
            .tip_accel_gain
            .unwrap_or_else(|| default_tip_accel_gain(period)),
        translation_only: c.translation_only,
        tip_angular_weight_m: c.tip_angular_weight_m,
        tip_stop_distance_m: c.tip_stop_distance_m,
        look_ahead: c.look_ahead,
        estop: c.estop.into(),
        synchronized_stop: c.synchronized_stop,
        tip_infeasible: c.tip_infeasible.into(),
        velocity_feedback: c.velocity_feedback.into(),
        null_space_damping_per_s: c.null_space_damping_per_s,
        box_kind: match c.acceleration_box {
            AccelerationBox::Extended => AccelerationBoxKind::Extended,
            AccelerationBox::Original => AccelerationBoxKind::Original,
        },
        solver: controller.solver,
        insertion: Some(insertion),
        shaft_start: r.shaft_start.clone(),
        shaft_end: r.shaft_end.clone(),
        tip: r.tip.clone(),
    });
    let checked = match &acceleration {
        Some(a) => a.validate(),
        None => controller.validate(),
    };
    checked.map_err(|e| located(&e, at))?;
    Ok((controller, acceleration))
}

impl Default for ControllerSection {
    /// The library's defaults (`pivot_control`'s `Default` impls), under the scene's names.
    fn default() -> Self {
        let v = pivot_control::ControllerConfig::default();
        let a = pivot_control::AccelerationConfig::default();
        let watch = crate::rcm_watch::RcmWatch::default();
        Self {
            level: Level::Velocity,
            period_s: v.period_s,
            rcm_kp: v.rcm_kp,
            rcm_kv: v.rcm_kv,
            rcm_error_filter_s: None,
            tip_gain: v.tip_gain,
            translation_only: v.translation_only,
            tip_angular_weight_m: v.tip_angular_weight_m,
            tip_stop_distance_m: v.tip_stop_distance_m,
            braking: v.braking,
            acceleration_window: v.acceleration_window,
            damping_threshold: v.solver.damping_threshold,
            damping_max: v.solver.damping_max,
            exact_scale: v.solver.exact_scale,
            acceleration_box: AccelerationBox::Extended,
            rcm_accel_kp: a.rcm.kp,
            rcm_accel_kd: a.rcm.kd,
            tip_accel_gain: None,
            look_ahead: a.look_ahead,
            rcm_alarm_m: watch.alarm_m,
            rcm_settling_s: watch.settling_s,
            on_rcm_lost: crate::rcm_watch::OnRcmLost::default(),
            synchronized_stop: v.synchronized_stop,
            tip_infeasible: TipInfeasibleKey::default(),
            estop: EstopKey::default(),
            velocity_feedback: VelocityFeedbackKey::default(),
            null_space_damping_per_s: v.null_space_damping_per_s,
            allow_task_conflict: false,
        }
    }
}
