//! `pivot teleop` end to end (issue 17): datagrams from this test over loopback drive the
//! twin in real time; bad ones are dropped and counted; silence trips the watchdog and the
//! tip comes to rest; and `pivot run` of the recording gives the same log.csv.

use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::thread::sleep;
use std::time::{Duration, Instant};

use crate::common::{csv, pivot, scene, scratch};
use serde_json::Value;

fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn spawn_teleop(port: u16, dir: &std::path::Path, extra: &[&str]) -> std::process::Child {
    let listen = format!("127.0.0.1:{port}");
    let mut args = vec![
        "teleop".to_string(),
        scene("paper-velocity.toml"),
        "--listen".into(),
        listen,
        "--duration".into(),
        "1.2".into(),
        "--out".into(),
        dir.display().to_string(),
        "-q".into(),
    ];
    for s in ["plant=\"ideal\"", "outputs.plots=false"]
        .iter()
        .chain(extra)
    {
        args.push("--set".into());
        args.push(s.to_string());
    }
    Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn pivot teleop")
}

fn datagram(seq: u64, v: [f64; 3]) -> Vec<u8> {
    serde_json::json!({"seq": seq, "t": seq as f64 * 2e-3, "v": v, "w": [0.0, 0.0, 0.0], "clutch": true})
        .to_string()
        .into_bytes()
}

/// Sends good datagrams every 2 ms for `seconds`, with one of each bad kind every 50.
fn send_for(port: u16, seconds: f64) {
    send_with(port, seconds, 0.0, 0.0);
}

/// [`send_for`] losing a share `loss` of the good datagrams and sleeping up to `jitter_s`
/// more between them (seeded, so every run sends the same pattern).
fn send_with(port: u16, seconds: f64, loss: f64, jitter_s: f64) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = format!("127.0.0.1:{port}");
    let start = Instant::now();
    let mut seq = 0u64;
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut unit = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    while start.elapsed().as_secs_f64() < seconds {
        seq += 1;
        let v = if seq == 3 {
            [2.0, 0.0, 0.0]
        } else {
            [0.0, 0.01, 0.0]
        };
        if unit() >= loss {
            s.send_to(&datagram(seq, v), &to).unwrap();
        }
        if seq.is_multiple_of(50) {
            s.send_to(b"not json", &to).unwrap();
            s.send_to(&datagram(seq - 10, [0.0, 0.0, 0.0]), &to)
                .unwrap();
            s.send_to(&[b' '; 2000], &to).unwrap();
        }
        sleep(Duration::from_secs_f64(2e-3 + jitter_s * unit()));
    }
}

/// Waits `after_s`, streams for `seconds`, waits for the run to end, and returns its
/// teleop.json.
fn drive(
    child: std::process::Child,
    port: u16,
    after_s: f64,
    seconds: f64,
    dir: &std::path::Path,
) -> Value {
    sleep(Duration::from_secs_f64(after_s));
    send_for(port, seconds);
    summary_when_done(child, dir);
    serde_json::from_str(&std::fs::read_to_string(dir.join("teleop.json")).unwrap()).unwrap()
}

