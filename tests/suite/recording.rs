//! MCAP recordings read back by independent readers (`tests/python/check_mcap.py`: the
//! `mcap` and `mcap-ros2-support` packages from PyPI; `check_rosbag.py`: `rosbags`; all
//! installed by README's test command): every message reads, every ROS 2 message decodes,
//! joint positions, velocities and RCM errors equal log.csv's to the last digit, the TF
//! tree reaches the tool tip at every period, the file opens as a ROS 2 bag; and a run
//! stopped by SIGTERM leaves a complete, readable file.

use crate::common::{pivot, root, scratch, send_signal, wait_for_growth};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Runs the independent reader; fails loudly when Python or its packages are missing.
fn check_mcap(mcap: &Path, log: &Path) -> String {
    check_mcap_with(mcap, log, &[])
}

pub(crate) fn check_mcap_with(mcap: &Path, log: &Path, extra: &[&OsStr]) -> String {
    python_check("check_mcap.py", mcap, log, extra)
}

/// `tests/python/<script> MCAP LOG EXTRA...`: its report, or a failure with its reasons.
fn python_check(script: &str, mcap: &Path, log: &Path, extra: &[&OsStr]) -> String {
    let out = Command::new("python3")
        .arg(root().join("tests/python").join(script))
        .arg(mcap)
        .arg(log)
        .args(extra)
        .output()
        .expect("python3 runs (pip install -r tests/python/requirements.txt)");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{script} refused {} (pip install -r tests/python/requirements.txt?): {}",
        mcap.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

/// `pivot run` of a bundled scene into `out_dir`, recorded to `mcap`, assertions off.
fn run_recorded(scene: &str, out_dir: &Path, mcap: &Path, set: &[&str]) {
    let scene_file = root().join(format!("scenes/{scene}.toml"));
    let mut args = vec![
        "run",
        scene_file.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ];
    args.extend(["--mcap", mcap.to_str().unwrap(), "-q", "--set", "assert=[]"]);
    for s in set {
        args.extend(["--set", s]);
    }
    let out = pivot(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn an_mcap_recording_reads_back_equal_to_its_log_on_both_plants_and_levels() {
    let dir = scratch("mcap");
    for (scene, plant, seconds) in [
        ("paper-velocity", "physics", "2"),
        ("paper-acceleration", "ideal", "1"),
    ] {
        let out_dir = dir.join(scene);
        let mcap = out_dir.join("run.mcap");
        let plant = format!("plant=\"{plant}\"");
        let duration = format!("duration_s={seconds}");
        run_recorded(scene, &out_dir, &mcap, &[&plant, &duration]);
        let log = out_dir.join("log.csv");
        let periods = (seconds.parse::<f64>().unwrap() * 1000.0) as usize;
        let periods = format!("\"periods\": {periods}");
        let report = check_mcap(&mcap, &log);
        assert!(report.contains(&periods), "{scene}: {report}");
        // paper-velocity's body wall is the default one (`[trocar.body]`'s defaults).
        let wall = ["--body-wall", "500,5,0.05,0.001"].map(OsStr::new);
        let law = if plant.contains("physics") {
            &wall[..]
        } else {
            &[]
        };
        let report = python_check("check_rosbag.py", &mcap, &log, law);
        assert!(report.contains(&periods), "{scene}: {report}");
        assert_eq!(
            report.contains("body_wall_departure"),
            !law.is_empty(),
            "{report}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A long recorded run (ten minutes on the ideal plant) in `dir`, once its recording is
/// under way (a few chunks written), and the recording's path.
fn recording_under_way(dir: &Path) -> (std::process::Child, PathBuf) {
    let mcap = dir.join("run.mcap");
    let scene = root().join("scenes/paper-velocity.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .args(["--mcap", mcap.to_str().unwrap(), "-q"])
        .args(["--set", "duration_s=600", "--set", "plant=\"ideal\""])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_growth(&mcap, 1_500_000, 60, "the recording");
    (child, mcap)
}

#[test]
fn a_run_stopped_by_sigterm_leaves_a_complete_recording() {
    let dir = scratch("mcap-sigterm");
    let (child, mcap) = recording_under_way(&dir);
    send_signal("TERM", &child);
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(128 + 15),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = check_mcap(&mcap, &dir.join("log.csv"));
    assert!(report.contains("/pivot/summary"), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run killed outright (SIGKILL: no handler, no close) leaves a file without its
/// footer, ending in the chunk being written; a streaming reader gets every complete
/// chunk before it, and their periods equal the log's.
#[test]
fn a_run_killed_mid_chunk_leaves_its_complete_chunks_readable() {
    let dir = scratch("mcap-sigkill");
    let (child, mcap) = recording_under_way(&dir);
    send_signal("KILL", &child);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), None, "killed by its signal");
    let report = check_mcap_with(&mcap, &dir.join("log.csv"), &[OsStr::new("--killed")]);
    // The script insists on a file that stops mid-record and on periods compared.
    assert!(report.contains("\"compared\": "), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `pivot export` of a run on disk gives the live recording's messages byte for byte,
/// /tf aside (the log holds no cannula pose); a directory without a log is refused.
#[test]
fn an_export_of_a_run_on_disk_equals_its_live_recording() {
    let dir = scratch("mcap-export");
    let live = dir.join("live.mcap");
    run_recorded("paper-velocity", &dir, &live, &["duration_s=1.5"]);
    let exported = dir.join("exported.mcap");
    let out = pivot(&[
        "export",
        dir.to_str().unwrap(),
        "--mcap",
        exported.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let same_as = [OsStr::new("--same-as"), live.as_os_str()];
    let report = check_mcap_with(&exported, &dir.join("log.csv"), &same_as);
    assert!(report.contains("\"periods\": 1500"), "{report}");
    let empty = scratch("mcap-export-empty");
    let out = pivot(&[
        "export",
        empty.to_str().unwrap(),
        "--mcap",
        exported.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("summary.json") && err.contains("--scene"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&empty);
}

/// `pivot campaign SPEC --case I --mcap FILE` records the case it reruns.
#[test]
fn a_campaign_case_rerun_is_recorded() {
    let dir = scratch("mcap-case");
    let spec = root().join("scenes/campaigns/paper-velocity-trocar.toml");
    let mcap = dir.join("case.mcap");
    let out = pivot(&[
        "campaign",
        spec.to_str().unwrap(),
        "--case",
        "3",
        "--out",
        dir.to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = check_mcap(&mcap, &dir.join("log.csv"));
    assert!(report.contains("\"periods\": 2000"), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `pivot check SCENE... --mcap DIR` records each scene's run as `DIR/<name>.mcap`, equal to
/// the log of the same scene run by `pivot run` (a run is deterministic).
#[test]
fn a_check_records_each_scene_run() {
    let dir = scratch("mcap-check");
    let run_dir = dir.join("run");
    let set = ["duration_s=1.2", "plant=\"ideal\""];
    run_recorded(
        "paper-acceleration",
        &run_dir,
        &run_dir.join("run.mcap"),
        &set,
    );
    let scene = root().join("scenes/paper-acceleration.toml");
    let recordings = dir.join("checked");
    let mut args = vec!["check", scene.to_str().unwrap(), "--set", "assert=[]"];
    args.extend(set.iter().flat_map(|s| ["--set", s]));
    args.extend(["--mcap", recordings.to_str().unwrap()]);
    let out = pivot(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let checked = recordings.join("paper-acceleration.mcap");
    let report = check_mcap(&checked, &run_dir.join("log.csv"));
    assert!(report.contains("\"periods\": 1200"), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}
