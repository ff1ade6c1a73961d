//! replay.html read back here, independently of the page's scripts (its JSON and base64
//! decoded by this file): the series are log.csv's numbers period by period, `pivot
//! replay` makes the same page from the log, a run cut by a signal still leaves one, and
//! `outputs.replay = false` leaves none.

use crate::common::{pivot, root, scratch, send_signal, wait_for_growth};
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Stdio};

/// The page's data (the JSON in its `pivot-data` script).
pub(crate) fn page_data(html: &Path) -> Value {
    let text = std::fs::read_to_string(html).unwrap();
    let start = text.find("id=\"pivot-data\">").expect("a data script") + 16;
    let end = start + text[start..].find("</script>").unwrap();
    serde_json::from_str(&text[start..end].replace("<\\/", "</")).unwrap()
}

/// Base64 (standard alphabet, padded) to bytes.
fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut out = Vec::new();
    for chunk in text.as_bytes().chunks(4) {
        let digits: Vec<u8> = chunk
            .iter()
            .filter(|&&c| c != b'=')
            .map(|&c| value(c))
            .collect();
        let n = digits.iter().fold(0u32, |acc, &d| acc << 6 | d as u32) << (6 * (4 - digits.len()));
        out.extend_from_slice(&n.to_be_bytes()[1..digits.len()]);
    }
    out
}

fn floats(array: &Value) -> Vec<f64> {
    let bytes = base64(array["b64"].as_str().unwrap());
    match array["type"].as_str().unwrap() {
        "f32" => bytes
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
            .collect(),
        "f64" => bytes
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect(),
        "u8" => bytes.iter().map(|&b| b as f64).collect(),
        other => panic!("type {other}"),
    }
}

/// log.csv as its header and rows of cells.
fn log(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    crate::common::csv(&dir.join("log.csv"))
}

fn run_scene(scene: &str, dir: &Path, extra: &[&str]) {
    let mut args = vec!["run", scene, "--out", dir.to_str().unwrap(), "-q"];
    args.extend_from_slice(extra);
    let out = pivot(&args);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every period's numbers in the page are log.csv's (as f32 where the page keeps f32).
#[test]
fn the_replays_series_are_the_logs_numbers() {
    let dir = scratch("replay-series");
    let scene = root().join("tests/regressions/insertion-overshoot.toml");
    run_scene(scene.to_str().unwrap(), &dir, &[]);
    let data = page_data(&dir.join("replay.html"));
    let (header, rows) = log(&dir);
    let s = &data["series"];
    assert_eq!(s["count"].as_u64().unwrap() as usize, rows.len());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let t = floats(&s["t_s"]);
    for (page, log_name) in [
        ("rcm_error_m", "rcm_error_m"),
        ("scale_rcm", "scale.rcm"),
        ("scale_tip", "scale.tip"),
        ("insertion_depth_m", "insertion_depth_m"),
        ("deviation_rad", "deviation_rad"),
    ] {
        let values = floats(&s[page]);
        for (k, row) in rows.iter().enumerate() {
            let want: f64 = row[col(log_name)].parse().unwrap();
            assert_eq!(values[k], want as f32 as f64, "{page} at row {k}");
            assert_eq!(t[k], row[0].parse::<f64>().unwrap());
        }
    }
    let flags = floats(&s["flags"]);
    let limited = col("insertion_limited");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(flags[k] as u8 & 8 != 0, row[limited] == "1", "row {k}");
    }
    // Every mark starts where the log's flag rises.
    let events = data["events"].as_array().unwrap();
    assert!(!events.is_empty());
    for e in events {
        let start = e["start_s"].as_f64().unwrap();
        let k = rows
            .iter()
            .position(|r| r[0].parse::<f64>().unwrap() == start)
            .unwrap();
        assert_eq!(rows[k][limited], "1");
        assert!(k == 0 || rows[k - 1][limited] == "0");
    }
    // Frames at 30 Hz: one per 1/30 s of the run.
    let frames = data["frames"]["count"].as_u64().unwrap() as f64;
    let duration = t[t.len() - 1];
    assert!(
        (frames - (duration * 30.0).ceil()).abs() <= 1.0,
        "{frames} frames for {duration} s"
    );
}

