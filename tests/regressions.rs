//! Regression tests for failures that randomized testing outside the repository found,
//! one per scene in `tests/regressions/` (each names the input it replays). Every check
//! reads the run's trace, not the summary's own counts.

use std::path::{Path, PathBuf};

use pivot_twin::rcm_watch::StopKind;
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

/// No commanded position or speed beyond its limit (and no acceleration, where the level
/// bounds it), recomputed from the trace.
fn assert_no_crossing(scene: &Scene, r: &RunResult) {
    const TOL: f64 = 1e-9;
    let tr = &r.trace;
    let bounded = scene.acceleration.is_some() || scene.controller.acceleration_window;
    for k in 0..tr.len() {
        for (j, l) in scene.limits.iter().enumerate() {
            let (q, dq) = (tr.at(&tr.q_cmd, k, j), tr.at(&tr.dq_cmd, k, j));
            let prev = if k == 0 {
                0.0
            } else {
                tr.at(&tr.dq_cmd, k - 1, j)
            };
            let at = format!("{}: t = {:.4} s, joint {j}", scene.name, tr.t_s[k]);
            assert!(q.is_finite() && dq.is_finite(), "{at}: non-finite command");
            assert!(
                q >= l.position_min - TOL && q <= l.position_max + TOL,
                "{at}: q {q}"
            );
            assert!(dq.abs() <= l.velocity_max + TOL, "{at}: dq {dq}");
            let ddq = (dq - prev) / scene.period_s;
            assert!(
                !bounded || ddq.abs() <= l.acceleration_max + TOL,
                "{at}: ddq {ddq}"
            );
        }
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
