//! Regression tests for failures that randomized testing outside the repository found,
//! one per scene in `tests/regressions/` (each names the input it replays). Every check
//! reads the run's trace, not the summary's own counts.

use std::path::{Path, PathBuf};

use pivot_twin::run::rcm_watch::StopKind;
use pivot_twin::{run, RunOptions, RunResult, Scene};

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/regressions")
        .join(format!("{name}.toml"))
}

fn run_scene(name: &str, overrides: &[&str]) -> (Scene, RunResult) {
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(&scene_path(name), &sets).unwrap_or_else(|e| panic!("{name}: {e}"));
    let result = run(&scene, RunOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    (scene, result)
}

/// The twin's own trace check (no commanded position, speed or bounded acceleration
/// beyond its limit), shared with its scene tests.
#[path = "../../crates/twin/tests/common/mod.rs"]
mod trace_checks;

fn assert_no_crossing(scene: &Scene, r: &RunResult) {
    if let Some(crossing) = trace_checks::first_crossing(scene, &r.trace) {
        panic!("{crossing}");
    }
}

/// The run was not stopped for an RCM loss, and no period's model error is above the
/// alarm outside a reported loss.
fn assert_held_to_the_end(scene: &Scene, r: &RunResult) {
    assert_eq!(
        r.summary.stop_kind, None,
        "{}: stopped: {:?}",
        scene.name, r.summary.stopped
    );
    assert!(
        r.trace.len() == scene.steps,
        "{}: {} of {} periods",
        scene.name,
        r.trace.len(),
        scene.steps
    );
    assert_every_loss_reported(scene, r);
}

/// Every period whose model RCM error is above the alarm (once the start has had its
/// time to converge) is marked lost: the watch buys no availability with silence.
fn assert_every_loss_reported(scene: &Scene, r: &RunResult) {
    let w = &scene.rcm_watch;
    let tr = &r.trace;
    for k in 0..tr.len() {
        let e = tr.rcm_error_m[k];
        if tr.t_s[k] >= w.converged_by_s() && e > w.alarm_m {
            assert!(
                tr.rcm_lost[k],
                "{}: error {e} m at t = {} s not reported",
                scene.name, tr.t_s[k]
            );
        }
    }
}

/// The tip scaled down over six periods left the RCM task infeasible for one period with
/// 8 joints saturated, at 4e-8 m: the synchronized stop's bounds, held like limits, made
/// the RCM short, and the watch stopped the session. The RCM is now solved in the hard box
/// there and the tip gives way.
#[test]
fn false_stop_figure_eight_runs_to_the_end() {
    let (scene, r) = run_scene("false-stop-figure-eight", &[]);
    assert_no_crossing(&scene, &r);
    assert_held_to_the_end(&scene, &r);
    assert!(
        r.summary.rcm.model_max_m < 1e-6,
        "{}",
        r.summary.rcm.model_max_m
    );
}

/// Acceleration level: stopped at 1.900 s with the error at 2e-11 m. Its short periods
/// are now counted, their predicted error far below the alarm.
#[test]
fn false_stop_acceleration_csv_runs_to_the_end() {
    let (scene, r) = run_scene("false-stop-acceleration-csv", &[]);
    assert_no_crossing(&scene, &r);
    assert_held_to_the_end(&scene, &r);
    let rcm = &r.summary.rcm;
    assert!(
        rcm.short_worst_predicted_m < 0.5 * rcm.alarm_m,
        "{}",
        rcm.short_worst_predicted_m
    );
}

/// The 6-DoF rod at velocity level: stopped at 4.464 s with the error at 1e-9 m.
#[test]
fn false_stop_rod_csv_runs_to_the_end() {
    let (scene, r) = run_scene("false-stop-rod-csv", &[]);
    assert_no_crossing(&scene, &r);
    assert_held_to_the_end(&scene, &r);
}

/// The rod on the physics plant under a constant 100 m/s command: stopped at 1.817 s with
/// a 0.053 mm error.
#[test]
fn false_stop_fast_twist_runs_to_the_end() {
    let (scene, r) = run_scene("false-stop-fast-twist", &[]);
    assert_no_crossing(&scene, &r);
    assert_held_to_the_end(&scene, &r);
}

/// The shaft starts 2.9 mm from the registered point: stopped at t = 0 before the RCM
/// task could converge. It now gets the time its gain needs, and converges within it.
#[test]
fn start_off_port_converges_first() {
    let (scene, r) = run_scene("start-off-port", &[]);
    assert_no_crossing(&scene, &r);
    assert_held_to_the_end(&scene, &r);
    let w = &scene.rcm_watch;
    assert!(w.start.initial_error_m > 2.5e-3);
    // Closed form of the watch's time: settling, then 2 ln((e0 + alarm/2)/alarm)/K_p.
    let by = w.settling_s
        + 2.0 * ((w.start.initial_error_m + 0.5 * w.alarm_m) / w.alarm_m).ln()
            / scene.controller.rcm_kp;
    assert!((w.converged_by_s() - by).abs() < 1e-12);
    let tr = &r.trace;
    let under = (0..tr.len())
        .find(|&k| tr.rcm_error_m[k] < w.alarm_m)
        .unwrap();
    assert!(
        tr.t_s[under] < by,
        "under the alarm only at {} s",
        tr.t_s[under]
    );
}

/// The same start three times further off is refused at load, with the time it would
/// need.
#[test]
fn a_start_too_far_off_the_port_is_refused_at_load() {
    let loaded = Scene::load(
        &scene_path("start-off-port"),
        &["controller.rcm_alarm_m=2e-4".to_string()],
    );
    let Err(e) = loaded else {
        panic!("a start 14.7 alarms off the port was accepted");
    };
    let text = e.to_string();
    assert!(text.contains("robot.initial_q"), "{text}");
    assert!(text.contains("2.934 mm") && text.contains("t = "), "{text}");
}

/// Two joints braking at 0.35 and 0.53 rad/s², 0.66 mm inside the deep end: the depth
/// ran 12.5 mm past the range with the tip scaled to ~0 (the wristed tip stayed still
/// while the shaft slid in). The insertion rate is now held to an envelope the joints
/// can follow, as a level under the RCM.
#[test]
fn insertion_overshoot_stays_in_range_on_every_plant() {
    for (plant, tolerance_m) in [
        (&[][..], 1e-4),
        (&["physics.arm=\"joint-space\""][..], 1e-4),
        (&["plant=\"ideal\""][..], 1e-6),
    ] {
        let (scene, r) = run_scene("insertion-overshoot", plant);
        assert_no_crossing(&scene, &r);
        assert_held_to_the_end(&scene, &r);
        let range = scene.controller.insertion.unwrap();
        let tr = &r.trace;
        for k in 0..tr.len() {
            let d = tr.insertion_depth_m[k];
            assert!(
                d <= range.max_m + tolerance_m && d >= range.min_m - tolerance_m,
                "{plant:?}: depth {d} m at t = {} s, range [{}, {}]",
                tr.t_s[k],
                range.min_m,
                range.max_m
            );
        }
    }
}

/// A stop for a loss is still a stop: the same scene with the RCM gain too low to hold the
/// port ends in an RCM-loss stop that the trace shows above the alarm.
#[test]
fn a_real_loss_still_stops() {
    let (scene, r) = run_scene(
        "false-stop-fast-twist",
        &["controller.rcm_kp=0.01", "controller.rcm_alarm_m=2e-5"],
    );
    assert_eq!(r.summary.stop_kind, Some(StopKind::RcmLost));
    assert_every_loss_reported(&scene, &r);
    let first = r.summary.rcm.lost.first().expect("an event");
    assert!(first.max_m > 0.5 * scene.rcm_watch.alarm_m || first.end_s.is_none());
}

/// The tip's position (base frame, m) in every period: from the plant's joints where the
/// plant reports them, else from the command (the ideal plant follows it exactly).
fn tip_positions(scene: &Scene, r: &RunResult) -> Vec<nalgebra::Point3<f64>> {
    let tr = &r.trace;
    let n = tr.joints;
    let q = if tr.q_true.is_empty() {
        &tr.q_cmd
    } else {
        &tr.q_true
    };
    let mut data = scene.chain.new_data();
    (0..tr.len())
        .map(|k| {
            scene
                .chain
                .forward_kinematics(&q[k * n..(k + 1) * n], &mut data)
                .unwrap();
            let pose = data.link_pose(scene.chain.tip());
            nalgebra::Point3::from(pose.translation.vector)
        })
        .collect()
}

/// The first period from which the tip command is zero to the end.
fn still_from(r: &RunResult) -> usize {
    let tr = &r.trace;
    (0..tr.len())
        .rev()
        .find(|&k| tr.twist_cmd[k].norm() > 0.0)
        .map_or(0, |k| k + 1)
}

/// How long the tip may take to come to rest once the command is zero (s): the scene's
/// slowest joint braking from its top speed takes longer, but the tip here moves at a few
/// mm/s when the command ends.
const TIP_STOP_S: f64 = 0.5;

/// A 6-D tip task on the 9-DoF arm with five joints in narrow ranges: on the physics plant
/// the tip task fits at no scale in almost every period. The reproduction reports the tip
/// moving at 2–10 mm/s after the command goes to zero at t = 3.66 s; that is the
/// *commanded* tip twist (J q̇ command, `tip_ach`), which keeps correcting the RCM. Where
/// the tip really is, from the plant's joints: at rest within its stopping time on the
/// ideal plant and the joint-space arm, drifting under 0.2 mm to the end (0.04 and
/// 0.15 mm; 0.00 and 0.11 mm at 3e9691b, so this guards the figure rather than a fix). On
/// the physics plant the run's note names the pinned joints.
#[test]
fn drift_when_still_holds_the_tip_still() {
    for plant in [
        &["plant=\"ideal\""][..],
        &["physics.arm=\"joint-space\""][..],
    ] {
        let (scene, r) = run_scene("drift-when-still", plant);
        assert_no_crossing(&scene, &r);
        let tip = tip_positions(&scene, &r);
        let rest = still_from(&r) + (TIP_STOP_S / scene.controller.period_s) as usize;
        assert!(
            rest < tip.len(),
            "{plant:?}: the command never went to zero"
        );
        let drift = tip[rest..]
            .iter()
            .map(|p| (p - tip[rest]).norm())
            .fold(0.0, f64::max);
        assert!(drift < 0.2e-3, "{plant:?}: the tip drifted {drift} m");
        // On the physics plant the tip task fits at no scale in almost every period (on
        // the ideal plant only in the turns of the command).
        if scene.physics.is_some() {
            let note = r.summary.notes.join("\n");
            assert!(
                note.contains("joint_3 (") && note.contains("fit at no scale"),
                "{note}"
            );
            assert!(r.summary.tip.infeasible_share > 0.9);
        }
    }
}

/// The largest commanded joint speed (rad/s) `after_s` after the command goes still.
fn joint_speed_after_still(r: &RunResult, period_s: f64, after_s: f64) -> f64 {
    let tr = &r.trace;
    let k = still_from(r) + (after_s / period_s) as usize;
    assert!(k < tr.len(), "the run ends before {after_s} s of stillness");
    tr.dq_cmd[k * tr.joints..(k + 1) * tr.joints]
        .iter()
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// The same scene at acceleration level on the ideal plant: minimizing the acceleration
/// alone leaves the joints' speed in the tasks' null space as it was when the command
/// stopped, so without the null-space damping level the arm keeps moving at 0.035 rad/s
/// with the tip still until a position limit brakes it (1.5 s later). With the level (its
/// default rate, 20/s) the arm is at rest within the tip's stopping time.
#[test]
fn drift_when_still_at_acceleration_level_comes_to_rest() {
    let level = r#"controller.level="acceleration""#;
    let ideal = r#"plant="ideal""#;
    let (scene, damped) = run_scene("drift-when-still", &[ideal, level]);
    assert_no_crossing(&scene, &damped);
    let t = scene.controller.period_s;
    let still = joint_speed_after_still(&damped, t, TIP_STOP_S);
    assert!(still < 1e-3, "{still} rad/s after {TIP_STOP_S} s");
    let (_, undamped) = run_scene(
        "drift-when-still",
        &[ideal, level, "controller.null_space_damping_per_s=0"],
    );
    let moving = joint_speed_after_still(&undamped, t, 2.0 * TIP_STOP_S);
    assert!(moving > 1e-2, "undamped: {moving} rad/s");
}

/// The same scene on Rapier's multibody: the model RCM error does not converge (0.58 mm
/// rms) because one solver iteration leaves the joint motors lagging their commands
/// (0.47 mrad at most), and the RCM feedback chases that lag with most joints held at a
/// bound. With 16 iterations the lag and the error fall by an order of magnitude.
#[test]
fn drift_when_still_on_the_multibody_is_its_tracking_lag() {
    let (_, one) = run_scene("drift-when-still", &[]);
    let (_, many) = run_scene("drift-when-still", &["physics.solver_iterations=16"]);
    let (e1, e16) = (one.summary.rcm.model_rms_m, many.summary.rcm.model_rms_m);
    let (l1, l16) = (
        one.trace.tracking_error_rad.0,
        many.trace.tracking_error_rad.0,
    );
    assert!(e1 > 3e-4 && e16 < 0.2 * e1, "RCM rms {e1} m, {e16} m");
    assert!(l16 < 0.5 * l1, "tracking lag {l1} rad, {l16} rad");
}

/// Acceleration level on the multibody (a 4 mm/s helix, 4 ms period, 2 solver
/// iterations): the tip task reported `met` while the commanded tip velocity was 50–60°
/// off the command in every moving period, 33 mm of drift, because the twist gap was
/// closed on the measured joint velocity, which trails the command (the paper's form).
/// Closed on the command's own velocity (pivot's default now) it keeps the direction as
/// the ideal plant does.
#[test]
fn acceleration_helix_on_the_multibody_keeps_its_direction() {
    let (scene, r) = run_scene(
        "acceleration-helix-physics",
        &["controller.velocity_feedback=\"command\""],
    );
    assert_no_crossing(&scene, &r);
    let tip = &r.summary.tip;
    let share = tip.path.off_direction_periods as f64 / tip.path.moving_periods.max(1) as f64;
    assert!(
        share < 0.01 && tip.path.max_off_path_m < 1e-3,
        "{} of {} moving periods off direction, {} m",
        tip.path.off_direction_periods,
        tip.path.moving_periods,
        tip.path.max_off_path_m
    );
    let (_, paper) = run_scene(
        "acceleration-helix-physics",
        &["controller.velocity_feedback=\"measured\""],
    );
    let p = &paper.summary.tip.path;
    assert!(
        p.off_direction_periods as f64 > 0.9 * p.moving_periods as f64,
        "{} of {}",
        p.off_direction_periods,
        p.moving_periods
    );
}
