//! `pivot run --video/--frames` end to end: a playable file and PNG frames for a short
//! run, flags refused with the key they set, and a machine without a graphics adapter
//! told so before anything is simulated. (The video's content is checked frame by frame
//! in crates/render/tests/suite/video.rs.)

use std::process::{Command, Output};

use crate::common::{pivot, root, scratch, top_level_boxes};

fn scene() -> String {
    root()
        .join("scenes/paper-velocity.toml")
        .display()
        .to_string()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_short_run_renders_to_mp4_and_png_frames() {
    let dir = scratch("short");
    let video = dir.join("videos/run.mp4");
    let frames = dir.join("frames");
    let (scene, out, v, f) = (
        scene(),
        dir.join("out").display().to_string(),
        video.display().to_string(),
        frames.display().to_string(),
    );
    let args = [
        "run",
        &scene,
        "--out",
        &out,
        "-q",
        "--set",
        "duration_s=1.0",
        "--set",
        "outputs.plots=false",
        "--set",
        "assert=[]",
        "--video",
        &v,
        "--frames",
        &f,
        "--fps",
        "20",
        "--size",
        "320x180",
    ];
    let run = pivot(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("20 frames 320x180 at 20 fps"), "{stdout}");
    // 1 s at 20 frames/s: frames at 0, 0.05, …, 0.95 s.
    let pngs = std::fs::read_dir(&frames).unwrap().count();
    assert_eq!(pngs, 20);
    let bytes = std::fs::read(&video).unwrap();
    let kinds: Vec<String> = top_level_boxes(&bytes).into_iter().map(|b| b.0).collect();
    assert_eq!(kinds.first().map(String::as_str), Some("ftyp"));
    assert!(kinds.iter().any(|k| k == "mdat") && kinds.iter().any(|k| k == "moov"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_video_flags_are_refused_with_the_key_they_set() {
    let scene = scene();
    for (flag, value, needles) in [
        ("--size", "1280x721", &["video.size[1]", "even"][..]),
        ("--size", "8x8", &["video.size[0]", "16"][..]),
        (
            "--fps",
            "5000",
            &["video.fps", "faster than the control loop"][..],
        ),
        ("--fps", "0", &["video.fps", "positive"][..]),
    ] {
        let out = pivot(&["run", &scene, "--video", "/nonexistent/x.mp4", flag, value]);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{flag} {value}: {}",
            stderr(&out)
        );
        for n in needles {
            assert!(stderr(&out).contains(n), "{flag} {value}: {}", stderr(&out));
        }
    }
    let out = pivot(&["run", &scene, "--size", "wide"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("expected WIDTHxHEIGHT"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn without_a_graphics_adapter_the_run_stops_before_simulating() {
    let dir = scratch("no-adapter");
    let out_dir = dir.join("out");
    let video = dir.join("run.mp4");
    let frames = dir.join("frames");
    // A backend this build does not have on Linux leaves no adapter to find.
    let out = Command::new(env!("CARGO_BIN_EXE_pivot"))
        .env("WGPU_BACKEND", "metal")
        .args([
            "run",
            &scene(),
            "-q",
            "--out",
            out_dir.to_str().unwrap(),
            "--video",
            video.to_str().unwrap(),
            "--frames",
            frames.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("no graphics adapter"), "{err}");
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
    for path in [&out_dir, &video, &frames] {
        assert!(
            !path.exists(),
            "nothing may be simulated or written: {}",
            path.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
