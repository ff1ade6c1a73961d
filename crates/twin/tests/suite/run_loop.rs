//! The loop itself: it allocates nothing per period (the count of allocations of a run does
//! not grow with its length), and a run cut short keeps a flushed log and says so.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use pivot_testkit::CountingAllocator;
use pivot_twin::{run, RunOptions, Scene};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn scene(seconds: f64) -> Scene {
    scene_with(seconds, &["plant=\"ideal\""])
}

/// paper-velocity for `seconds` with tight speed limits on two joints, so saturation and
/// scaling are among the periods, and `extra` settings.
fn scene_with(seconds: f64, extra: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    let mut overrides = vec![
        format!("duration_s={seconds}"),
        "limits.joints.joint_1.velocity=0.05".to_string(),
        "limits.joints.joint_7.velocity=0.05".to_string(),
    ];
    overrides.extend(extra.iter().map(|s| s.to_string()));
    Scene::load(&path, &overrides).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pivot-loop-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// On the ideal plant: Rapier's own step allocates (about 8 times per step, measured),
/// which is outside what this loop controls.
#[test]
fn periods_allocate_nothing_with_the_log_on() {
    allocations_do_not_grow_with_the_run("alloc", &["plant=\"ideal\""]);
}

/// Without Rapier's step (the joint-space arm with pivot's contact) the physics plant's
/// periods allocate nothing either: its contacts reuse their buffers. (With Rapier's
/// contact the same run allocates 8,914 and 24,931 times: tried.)
#[test]
fn physics_periods_with_pivots_contact_allocate_nothing() {
    allocations_do_not_grow_with_the_run(
        "alloc-contact",
        &[
            "plant=\"physics\"",
            "physics.arm=\"joint-space\"",
            "physics.contact=\"pivot\"",
        ],
    );
}

fn allocations_do_not_grow_with_the_run(name: &str, extra: &[&str]) {
    let dir = scratch(name);
    let mut counts = Vec::new();
    for seconds in [2.0, 6.0] {
        let s = scene_with(seconds, extra);
        let options = RunOptions {
            out_dir: Some(dir.clone()),
            log: true,
            plots: false,
            ..RunOptions::default()
        };
        let (result, allocations) = CountingAllocator::count(|| run(&s, options).unwrap());
        assert!(result.summary.saturation.periods_with_saturation > 0);
        assert!(result.summary.scaling.scaled_periods[1] > 0);
        // The summary's own vectors depend on which joints saturated: keep that equal.
        counts.push((
            allocations,
            result.summary.saturation.joints_saturated.clone(),
        ));
    }
    // Same set-up and wrap-up, three times the periods: no more allocations.
    assert_eq!(counts[0], counts[1], "allocations: {counts:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_cut_short_flushes_its_log_and_reports_it() {
    let dir = scratch("stop");
    let s = scene(2.0);
    let stop = AtomicBool::new(false);
    let mut calls = 0;
    let mut progress = |done: usize, _total: usize| {
        calls += 1;
        if done >= 500 {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let result = run(
        &s,
        RunOptions {
            out_dir: Some(dir.clone()),
            log: true,
            plots: false,
            stop: Some(&stop),
            progress: Some(&mut progress),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let summary = &result.summary;
    assert!(!summary.completed);
    assert!(summary.stopped.as_deref().unwrap().contains("interrupted"));
    assert!(
        summary.steps >= 500 && summary.steps < 2000,
        "{}",
        summary.steps
    );
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    assert_eq!(
        log.lines().count(),
        summary.steps + 1,
        "header + one row per period run"
    );
    assert!(log.ends_with('\n'));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["completed"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Watches a run and counts what it sees.
#[derive(Default)]
struct Counter {
    periods: usize,
    finished: bool,
}

impl pivot_twin::run::observe::Observer for Counter {
    fn period(&mut self, _: &pivot_twin::run::observe::PeriodState) -> Result<(), String> {
        self.periods += 1;
        Ok(())
    }
    fn finish(&mut self) -> Result<(), String> {
        self.finished = true;
        Ok(())
    }
}

/// Regression: the first observer call read the plant once more than the loop does, which
/// advanced a noisy encoder, so a recorded run was not the run without the recorder.
#[test]
fn watching_a_run_does_not_change_it() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/gen3-6dof-translation.toml");
    let sets = ["duration_s=0.3", "encoder.noise_rad=1e-5"].map(String::from);
    let s = Scene::load(&path, &sets).unwrap();
    let plain = run(&s, RunOptions::default()).unwrap();
    let mut counter = Counter::default();
    let watched = run(
        &s,
        RunOptions {
            observer: Some(&mut counter),
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert_eq!(plain.trace.q_cmd, watched.trace.q_cmd);
    assert_eq!(plain.trace.q_true, watched.trace.q_true);
    // Once at the start and once after every period.
    assert_eq!(counter.periods, s.steps + 1);
    assert!(counter.finished);
}

/// A live run of hours keeps a bounded number of rows (issue 17): with room for 100 rows,
/// 6,000 periods (a physics plant and a scene that saturates and scales) give the same
/// log.csv, byte for byte, and the same summary as a run that keeps every row, while the
/// trace holds at most 101 rows, evenly spaced from the start.
#[test]
fn a_bounded_trace_logs_and_summarizes_every_period() {
    use pivot_twin::record::trace::Retention;
    let base = scene(6.0);
    let s = Scene::load(
        &base.path,
        &["duration_s=6".into(), "outputs.timing=false".into()],
    )
    .unwrap();
    let mut outs = Vec::new();
    for (name, retention) in [
        ("every", Retention::Every),
        ("bounded", Retention::Bounded { rows: 100 }),
    ] {
        let dir = scratch(name);
        let options = RunOptions {
            out_dir: Some(dir.clone()),
            log: true,
            plots: true,
            retention,
            ..RunOptions::default()
        };
        let result = run(&s, options).unwrap();
        let log = std::fs::read(dir.join("log.csv")).unwrap();
        let mut summary = serde_json::to_value(&result.summary).unwrap();
        // Wall-clock figures differ between any two runs.
        for k in ["wall_s", "realtime_factor", "solver_us"] {
            summary.as_object_mut().unwrap().remove(k);
        }
        assert!(
            dir.join("fig3_rcm_deviation.png").exists(),
            "{name}: no figure"
        );
        outs.push((log, summary, result.trace));
        let _ = std::fs::remove_dir_all(&dir);
    }
    let (every, bounded) = (&outs[0], &outs[1]);
    assert!(every.2.len() == s.steps && every.2.stride() == 1);
    assert_eq!(every.0, bounded.0, "log.csv differs");
    assert_eq!(every.1, bounded.1, "summary differs");
    let trace = &bounded.2;
    assert!(
        trace.len() <= 101 && trace.len() > 50,
        "{} rows",
        trace.len()
    );
    assert!(trace.stride() >= s.steps / 101, "stride {}", trace.stride());
    assert!(trace.tally.periods == s.steps);
    let period = s.period_s();
    for (k, t) in trace.t_s.iter().enumerate() {
        let expected = (k * trace.stride()) as f64 * period;
        assert_eq!(*t, expected, "row {k}");
        // The kept row is the period's own.
        assert_eq!(
            trace.rcm_error_m[k],
            every.2.rcm_error_m[k * trace.stride()],
            "row {k}"
        );
    }
    assert_eq!(trace.q_true.len(), trace.len() * trace.joints);
}

/// A body-wall push acts from its start, for its duration, on the loop's clock: the cannula
/// is where the shaft keeps it before, is pushed away while it lasts, and springs back.
#[test]
fn a_body_wall_push_acts_in_its_window() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    let s = Scene::load(
        &path,
        &[
            "duration_s=0.6".into(),
            "input.ramp_s=0.1".into(),
            "trocar.body.push_n=[0.0, 4.0, 0.0]".into(),
            "trocar.body.push_start_s=0.2".into(),
            "trocar.body.push_duration_s=0.1".into(),
            "assert=[]".into(),
        ],
    )
    .unwrap();
    let out = run(&s, RunOptions::default()).unwrap();
    let shift = |t: f64| {
        let k = (t / s.period_s()).round() as usize;
        out.trace.port[k].trocar_displacement_m
    };
    let (before, during, after) = (shift(0.199), shift(0.299), shift(0.599));
    assert!(during > 10.0 * before.max(1e-6), "{before} → {during}");
    assert!(after < 0.5 * during, "{during} → {after}");
}

/// A scene that sets nothing in `[controller]` runs the library's defaults at either
/// level (`ControllerConfig::default()`, `ControllerConfig::acceleration()`): one set of
/// defaults, read by the scene format.
#[test]
fn an_empty_controller_section_gives_the_librarys_defaults() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    for (section, library) in [
        ("{}", pivot_control::ControllerConfig::default()),
        (
            r#"{ level = "acceleration" }"#,
            pivot_control::ControllerConfig::acceleration(),
        ),
    ] {
        let sets = [format!("controller={section}")];
        let scene = Scene::load(&path, &sets).unwrap();
        let expected = pivot_control::ControllerConfig {
            insertion: scene.controller.insertion,
            ..library
        };
        assert_eq!(scene.controller, expected, "{section}");
    }
}
