//! Every `[controller]` key a scene could set before the section was read into the
//! library's config still reads, with the value it is given, at the level it belongs to;
//! and the library's config is what a scene gets for each.

use std::path::Path;

use pivot_control::{ControllerConfig, EstopKind, Level, TipInfeasible, VelocityFeedback};
use pivot_sns::AccelerationBoxKind;
use pivot_twin::Scene;

fn load(sets: &[String]) -> Result<Scene, pivot_twin::SceneError> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    Scene::load(&path, sets)
}

/// (key, value as written, what the loaded scene must hold).
type Check = (&'static str, &'static str, fn(&Scene) -> bool);

#[test]
fn every_controller_key_of_the_scene_format_still_reads() {
    let velocity: &[Check] = &[
        ("period_s", "0.002", |s| s.controller.period_s == 0.002),
        ("rcm_kp", "7.5", |s| s.controller.rcm_kp == 7.5),
        ("rcm_kv", "0.25", |s| s.controller.rcm_kv == 0.25),
        ("rcm_error_filter_s", "0.004", |s| {
            s.controller.rcm_error_filter_s == Some(0.004)
        }),
        ("tip_gain", "0.5", |s| s.controller.tip_gain == 0.5),
        ("translation_only", "true", |s| {
            s.controller.translation_only
        }),
        ("tip_angular_weight_m", "0.02", |s| {
            s.controller.tip_angular_weight_m == 0.02
        }),
        ("tip_stop_distance_m", "0.003", |s| {
            s.controller.tip_stop_distance_m == 0.003
        }),
        ("braking", "false", |s| !s.controller.braking),
        ("acceleration_window", "false", |s| {
            !s.controller.acceleration_window
        }),
        ("damping_threshold", "0.002", |s| {
            s.controller.damping_threshold == 0.002
        }),
        ("damping_max", "0.03", |s| s.controller.damping_max == 0.03),
        ("exact_scale", "false", |s| !s.controller.exact_scale),
        ("synchronized_stop", "false", |s| {
            !s.controller.synchronized_stop
        }),
        ("tip_infeasible", "\"closest\"", |s| {
            s.controller.tip_infeasible == TipInfeasible::Closest
        }),
        ("null_space_damping_per_s", "5.0", |s| {
            s.controller.null_space_damping_per_s == 5.0
        }),
        ("rcm_alarm_m", "0.004", |s| s.rcm_watch.alarm_m == 0.004),
        ("rcm_settling_s", "0.7", |s| s.rcm_watch.settling_s == 0.7),
        ("on_rcm_lost", "\"warn\"", |s| {
            s.rcm_watch.on_lost == pivot_twin::run::rcm_watch::OnRcmLost::Warn
        }),
        ("allow_task_conflict", "true", |s| {
            s.file.controller.watch.allow_task_conflict
        }),
    ];
    let acceleration: &[Check] = &[
        ("level", "\"acceleration\"", |s| {
            s.controller.level == Level::Acceleration
        }),
        ("acceleration_box", "\"original\"", |s| {
            s.controller.acceleration_box == AccelerationBoxKind::Original
        }),
        ("rcm_accel_kp", "300.0", |s| {
            s.controller.rcm_accel_kp == 300.0
        }),
        ("rcm_accel_kd", "30.0", |s| {
            s.controller.rcm_accel_kd == 30.0
        }),
        ("tip_accel_gain", "40.0", |s| {
            s.controller.tip_accel_gain_in_force() == 40.0
        }),
        ("look_ahead", "5", |s| s.controller.look_ahead == 5),
        ("estop", "\"per-joint\"", |s| {
            s.controller.estop == EstopKind::PerJoint
        }),
        ("velocity_feedback", "\"measured\"", |s| {
            s.controller.velocity_feedback == VelocityFeedback::Measured
        }),
    ];
    for (checks, level) in [(velocity, "velocity"), (acceleration, "acceleration")] {
        for (key, value, holds) in checks {
            let sets = [
                format!("controller.level=\"{level}\""),
                format!("controller.{key}={value}"),
            ];
            let scene = load(&sets).unwrap_or_else(|e| panic!("controller.{key}: {e}"));
            assert!(holds(&scene), "controller.{key} = {value} not read");
        }
    }
}

/// A scene sets the library's config and nothing else: what it leaves unset is
/// `ControllerConfig::default()`'s, whatever it sets is the field of the same name.
#[test]
fn the_scene_config_is_the_librarys_with_the_scenes_frames_and_range() {
    let scene = load(&["controller={ rcm_kp = 12.0 }".to_string()]).unwrap();
    let expected = ControllerConfig {
        rcm_kp: 12.0,
        insertion: scene.controller.insertion,
        ..ControllerConfig::default()
    };
    assert_eq!(scene.controller, expected);
    assert!(
        scene.controller.insertion.is_some(),
        "the range of [trocar]"
    );
}

/// A value the section refuses is placed at its key, wherever the section's other keys
/// are; a broken library rule is named at the key of the field.
#[test]
fn a_refused_controller_value_is_named_at_its_key() {
    let err = load(&["controller.look_ahead=-1".to_string()]).unwrap_err();
    assert!(err.to_string().contains("controller.look_ahead"), "{err}");
    let err = load(&["controller.estop=\"sideways\"".to_string()]).unwrap_err();
    assert!(err.to_string().contains("controller.estop"), "{err}");
    let sets = [
        "controller.level=\"acceleration\"".to_string(),
        "controller.rcm_accel_kp=2e6".to_string(),
    ];
    let err = load(&sets).unwrap_err();
    assert!(err.to_string().contains("controller.rcm_accel_kp"), "{err}");
    assert!(err.to_string().contains("K·T²"), "{err}");
}