/// Waits for a live run to end and returns its summary.json. The scene's own assertions
/// expect its figure-eight: exit 1 is theirs.
fn summary_when_done(child: std::process::Child, dir: &std::path::Path) -> Value {
    let out = child.wait_with_output().unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_live_run_drops_bad_datagrams_stops_on_silence_and_replays_exactly() {
    let dir = scratch("teleop");
    let port = free_port();
    let child = spawn_teleop(port, &dir, &[]);
    let counts = drive(child, port, 0.25, 0.45, &dir);
    let n = |k: &str| counts[k].as_u64().unwrap();
    assert!(n("accepted") > 50, "{counts}");
    assert!(
        n("malformed") >= 2 && n("stale") >= 2 && n("oversized") >= 2,
        "{counts}"
    );
    assert_eq!(n("over_speed"), 1, "{counts}");
    assert!(
        n("watchdog_trips") >= 1 && n("watchdog_periods") > 100,
        "{counts}"
    );
    let (header, rows) = csv(&dir.join("log.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let vy = col("tip_cmd.vy");
    let commanded: Vec<f64> = rows.iter().map(|r| r[vy].parse().unwrap()).collect();
    assert!(
        commanded.iter().any(|&v| (v - 0.01).abs() < 1e-12),
        "the stream never drove the tip"
    );
    // Silence at the end: command zero, and the robot at rest.
    let tail = &rows[rows.len() - 50..];
    assert!(tail.iter().all(|r| r[vy].parse::<f64>().unwrap() == 0.0));
    let dq: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("dq_cmd."))
        .map(|(i, _)| i)
        .collect();
    let last = &rows[rows.len() - 1];
    let fastest = dq
        .iter()
        .map(|&i| last[i].parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(fastest < 1e-3, "still moving at {fastest} rad/s");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["violations"]["position"], 0);
    assert_eq!(summary["violations"]["acceleration"], 0);
    // The summary carries the same counts and the paced loop's timing.
    let t = &summary["teleop"];
    assert_eq!(t["accepted"], counts["accepted"]);
    assert_eq!(t["watchdog_events"], counts["watchdog_trips"]);
    for k in ["median", "p99", "max"] {
        assert!(t["period_jitter_us"][k].is_number(), "period_jitter_us.{k}");
    }
    assert!(t["overruns"].as_u64().unwrap() < 1200);
    // The session's replay page marks each watchdog hold.
    let page = crate::replay::page_data(&dir.join("replay.html"));
    let holds = page["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "watchdog hold")
        .count();
    assert_eq!(Some(holds as u64), counts["watchdog_trips"].as_u64());
    // The recording replays to the same log, period by period.
    let replay = dir.join("replay");
    let input = format!(
        "input={{ kind = \"csv\", file = {:?} }}",
        dir.join("input.csv").display().to_string()
    );
    let scene_path = scene("paper-velocity.toml");
    let out = pivot(&[
        "run",
        &scene_path,
        "--out",
        replay.to_str().unwrap(),
        "-q",
        "--set",
        "plant=\"ideal\"",
        "--set",
        "outputs.plots=false",
        "--set",
        "duration_s=1.2",
        "--set",
        &input,
    ]);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let live = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let again = std::fs::read_to_string(replay.join("log.csv")).unwrap();
    assert!(
        live == again,
        "the replay's log differs from the live run's"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--state-to`: every 10th period's state arrives as JSON, with the joints, scales and
/// statuses, and the watchdog flag turning on when the stream stops.
#[test]
fn the_state_goes_out_every_kth_period() {
    let dir = scratch("teleop-state");
    let viewer = UdpSocket::bind("127.0.0.1:0").unwrap();
    viewer
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let to = viewer.local_addr().unwrap().to_string();
    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let out = dir.display().to_string();
    let path = scene("paper-velocity.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args([
            "teleop",
            &path,
            "--listen",
            &listen,
            "--duration",
            "0.8",
            "--out",
            &out,
            "-q",
            "--state-to",
            &to,
            "--state-every",
            "10",
            "--set",
            "plant=\"ideal\"",
            "--set",
            "outputs.plots=false",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let reader = std::thread::spawn(move || {
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        // Until half a second of quiet after the last state (or 20 s in all, on a
        // machine too loaded to start the run).
        let (start, mut last) = (Instant::now(), Instant::now());
        while start.elapsed() < Duration::from_secs(20)
            && (got.is_empty() || last.elapsed() < Duration::from_millis(500))
        {
            if let Ok(n) = viewer.recv(&mut buf) {
                got.push(serde_json::from_slice::<Value>(&buf[..n]).expect("JSON state"));
                last = Instant::now();
            }
        }
        got
    });
    drive(child, port, 0.2, 0.3, &dir);
    let states = reader.join().unwrap();
    // 800 periods, every 10th: 80 (a datagram lost on loopback is not expected).
    assert!((70..=80).contains(&states.len()), "{} states", states.len());
    let first = &states[0];
    assert_eq!(first["q"].as_array().unwrap().len(), 9);
    assert!(first["scale"][1].is_number() && first["status"][0].is_string());
    assert!(first["rcm_error_m"].as_f64().unwrap() < 1e-3);
    let t: Vec<f64> = states.iter().map(|s| s["t"].as_f64().unwrap()).collect();
    assert!(
        t.windows(2).all(|w| (w[1] - w[0] - 0.01).abs() < 1e-9),
        "every 10 ms"
    );
    let watchdog: Vec<bool> = states
        .iter()
        .map(|s| s["watchdog"].as_bool().unwrap())
        .collect();
    assert!(
        watchdog.iter().any(|w| !w),
        "the stream never held the watchdog off"
    );
    assert!(*watchdog.last().unwrap(), "the watchdog holds at the end");
    let _ = std::fs::remove_dir_all(&dir);
}

/// 10 % of the datagrams lost and up to 5 ms of sender jitter: the stream still drives
/// the tip, and nothing unsafe happens (no commanded crossing, the RCM held).
#[test]
fn lossy_jittery_streams_stay_safe() {
    let dir = scratch("teleop-lossy");
    let port = free_port();
    let child = spawn_teleop(port, &dir, &[]);
    sleep(Duration::from_millis(250));
    send_with(port, 0.6, 0.1, 5e-3);
    let s = summary_when_done(child, &dir);
    assert!(
        s["teleop"]["accepted"].as_u64().unwrap() > 50,
        "{}",
        s["teleop"]
    );
    for k in ["position", "velocity", "acceleration"] {
        assert_eq!(s["violations"][k], 0, "{k}");
    }
    assert!(s["rcm"]["model_max_m"].as_f64().unwrap() < 1e-3);
    assert_eq!(s["rcm"]["lost"].as_array().unwrap().len(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A live session with `outputs.mcap`: the recording reads back equal to its log, its
/// log times simulated and its publish times the wall clock; the sender falling silent
/// trips the watchdog, an event on /pivot/events as often as the summary counts it.
#[test]
fn a_live_session_records_mcap_stamped_with_the_wall_clock() {
    let dir = scratch("teleop-mcap");
    let port = free_port();
    let child = spawn_teleop(port, &dir, &["outputs.mcap=true"]);
    sleep(Duration::from_millis(250));
    send_with(port, 0.6, 0.0, 0.0);
    let summary = summary_when_done(child, &dir);
    let wall = std::ffi::OsStr::new("--wall-clock");
    let report =
        crate::recording::check_mcap_with(&dir.join("run.mcap"), &dir.join("log.csv"), &[wall]);
    assert!(report.contains("\"periods\": 1200"), "{report}");
    let trips = summary["teleop"]["watchdog_events"].as_u64().unwrap();
    assert!(trips >= 1, "{}", summary["teleop"]);
    let line = report.lines().last().unwrap_or_default();
    let counts: Value = serde_json::from_str(line).unwrap();
    assert_eq!(counts["events"]["watchdog:start"], trips, "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn datagrams_from_other_addresses_are_ignored_and_counted() {
    let dir = scratch("teleop-foreign");
    let port = free_port();
    let child = spawn_teleop(
        port,
        &dir,
        &["duration_s=0.6", "teleop.allow_from=[\"10.1.2.3\"]"],
    );
    let counts = drive(child, port, 0.2, 0.2, &dir);
    assert_eq!(counts["accepted"], 0, "{counts}");
    assert!(counts["foreign"].as_u64().unwrap() > 20, "{counts}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_teleop_settings_are_refused_with_their_key() {
    for (set, key) in [
        ("teleop.timeout_ms=0", "teleop.timeout_ms"),
        (
            "teleop.allow_from=[\"localhost:1\"]",
            "teleop.allow_from[0]",
        ),
        ("teleop.max_datagram_bytes=10", "teleop.max_datagram_bytes"),
    ] {
        let out = pivot(&[
            "teleop",
            &scene("paper-velocity.toml"),
            "--listen",
            "127.0.0.1:0",
            "--set",
            set,
        ]);
        assert_eq!(out.status.code(), Some(2), "{set}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(key), "{set}");
    }
}

/// A view address that is taken (or not an address) is refused naming `--view`, before
/// the session starts.
#[test]
fn a_view_address_in_use_is_refused_by_name() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = taken.local_addr().unwrap().to_string();
    let out = pivot(&[
        "teleop",
        &scene("paper-velocity.toml"),
        "--listen",
        "127.0.0.1:0",
        "--duration",
        "0.5",
        "--view",
        &address,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!("--view {address}")), "{stderr}");
    let out = pivot(&[
        "teleop",
        &scene("paper-velocity.toml"),
        "--listen",
        "127.0.0.1:0",
        "--view",
        "nowhere",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--view"));
}

fn rust_sender() -> std::path::PathBuf {
    let sender = std::path::Path::new(env!("CARGO_BIN_EXE_pivot"))
        .parent()
        .unwrap()
        .join("examples/teleop-figure-eight");
    assert!(
        sender.exists(),
        "{} is missing: `cargo test --workspace` builds it (or `cargo build --example teleop-figure-eight`)",
        sender.display()
    );
    sender
}

/// The Rust sender names a bad option and exits 2, sending nothing.
#[test]
fn the_rust_sender_refuses_bad_options_by_name() {
    for (args, named) in [
        (&["--rate", "nope"][..], "--rate"),
        (&["--loss", "2"], "--loss"),
        (&["--axis", "x,x"], "--axis"),
        (&["--bogus", "1"], "--bogus"),
        (&["--seconds"], "needs a value"),
    ] {
        let r = Command::new(rust_sender()).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(named), "{args:?}: {err}");
    }
}

/// The bundled Rust sender drives a live run in either layout: its figure-eight at 1 kHz
/// reaches the twin (the packets counted, none malformed), the tip follows it, and nothing
/// unsafe happens.
#[test]
fn the_bundled_rust_sender_drives_a_live_run_in_json_and_binary() {
    let sender = rust_sender();
    for layout in [None, Some("--binary")] {
        let dir = scratch("teleop-rust-sender");
        let port = free_port();
        let child = spawn_teleop(port, &dir, &[]);
        sleep(Duration::from_millis(200));
        let to = format!("127.0.0.1:{port}");
        let mut args = vec![
            "--to",
            &to,
            "--seconds",
            "0.8",
            "--radius",
            "0.01",
            "--lap",
            "2",
        ];
        args.extend(layout);
        let sent = Command::new(&sender).args(&args).output().unwrap();
        assert!(
            sent.status.success(),
            "{}",
            String::from_utf8_lossy(&sent.stderr)
        );
        let s = summary_when_done(child, &dir);
        // About 800 sent at 1 kHz; a loaded machine delays some, none is malformed.
        let accepted = s["teleop"]["accepted"].as_u64().unwrap();
        assert!(accepted > 300, "{layout:?}: {}", s["teleop"]);
        assert_eq!(s["teleop"]["dropped"], 0, "{layout:?}: {}", s["teleop"]);
        assert!(
            s["tip"]["achieved_path_m"].as_f64().unwrap() > 1e-3,
            "{layout:?}: {}",
            s["tip"]
        );
        for k in ["position", "velocity", "acceleration"] {
            assert_eq!(s["violations"][k], 0, "{layout:?}: {k}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
