//! Every bundled scene (and each variant a scene's sweep makes) runs headless, passes its
//! assertions and never commands a joint beyond a limit (checked here again from the
//! trace, independently of the summary); the Fig. 13 sweep lowers the RCM error as the
//! gain rises; the example scene in scenes/README.md loads and runs.

use std::path::{Path, PathBuf};

use pivot_twin::record::trace::Trace;
use pivot_twin::{run, RunOptions, RunResult, Scene};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn bundled() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(v.len() >= 3, "bundled scenes: {v:?}");
    v
}

/// The scene and, for a sweep, one scene per value.
fn variants(path: &Path) -> Vec<Scene> {
    let scene = Scene::load(path, &[]).unwrap();
    match &scene.file.sweep {
        None => vec![scene],
        Some(s) => s
            .values
            .iter()
            .map(|v| Scene::load(path, &[format!("{}={v}", s.key)]).unwrap())
            .collect(),
    }
}

/// Each variant of a bundled scene and its run, run once per test process for every test
/// that reads it.
fn runs_of(path: &Path) -> &'static [(Scene, RunResult)] {
    static RUNS: pivot_testkit::OncePerKey<PathBuf, Vec<(Scene, RunResult)>> =
        pivot_testkit::OncePerKey::new();
    RUNS.get_or_init(path.to_path_buf(), || {
        variants(path)
            .into_iter()
            .map(|scene| {
                let result = run(&scene, RunOptions::default()).unwrap();
                (scene, result)
            })
            .collect()
    })
}

/// No commanded position, velocity or acceleration beyond its limit, recomputed from the
/// trace with the scene's own limits.
fn assert_within_limits(scene: &Scene, trace: &Trace) {
    assert_eq!(trace.dq_cmd.len(), trace.len() * trace.joints);
    if let Some(crossing) = crate::common::first_crossing(scene, trace) {
        panic!("{crossing}");
    }
    for k in 0..trace.len() {
        // On the physics twin: the shaft within 1 mm of the cannula's real centre, every
        // joint's real speed within 5 % of its limit.
        if trace.measured() {
            let offset = trace.port[k].lateral_offset_m;
            assert!(
                offset < 1e-3,
                "{}: t = {}: offset {offset} m",
                scene.name,
                trace.t_s[k]
            );
            for (j, l) in scene.limits.iter().enumerate() {
                let dq = trace.at(&trace.dq_true, k, j);
                assert!(
                    dq.abs() <= 1.05 * l.velocity_max,
                    "{}: t = {}: joint {j} really at {dq} rad/s",
                    scene.name,
                    trace.t_s[k]
                );
            }
        }
    }
    assert!(
        scene.physics.is_none() || trace.measured(),
        "{}: physics plant without measurements",
        scene.name
    );
}

#[test]
fn every_bundled_scene_passes_and_stays_within_its_limits() {
    for path in bundled() {
        for (scene, result) in runs_of(&path) {
            let s = &result.summary;
            assert!(s.completed, "{}: {:?}", scene.name, s.stopped);
            assert_eq!(s.steps, scene.steps);
            for a in &s.assertions {
                assert!(a.passed, "{}: {a:?}", scene.name);
            }
            assert!(!s.assertions.is_empty(), "{} asserts nothing", scene.name);
            assert_eq!(
                (
                    s.violations.position,
                    s.violations.velocity,
                    s.violations.acceleration
                ),
                (0, 0, 0),
                "{}",
                scene.name
            );
            assert_within_limits(scene, &result.trace);
        }
    }
}

/// The paper's Fig. 13: a higher RCM gain gives a lower RCM error (RMS), run by run, in the
/// model and as measured on the twin.
#[test]
fn fig13_sweep_lowers_the_rcm_error_as_the_gain_rises() {
    let path = scenes_dir().join("fig13-rcm-gain.toml");
    let runs = runs_of(&path);
    assert!(runs.len() >= 3);
    let mut last: Option<(f64, (f64, f64))> = None;
    for (scene, result) in runs {
        let kp = scene.controller.rcm_kp;
        let rcm = &result.summary.rcm;
        // Both the controller's model error and the error measured on the twin.
        let rms = (rcm.model_rms_m, rcm.measured_rms_m.unwrap());
        if let Some((kp0, rms0)) = last {
            assert!(
                kp > kp0 && rms.0 < rms0.0 && rms.1 < rms0.1,
                "K_p {kp0} -> {kp}: RMS {rms0:?} -> {rms:?}"
            );
        }
        last = Some((kp, rms));
    }
}

/// The complete example in scenes/README.md is a valid scene that runs.
#[test]
fn the_documented_example_scene_loads_and_runs() {
    let doc = std::fs::read_to_string(scenes_dir().join("README.md")).unwrap();
    let start = doc.find("```toml\n").expect("a toml block") + "```toml\n".len();
    let end = start + doc[start..].find("```").unwrap();
    let urdf = scenes_dir().join("../assets/robots/gen3_7dof_instrument.urdf");
    let text = doc[start..end].replace(
        "\"../assets/robots/gen3_7dof_instrument.urdf\"",
        &format!("{:?}", urdf.display().to_string()),
    );
    let path = std::env::temp_dir().join(format!("pivot-doc-example-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let scene = Scene::load(&path, &["duration_s=1.5".to_string()]).unwrap();
    assert!(scene.physics.is_some());
    let result = run(&scene, RunOptions::default()).unwrap();
    assert!(result.summary.completed);
    let _ = std::fs::remove_file(&path);
}

/// A scene registers its port by depth or by position, never both; an override of one
/// replaces the file's other, and overriding both is refused at the pair.
#[test]
fn an_override_of_the_port_position_replaces_the_files_depth() {
    let path = scenes_dir().join("paper-velocity.toml");
    let by_depth = Scene::load(&path, &[]).unwrap();
    let p = by_depth.trocar.coords + nalgebra::Vector3::new(0.0, 1e-3, 0.0);
    let set = format!("trocar.position_m=[{:?}, {:?}, {:?}]", p.x, p.y, p.z);
    let moved = Scene::load(&path, std::slice::from_ref(&set)).unwrap();
    assert_eq!(moved.trocar.coords, p);
    let both = [set, "trocar.insertion_depth_m=0.1".to_string()];
    let err = Scene::load(&path, &both).unwrap_err().to_string();
    assert!(
        err.contains("exactly one of position_m or insertion_depth_m"),
        "{err}"
    );
}
