//! Stopped processes: SIGINT, SIGTERM and SIGHUP during a run all flush the log at a row
//! boundary, write a summary that says the run did not complete, and exit with the
//! conventional code 128 + signal.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{root, scratch, send_signal, top_level_boxes, wait_for_growth};
use serde_json::Value;

/// `pivot <command> paper-velocity <extra>` for 600 simulated seconds on the ideal plant.
fn spawn_long(command: &str, extra: &[&str]) -> Child {
    let scene = root().join("scenes/paper-velocity.toml");
    Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args([command, scene.to_str().unwrap()])
        .args(extra)
        .args(["--set", "duration_s=600", "--set", "plant=\"ideal\""])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn stop_a_run_with(signal: &str, code: i32) {
    let dir = scratch(&format!("signal-{signal}"));
    let child = spawn_long("run", &["--out", dir.to_str().unwrap(), "-q"]);
    // Wait until the run is well under way: its log has grown past its buffer.
    let log = dir.join("log.csv");
    wait_for_growth(&log, 200_000, 60, "the run");
    send_signal(signal, &child);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{signal}: {err}");
    assert!(err.contains(&format!("SIG{signal}")), "{signal}: {err}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    assert_eq!(summary["stop_kind"], "interrupted");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.ends_with('\n'), "{signal}: the log ends mid-row");
    let mut lines = text.lines();
    let columns = lines.next().unwrap().split(',').count();
    let mut rows = 0;
    for line in lines {
        assert_eq!(line.split(',').count(), columns, "{signal}: a cut row");
        rows += 1;
    }
    assert_eq!(rows, summary["steps"].as_u64().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_flushes_and_exits_130() {
    stop_a_run_with("INT", 130);
}

#[test]
fn sigterm_flushes_and_exits_143() {
    stop_a_run_with("TERM", 143);
}

#[test]
fn sighup_flushes_and_exits_129() {
    stop_a_run_with("HUP", 129);
}

/// `check` stops on SIGTERM too, after its current period, with the same exit code.
#[test]
fn sigterm_stops_check_with_143() {
    let child = spawn_long("check", &[]);
    std::thread::sleep(Duration::from_millis(1500));
    send_signal("TERM", &child);
    let start = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(start.elapsed() < Duration::from_secs(10));
    assert_eq!(
        out.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A sweep stopped by SIGTERM: the value under way keeps its log and summary
/// (`completed: false`), the later values do not start, and `sweep.json` lists every
/// value, the ones that did not run marked `"not-run"`.
#[test]
fn sigterm_during_a_sweep_keeps_the_runs_so_far_and_indexes_every_value() {
    let dir = scratch("signal-sweep");
    let scene = root().join("scenes/fig13-rcm-gain.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args(["run", scene.to_str().unwrap(), "-q", "--out"])
        .arg(&dir)
        .args(["--set", "duration_s=600", "--set", "plant=\"ideal\""])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let first = dir.join("controller.rcm_kp=0.5");
    wait_for_growth(&first.join("log.csv"), 200_000, 60, "the sweep");
    send_signal("TERM", &child);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{err}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(first.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["completed"], false);
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    let entries = index.as_array().unwrap();
    let kinds: Vec<&str> = entries
        .iter()
        .map(|e| e["stop_kind"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(kinds, ["interrupted", "not-run", "not-run"], "{index}");
    assert!(!dir.join("controller.rcm_kp=1").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run rendering a video, stopped by SIGTERM while it renders: the MP4 is closed with
/// the frames so far (its index box `moov` written), the log is whole, exit 143.
#[cfg(feature = "render")]
#[test]
fn sigterm_while_rendering_closes_the_video() {
    let dir = scratch("signal-video");
    let video = dir.join("run.mp4");
    let child = spawn_long(
        "run",
        &[
            "--out",
            dir.join("out").to_str().unwrap(),
            "-q",
            "--video",
            video.to_str().unwrap(),
            "--fps",
            "10",
            "--size",
            "160x90",
        ],
    );
    // Wait until frames are being encoded (the MP4's data box grows).
    wait_for_growth(&video, 20_000, 120, "the video");
    send_signal("TERM", &child);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{err}");
    let bytes = std::fs::read(&video).unwrap();
    let kinds: Vec<String> = top_level_boxes(&bytes).into_iter().map(|b| b.0).collect();
    assert!(kinds.iter().any(|k| k == "moov"), "{kinds:?}");
    let log = std::fs::read_to_string(dir.join("out/log.csv")).unwrap();
    assert!(log.ends_with('\n'));
    let _ = std::fs::remove_dir_all(&dir);
}