/// The page of a run on disk equals the one the run wrote: same series, events and robot
/// poses (the cannula aside: the log does not hold its pose).
#[test]
fn pivot_replay_writes_the_runs_page_from_its_log() {
    let dir = scratch("replay-from-log");
    let scene = root().join("tests/regressions/insertion-overshoot.toml");
    run_scene(scene.to_str().unwrap(), &dir, &[]);
    let again = dir.join("again.html");
    let out = pivot(&[
        "replay",
        dir.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (a, b) = (page_data(&dir.join("replay.html")), page_data(&again));
    assert_eq!(a["series"], b["series"]);
    assert_eq!(a["events"], b["events"]);
    assert_eq!(a["summary"], b["summary"]);
    let parts = a["scene"]["parts"].as_array().unwrap().len();
    let width = a["frames"]["width"].as_u64().unwrap() as usize;
    let (pa, pb) = (floats(&a["frames"]["poses"]), floats(&b["frames"]["poses"]));
    assert_eq!(pa.len(), pb.len());
    for (f, (ra, rb)) in pa.chunks(width).zip(pb.chunks(width)).enumerate() {
        assert_eq!(ra[..2 * parts * 12], rb[..2 * parts * 12], "frame {f}");
    }
    // Half a last line (a run killed outright) ends the page before it, with a warning.
    let text = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    std::fs::write(dir.join("log.csv"), &text[..text.len() - 40]).unwrap();
    let out = pivot(&[
        "replay",
        dir.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.contains("the page ends before it"),
        "{stderr}"
    );
    let cut = page_data(&again);
    let rows = text.lines().count() - 1;
    assert_eq!(cut["series"]["count"].as_u64(), Some(rows as u64 - 1));
    // A log that is not one is refused at its line, naming the file.
    std::fs::write(dir.join("log.csv"), "t_s,nothing\n0.1,2\n").unwrap();
    let out = pivot(&["replay", dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("log.csv:1") && stderr.contains("has no column"),
        "{stderr}"
    );
}

#[test]
fn outputs_replay_false_writes_no_page() {
    let dir = scratch("replay-off");
    let scene = root().join("scenes/gen3-6dof-translation.toml");
    // An earlier run's page does not stay to pass for this run's.
    std::fs::write(dir.join("replay.html"), "an earlier run's").unwrap();
    run_scene(
        scene.to_str().unwrap(),
        &dir,
        &["--set", "outputs.replay=false", "--set", "duration_s=0.5"],
    );
    assert!(dir.join("log.csv").exists());
    assert!(!dir.join("replay.html").exists());
}

/// SIGINT mid-run: the page is written with what ran, and says the run stopped early.
#[test]
fn a_run_cut_by_a_signal_still_writes_its_replay() {
    let dir = scratch("replay-sigint");
    let scene = root().join("scenes/paper-velocity.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "-q",
        ])
        .args(["--set", "duration_s=600", "--set", "plant=\"ideal\""])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_growth(&dir.join("log.csv"), 3_000_000, 60, "the log");
    send_signal("INT", &child);
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let data = page_data(&dir.join("replay.html"));
    let (_, rows) = log(&dir);
    let last_logged: f64 = rows.last().unwrap()[0].parse().unwrap();
    let t = floats(&data["series"]["t_s"]);
    let stride = data["series"]["stride"].as_u64().unwrap() as f64;
    let last_shown = t[t.len() - 1];
    assert!(
        last_logged - last_shown <= stride * 1e-3 + 1e-9 && last_shown <= last_logged,
        "page ends at {last_shown} s, log at {last_logged} s"
    );
    assert!(last_logged < 590.0, "the run was not cut: {last_logged} s");
    assert_eq!(data["summary"]["completed"], false);
}
