//! `pivot run` and `pivot check` end to end: the files a run leaves, their agreement with
//! each other, determinism, exit codes, and bad scenes refused with file, line and key.

use crate::common::{csv, pivot, read_summary, root, run_quietly, scene, scratch, stderr};
use serde_json::Value;

/// The paper-velocity scene with its URDF made absolute, so it can live anywhere.
fn paper_scene_text() -> String {
    let text = std::fs::read_to_string(scene("paper-velocity.toml")).unwrap();
    let urdf = root().join("assets/robots/gen3_7dof_instrument.urdf");
    text.replace(
        "\"../assets/robots/gen3_7dof_instrument.urdf\"",
        &format!("{:?}", urdf.display().to_string()),
    )
}

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).expect(needle) + 1
}

#[test]
fn run_writes_log_summary_and_figures_that_agree() {
    let dir = scratch("run");
    let out_dir = dir.join("out");
    // Its assertions (no limit crossed) hold for a shortened run too.
    let out = pivot(&[
        "run",
        &scene("gen3-6dof-translation.toml"),
        "--out",
        out_dir.to_str().unwrap(),
        "--set",
        "duration_s=1.5",
        "-q",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("limit violations pos/vel/acc"), "{table}");
    for f in [
        "log.csv",
        "summary.json",
        "fig3_rcm_deviation.png",
        "fig3_rcm_deviation.svg",
        "fig4_scales_speed.png",
        "fig4_scales_speed.svg",
        "fig5_joints.png",
        "fig5_joints.svg",
    ] {
        let meta = std::fs::metadata(out_dir.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(meta.len() > 1000, "{f} is nearly empty");
    }
    let png = std::fs::read(out_dir.join("fig5_joints.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    let summary = read_summary(&out_dir);
    assert_eq!(summary["scene"], "gen3-6dof-translation");
    assert_eq!(summary["completed"], true);
    assert_eq!(summary["steps"], 1500);
    for key in [
        "duration_s",
        "wall_s",
        "realtime_factor",
        "violations",
        "rcm",
        "tip",
        "scaling",
        "saturation",
        "solver_us",
        "assertions",
    ] {
        assert!(!summary[key].is_null(), "summary lacks {key}");
    }

    // The summary's numbers, recomputed from the log.
    let (header, rows) = csv(&out_dir.join("log.csv"));
    assert_eq!(rows.len(), 1500);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let num = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap();
    let rcm = col("rcm_error_m");
    let max = rows.iter().map(|r| num(r, rcm)).fold(0.0, f64::max);
    assert_eq!(summary["rcm"]["model_max_m"].as_f64().unwrap(), max);
    let rms = (rows.iter().map(|r| num(r, rcm).powi(2)).sum::<f64>() / 1500.0).sqrt();
    let logged = summary["rcm"]["model_rms_m"].as_f64().unwrap();
    assert!(
        (logged - rms).abs() <= 1e-12 * rms.max(1e-12),
        "{logged} vs {rms}"
    );
    let sat = col("saturated");
    let saturated = rows.iter().filter(|r| !r[sat].is_empty()).count();
    assert_eq!(
        summary["saturation"]["periods_with_saturation"]
            .as_u64()
            .unwrap(),
        saturated as u64
    );
    let scale = col("scale.tip");
    let min_scale = rows.iter().map(|r| num(r, scale)).fold(1.0, f64::min);
    assert_eq!(
        summary["scaling"]["min_scale"][1].as_f64().unwrap(),
        min_scale
    );
    // The box logged each period holds the command.
    let joints = summary["joints"].as_array().unwrap();
    for r in &rows {
        for j in joints {
            let j = j.as_str().unwrap();
            let dq = num(r, col(&format!("dq_cmd.{j}")));
            let lo = num(r, col(&format!("dq_lo.{j}")));
            let hi = num(r, col(&format!("dq_hi.{j}")));
            assert!(
                dq >= lo - 1e-12 && dq <= hi + 1e-12,
                "{j}: {dq} outside [{lo}, {hi}]"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_same_scene_gives_the_same_log() {
    let dir = scratch("determinism");
    let mut logs = Vec::new();
    for k in 0..2 {
        let out_dir = dir.join(format!("run{k}"));
        let out = run_quietly("gen3-6dof-translation.toml", &out_dir, &["duration_s=2"]);
        assert!(out.status.success(), "{}", stderr(&out));
        let log = std::fs::read(out_dir.join("log.csv")).unwrap();
        assert!(!out_dir.join("fig3_rcm_deviation.png").exists());
        // Wall-clock times are in timing.csv, on request only.
        assert!(!out_dir.join("timing.csv").exists());
        logs.push(log);
    }
    assert_eq!(String::from_utf8_lossy(&logs[0]).lines().count(), 2001);
    // Byte for byte.
    assert!(logs[0] == logs[1], "two runs of one scene differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_passes_the_bundled_scenes_and_fails_a_broken_bound() {
    // Shortened runs of scenes whose assertions hold for any duration; the sweep runs
    // once per value.
    let out = pivot(&[
        "check",
        &scene("gen3-6dof-translation.toml"),
        &scene("fig13-rcm-gain.toml"),
        "--set",
        "duration_s=1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("PASS").count(), 4, "{text}");

    // An impossible bound fails with the metric, its value, when and by how much.
    let out = pivot(&[
        "check",
        &scene("gen3-6dof-translation.toml"),
        "--set",
        "duration_s=1",
        "--set",
        "assert[0].metric=\"rcm.model_max_m\"",
        "--set",
        "assert[0].max=1e-12",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("FAIL gen3-6dof-translation"), "{text}");
    assert!(
        text.contains("rcm.model_max_m = ") && text.contains("at t = ") && text.contains("off by"),
        "{text}"
    );
}

/// Each bad scene is refused with exit code 2, a message naming the file, the line and the
/// key, and no output directory.
#[test]
fn bad_scenes_are_refused_with_file_line_and_key() {
    let dir = scratch("bad");
    let good = paper_scene_text();
    let csv_path = dir.join("twists.csv");
    std::fs::write(
        &csv_path,
        "t_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,0\n0.5,0.01,NaN,0,0,0,0\n",
    )
    .unwrap();
    let input_csv = format!(
        "[input]\nkind = \"csv\"\nfile = {:?}\n",
        csv_path.display().to_string()
    );
    let with_csv = {
        let start = good.find("[input]").unwrap();
        let end = good[start..].find("\n\n").map_or(good.len(), |e| start + e);
        format!("{}{}{}", &good[..start], input_csv, &good[end..])
    };
    struct Case {
        name: &'static str,
        text: String,
        /// Text on the offending line.
        line_of: &'static str,
        needles: Vec<String>,
    }
    let cases = vec![
        Case {
            name: "syntax",
            text: good.replacen("duration_s = ", "duration_s = = ", 1),
            line_of: "duration_s = = ",
            needles: vec![],
        },
        Case {
            name: "unknown-key",
            text: good.replacen("rcm_kp = ", "rcm_kpp = ", 1),
            line_of: "rcm_kpp",
            needles: vec!["controller.rcm_kpp".into(), "unknown field".into()],
        },
        Case {
            name: "wrong-type",
            text: good.replacen("period_s = 0.001", "period_s = \"fast\"", 1),
            line_of: "\"fast\"",
            needles: vec!["controller.period_s".into()],
        },
        Case {
            name: "missing-urdf",
            text: good.replacen("gen3_7dof_instrument.urdf", "no_such_robot.urdf", 1),
            line_of: "no_such_robot.urdf",
            needles: vec!["robot.urdf".into(), "cannot read".into()],
        },
        Case {
            name: "nan-csv",
            text: with_csv,
            line_of: "file = ",
            needles: vec![
                "input.file".into(),
                format!("{}:3", csv_path.display()),
                "column vy".into(),
                "finite".into(),
            ],
        },
        Case {
            name: "outside-limits",
            // joint_1's user-defined range is [-0.194, 0.423].
            text: good.replacen("[0.0, 0.7,", "[0.5, 0.7,", 1),
            line_of: "initial_q",
            needles: vec![
                "robot.initial_q[0]".into(),
                "joint_1".into(),
                "outside".into(),
            ],
        },
        Case {
            name: "insertion-range-without-the-start",
            text: good.replacen(
                "insertion_depth_m = 0.12",
                "insertion_depth_m = 0.12\ninsertion_range_m = [0.15, 0.3]",
                1,
            ),
            line_of: "insertion_range_m",
            needles: vec![
                "trocar.insertion_range_m".into(),
                "outside [0.15, 0.3]".into(),
            ],
        },
        Case {
            name: "insertion-range-beyond-the-shaft",
            text: good.replacen(
                "insertion_depth_m = 0.12",
                "insertion_depth_m = 0.12\ninsertion_range_m = [0.02, 0.5]",
                1,
            ),
            line_of: "insertion_range_m",
            needles: vec!["trocar.insertion_range_m".into(), "shaft".into()],
        },
        Case {
            name: "wrong-length-array",
            text: good.replacen(
                "position = [-0.194, 0.423]",
                "position = [-0.1, 0.0, 0.4]",
                1,
            ),
            line_of: "position = [-0.1, 0.0, 0.4]",
            needles: vec!["limits.joints.joint_1.position".into(), "length 3".into()],
        },
        Case {
            name: "rcm-alarm-zero",
            text: good.replacen("rcm_kp = 10.0", "rcm_kp = 10.0\nrcm_alarm_m = 0.0", 1),
            line_of: "rcm_alarm_m",
            needles: vec!["controller.rcm_alarm_m".into()],
        },
    ];
    for case in cases {
        let path = dir.join(format!("{}.toml", case.name));
        std::fs::write(&path, &case.text).unwrap();
        let out_dir = dir.join(format!("out-{}", case.name));
        let out = pivot(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "-q",
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", case.name);
        let mut needles = case.needles;
        needles.push(format!(
            "{}:{}",
            path.display(),
            line_of(&case.text, case.line_of)
        ));
        for n in &needles {
            assert!(
                err.contains(n.as_str()),
                "{}: message lacks {n:?}: {err}",
                case.name
            );
        }
        assert!(
            !out_dir.exists(),
            "{}: an output directory was left",
            case.name
        );
        // `check` refuses it the same way.
        let out = pivot(&["check", path.to_str().unwrap()]);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}: {}",
            case.name,
            stderr(&out)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_overrides_name_the_set_argument() {
    for (arg, needle) in [
        ("controller.period_s=\"slow\"", "--set controller.period_s"),
        ("robot.initial_q[20]=0", "--set robot.initial_q[20]=0"),
        ("no_equals_sign", "--set no_equals_sign"),
        ("controller.rcm_kp=-1", "from --set controller.rcm_kp=-1"),
    ] {
        let out = pivot(&["check", &scene("paper-velocity.toml"), "--set", arg]);
        assert_eq!(out.status.code(), Some(2), "{arg}: {}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{arg}: {}", stderr(&out));
    }
}

/// Runs of consecutive periods where `mask` holds, allowing gaps of up to `gap` periods,
/// as (first, last) period indices.
fn episodes(mask: &[bool], gap: usize) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (k, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        match out.last_mut() {
            Some(last) if k <= last.1 + gap + 1 => last.1 = k,
            _ => out.push((k, k)),
        }
    }
    out
}

/// The paper-velocity scene with the paper's controller and limits (no null-space damping
/// level, joint 2 at its URDF speed) shows, in its own log, what the paper's Figs. 4–5
/// show: a joint at its position limit for a while with the tip task fully met (saturation
/// without scaling), then a velocity limit followed by a position limit on that joint
/// forcing the tip task to scale down; afterwards it recovers, and the tip keeps its
/// direction. (With the damping level the spare freedom keeps joint 1 off its limits:
/// `stop_on_path.rs`, `paper_velocity_scales_in_smooth_stretches`.)
#[test]
fn paper_velocity_saturates_without_scaling_then_scales_and_recovers() {
    let dir = scratch("paper");
    let paper = [
        "controller.null_space_damping_per_s=0",
        "limits.joints.joint_2.velocity=1.3963",
    ];
    let out = run_quietly("paper-velocity.toml", &dir, &paper);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = read_summary(&dir);
    let limits = &summary["limits"];
    let lim = |key: &str, j: usize| limits[key][j].as_f64().unwrap();
    let (header, rows) = csv(&dir.join("log.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let num = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap();
    let t: Vec<f64> = rows.iter().map(|r| num(r, col("t_s"))).collect();
    let saturated =
        |r: &Vec<String>, j: usize| r[col("saturated")].split(';').any(|s| s == j.to_string());
    // Joint 1 (index 0), as in the paper.
    let (q1, dq1) = (col("q_cmd.joint_1"), col("dq_cmd.joint_1"));
    let at_position_limit: Vec<bool> = rows
        .iter()
        .map(|r| {
            let q = num(r, q1);
            saturated(r, 0)
                && ((q - lim("position_min", 0)).abs() < 2e-3
                    || (q - lim("position_max", 0)).abs() < 2e-3)
        })
        .collect();
    let at_velocity_limit = |r: &Vec<String>, c: usize, j: usize| {
        saturated(r, j) && (num(r, c).abs() - lim("velocity_max", j)).abs() < 1e-9
    };
    let scaled: Vec<bool> = rows
        .iter()
        .map(|r| num(r, col("scale.tip")) < 1.0 - 1e-9)
        .collect();

    // Saturation without scaling: ≥ 0.3 s at the position limit, the tip task met throughout.
    let held: Vec<bool> = (0..rows.len())
        .map(|k| at_position_limit[k] && !scaled[k])
        .collect();
    let longest = episodes(&held, 0)
        .into_iter()
        .map(|(a, b)| t[b] - t[a])
        .fold(0.0, f64::max);
    assert!(
        longest >= 0.3,
        "joint 1 held at its limit unscaled for only {longest} s"
    );

    // A scaled episode of ≥ 40 ms (gaps under 15 ms bridged) ending within 0.5 s of joint 1
    // at its position limit, preceded within 1 s by joint 1 at its velocity limit. (Before
    // the synchronized stop, joint 6's velocity limit drove a 0.3 s episode after joint 1
    // had been released; now the tip is slowed as joint 1 nears its limit.)
    let long: Vec<(usize, usize)> = episodes(&scaled, 15)
        .into_iter()
        .filter(|&(a, b)| t[b] - t[a] >= 0.04)
        .collect();
    let shown = long.iter().any(|&(a, b)| {
        let from = |s: f64| t.iter().position(|&x| x >= t[a] - s).unwrap();
        let to = t.iter().rposition(|&x| x <= t[b] + 0.5).unwrap();
        (a..=to).any(|k| at_position_limit[k])
            && (from(1.0)..=b).any(|k| at_velocity_limit(&rows[k], dq1, 0))
    });
    assert!(shown, "no scaled episode at joint 1's limit: {long:?}");
    // The direction is kept throughout (issue 13): at most 0.1 % of the moving periods
    // off direction, no episode over 0.2 mm sideways.
    let tip = &summary["tip"];
    let off = tip["off_direction_periods"].as_f64().unwrap();
    let moving = tip["moving_periods"].as_f64().unwrap();
    assert!(
        off <= 1e-3 * moving,
        "{off} of {moving} periods off direction"
    );
    assert!(tip["max_off_path_m"].as_f64().unwrap() <= 2e-4);
    let min_scale = summary["scaling"]["min_scale"][1].as_f64().unwrap();
    assert!(min_scale < 0.9, "the scale barely moved: {min_scale}");
    // It recovers: the last long scaled episode (as above) ends well before the end. (Short
    // dips may come later: at 9.77 s joint 1 brakes onto its lower limit and joint 7's
    // window scales the tip for 6 periods.)
    let last = long.iter().map(|&(_, b)| b).max().unwrap();
    assert!(
        t[last] < t[t.len() - 1] - 0.5,
        "still scaled at {}",
        t[last]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A trocar registered 2 mm from where the cannula really is: the controller's own model
/// error stays small, the Parry-measured offset does not, and the measured-offset
/// assertion catches it.
#[test]
fn a_misregistered_trocar_is_caught_by_the_measured_offset() {
    let dir = scratch("fault");
    let out = run_quietly("faults/trocar-registered-off.toml", &dir, &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("rcm.measured_max_m"),
        "{}",
        stderr(&out)
    );
    let summary = read_summary(&dir);
    let model = summary["rcm"]["model_max_m"].as_f64().unwrap();
    let measured = summary["rcm"]["measured_max_m"].as_f64().unwrap();
    assert!(model < 1e-4, "the model saw the fault: {model} m");
    assert!(measured > 1.5e-3, "the measurement missed it: {measured} m");
    assert!(summary["trocar"]["max_displacement_m"].as_f64().unwrap() > 1e-3);
    assert!(summary["completed"].as_bool().unwrap());
    // The same scene, registered right, passes.
    let out = pivot(&[
        "check",
        &scene("faults/trocar-registered-off.toml"),
        "--set",
        "trocar.body.offset_m=[0,0,0]",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The acceleration-level scene (paper Figs. 7–8): with the extended box it keeps every
/// limit and its e-stops show as RCM-error overshoots; the same scene with the original
/// box commands beyond A_max and past position limits.
#[test]
fn paper_acceleration_extended_box_holds_where_the_original_fails() {
    let dir = scratch("accel");
    let out = run_quietly("paper-acceleration.toml", &dir, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = read_summary(&dir);
    assert_eq!(summary["level"], "acceleration");
    assert_eq!(summary["acceleration_beyond_amax"], 0);
    let events = summary["estop"]["events"].as_array().unwrap();
    assert!(!events.is_empty());
    // Around each e-stop the RCM error overshoots well above its typical level.
    let (header, rows) = csv(&dir.join("log.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (tc, ec) = (col("t_s"), col("rcm_error_m"));
    let t: Vec<f64> = rows.iter().map(|r| r[tc].parse().unwrap()).collect();
    let e: Vec<f64> = rows.iter().map(|r| r[ec].parse().unwrap()).collect();
    let mut sorted = e.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let overshoots = events
        .iter()
        .filter(|ev| {
            let start = ev["start_s"].as_f64().unwrap();
            (0..t.len())
                .filter(|&k| t[k] >= start && t[k] <= start + 0.3)
                .any(|k| e[k] > 3.0 * median)
        })
        .count();
    assert!(
        overshoots >= 1,
        "no RCM overshoot at any of {} e-stops",
        events.len()
    );
    // The original box (paper eqs. (5)–(6)) on the same scene.
    let out = pivot(&[
        "check",
        &scene("paper-acceleration.toml"),
        "--set",
        "controller.acceleration_box=\"original\"",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("acceleration_beyond_amax = "), "{text}");
    assert!(text.contains("violations.position = "), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Look-ahead (paper Sec. III-D): on the first 4 s of the acceleration scene, a 60-period
/// window holds the robot where the plain controller would e-stop and oscillate: fewer
/// periods braking and fewer scale oscillations (on the Gen3's own inertias both runs
/// brake twice, the look-ahead for 11 periods against 78).
#[test]
fn look_ahead_holds_the_robot_instead_of_oscillating() {
    let dir = scratch("lookahead");
    let mut results = Vec::new();
    for m in [0, 60] {
        let out_dir = dir.join(format!("m{m}"));
        let look_ahead = format!("controller.look_ahead={m}");
        let out = run_quietly(
            "paper-acceleration.toml",
            &out_dir,
            &["duration_s=4", &look_ahead],
        );
        let summary = read_summary(&out_dir);
        assert_eq!(summary["violations"]["position"], 0, "{}", stderr(&out));
        assert_eq!(summary["acceleration_beyond_amax"], 0);
        let count = |v: &Value| v.as_u64().unwrap();
        results.push((
            count(&summary["estop"]["periods"]),
            count(&summary["scale_oscillations"]),
            count(&summary["look_ahead_held_periods"]),
        ));
    }
    let (off, on) = (results[0], results[1]);
    assert_eq!(off.2, 0);
    assert!(on.2 > 0, "the look-ahead never held: {on:?}");
    assert!(
        on.0 < off.0 && on.1 < off.1,
        "look-ahead off {off:?}, on {on:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Absurd but valid limits (a speed of 1e308, a range of ±1e308) used to hang the joint
/// figure: its axis came from the limits. Now it comes from the data and the run ends.
#[test]
fn absurd_limits_still_give_figures_and_a_summary() {
    let dir = scratch("absurd-limits");
    let scene_path = scene("paper-velocity.toml");
    let out = pivot(&[
        "run",
        &scene_path,
        "--out",
        dir.to_str().unwrap(),
        "-q",
        "--set",
        "duration_s=1.2",
        "--set",
        "plant=\"ideal\"",
        "--set",
        "limits.joints.joint_2.velocity=1e308",
        "--set",
        "limits.joints.joint_3.position=[-1e308, 1e308]",
        "--set",
        "limits.joints.joint_4.acceleration=1e308",
    ]);
    assert!(out.status.code().is_some(), "{}", stderr(&out));
    assert!(dir.join("summary.json").exists(), "{}", stderr(&out));
    assert!(dir.join("fig5_joints.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 14's misplaced blame: a slow control loop (20 Hz) used to be refused as
/// "video.fps faster than the control loop", a default the user never wrote, even without
/// a video; a zero-length run used to pass as completed; a min above its max was accepted.
#[test]
fn refusals_name_what_the_user_wrote() {
    let dir = scratch("blame");
    let out = run_quietly(
        "paper-velocity.toml",
        &dir,
        &[
            "duration_s=1.5",
            "plant=\"ideal\"",
            "controller.period_s=0.05",
        ],
    );
    let err = stderr(&out);
    assert!(!err.contains("video.fps"), "{err}");
    assert!(dir.join("summary.json").exists(), "{err}");
    for (set, needle) in [
        ("duration_s=5e-324", "duration_s"),
        ("duration_s=1e20", "at most"),
        ("trocar.body.capsules=100000", "trocar.body.capsules"),
        (
            "physics.solver_iterations=100000",
            "physics.solver_iterations",
        ),
        ("physics.arm=\"rigid\"", "physics.arm"),
        ("physics.contact=\"pivot\"", "physics.contact"),
        ("physics.contact=\"parry\"", "physics.contact"),
        (
            "assert=[{ metric = \"rcm.model_max_m\", min = 2.0, max = 1.0 }]",
            "assert[0].min",
        ),
        (
            "sweep={ key = \"controller.rcm_kp\", values = [nan] }",
            "sweep.values[0]",
        ),
    ] {
        let out = run_quietly("paper-velocity.toml", &dir.join("refused"), &[set]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(needle), "{set}: {err}");
    }
    // A setting of the acceleration level is checked when that level runs (the library's
    // rule, `AccelerationConfig::validate`).
    let sets = [
        "controller.level=\"acceleration\"",
        "controller.look_ahead=100000000",
    ];
    let out = run_quietly("paper-velocity.toml", &dir.join("refused"), &sets);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("controller.look_ahead"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `input.period_s`, the old name of `input.lap_s`, is still read with the same meaning (the
/// same log), and writing both is refused naming the old key.
#[test]
fn the_old_name_of_the_input_lap_time_still_works() {
    let mut logs = Vec::new();
    for set in ["input.lap_s=4.0", "input.period_s=4.0"] {
        let dir = scratch(&format!("lap-{}", &set[6..9]));
        let table = format!(
            "input={{ kind = \"figure-eight\", radius_m = 0.031, ramp_s = 0.2, {} }}",
            &set[6..]
        );
        let out = run_quietly(
            "paper-velocity.toml",
            &dir,
            &["duration_s=1", "plant=\"ideal\"", &table],
        );
        assert!(
            matches!(out.status.code(), Some(0 | 1)),
            "{set}: {}",
            stderr(&out)
        );
        logs.push(std::fs::read_to_string(dir.join("log.csv")).unwrap());
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(logs[0] == logs[1], "the two names give different runs");
    let both = "input={ kind = \"circle\", radius_m = 0.02, lap_s = 2.0, period_s = 2.0 }";
    let out = pivot(&["check", &scene("paper-velocity.toml"), "--set", both]);
    assert_eq!(out.status.code(), Some(2));
    let text = stderr(&out);
    assert!(
        text.contains("input.period_s") && text.contains("lap_s"),
        "{text}"
    );
}

/// Issue 14's "accepted at load, then fail the controller at t = 0": values that overflow
/// the first period (an encoder noise of 1e308 rad, a quantum of 5e-324 rad, a lap of
/// 5e-324 s, a tip gain of 1e308 at acceleration level, a path radius of 1e308 m) and a
/// body wall whose springs cannot be integrated at the period used to pass the scene
/// checks and end the run in NaN. Each is refused at its key, with the bound.
#[test]
fn values_that_overflowed_the_first_period_are_refused_at_their_key() {
    for (set, needle) in [
        ("encoder.noise_rad=1e308", "at most 0.1 rad"),
        ("encoder.quantum_rad=5e-324", "below 1e-12 rad"),
        ("input.lap_s=5e-324", "fewer than 10 control periods"),
        ("controller.tip_gain=1e308", "at most 1000"),
        ("controller.tip_accel_gain=1e308", "K·T = 1e305"),
        ("controller.rcm_accel_kp=1e7", "K·T² = 10"),
        ("input.radius_m=1e308", "at most 10 m"),
        ("input.angular_rad_s=[0, 0, 1e3]", "at most 100 rad/s"),
        ("trocar.body.capsule_radius_m=1e20", "at most 1 m"),
        ("trocar.body.stiffness_n_m=1e8", "h²k/m + 2hc/m = 2000.2"),
    ] {
        let key = set.split('=').next().unwrap();
        let out = pivot(&["check", &scene("paper-acceleration.toml"), "--set", set]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(key) && err.contains(needle), "{set}: {err}");
    }
    // The damping term dominates: the damping key is blamed, not the stiffness.
    let out = pivot(&[
        "check",
        &scene("paper-acceleration.toml"),
        "--set",
        "trocar.body.tilt_damping_n_m_s_rad=0.1",
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("trocar.body.tilt_damping_n_m_s_rad"), "{err}");
}

/// Issue 14's panics: a deceleration so small that T²A underflows (5e-324) made the
/// braking envelope NaN and `clamp` panicked, for the insertion range and, through the
/// tip's lag 1/K_a, at acceleration level. Both are valid (if useless) scenes now.
#[test]
fn subnormal_decelerations_and_gains_run_without_a_panic() {
    for (scene_file, set) in [
        (
            "paper-velocity.toml",
            "trocar.insertion_deceleration_m_s2=5e-324",
        ),
        (
            "paper-acceleration.toml",
            "controller.tip_accel_gain=5e-324",
        ),
    ] {
        let out = pivot(&[
            "check",
            &scene(scene_file),
            "--set",
            "duration_s=1.01",
            "--set",
            set,
        ]);
        let err = stderr(&out);
        assert!(matches!(out.status.code(), Some(0 | 1)), "{set}: {err}");
        assert!(!err.contains("panicked"), "{set}: {err}");
    }
}

/// Issue 14: a URDF effort of 0 was blamed on the scene key
/// `physics.joints.joint_2.max_force`, which the user never wrote, and a speed limit of 0
/// named the URDF without a line. Both are reported at the URDF's line now; the scene key
/// is named only when the scene sets it.
#[test]
fn urdf_limit_faults_are_reported_at_the_urdf_line() {
    let dir = scratch("urdf-limits");
    std::fs::create_dir_all(&dir).unwrap();
    let urdf =
        std::fs::read_to_string(root().join("assets/robots/gen3_7dof_instrument.urdf")).unwrap();
    let limit_line = urdf
        .lines()
        .position(|l| l.contains("<limit lower=\"-2.24\""))
        .unwrap();
    let scene_text = std::fs::read_to_string(root().join("scenes/paper-velocity.toml")).unwrap();
    for (attr, bad, needle) in [
        ("effort=\"39\"", "effort=\"0\"", "positive effort limit"),
        (
            "velocity=\"1.3963\"",
            "velocity=\"0\"",
            "positive speed limit",
        ),
    ] {
        let mut lines: Vec<String> = urdf.lines().map(String::from).collect();
        lines[limit_line] = lines[limit_line].replace(attr, bad);
        let robot = dir.join("robot.urdf");
        std::fs::write(&robot, lines.join("\n")).unwrap();
        let scene_file = dir.join("scene.toml");
        std::fs::write(
            &scene_file,
            scene_text.replace(
                "../assets/robots/gen3_7dof_instrument.urdf",
                &robot.display().to_string(),
            ),
        )
        .unwrap();
        let out = pivot(&["check", scene_file.to_str().unwrap()]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        let at = format!("robot.urdf:{}:", limit_line + 1);
        assert!(err.contains(&at) && err.contains(needle), "{bad}: {err}");
        assert!(!err.contains("from --set"), "{bad}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 16's one rule set: every controller setting the library checks
/// (`ControllerConfig::validate`, `AccelerationConfig::validate`) is refused at the scene
/// key that sets it, with the library's rule in the message.
#[test]
fn controller_settings_are_refused_by_the_library_rule_at_their_scene_key() {
    for (scene_file, set, needle) in [
        (
            "paper-velocity.toml",
            "controller.period_s=-1e-3",
            "positive",
        ),
        ("paper-velocity.toml", "controller.rcm_kp=-1", "≥ 0"),
        ("paper-velocity.toml", "controller.rcm_kp=2000", "K·T = 2"),
        (
            "paper-velocity.toml",
            "controller.rcm_kv=2000",
            "at most 1000",
        ),
        ("paper-velocity.toml", "controller.tip_gain=-0.5", "≥ 0"),
        (
            "paper-velocity.toml",
            "controller.rcm_error_filter_s=0.05",
            "τ·K = 0.5",
        ),
        (
            "paper-velocity.toml",
            "controller.tip_angular_weight_m=0",
            "positive",
        ),
        (
            "paper-acceleration.toml",
            "controller.tip_angular_weight_m=20",
            "at most 10 m",
        ),
        (
            "paper-velocity.toml",
            "controller.tip_stop_distance_m=-1e-3",
            "≥ 0",
        ),
        (
            "paper-acceleration.toml",
            "controller.tip_stop_distance_m=inf",
            "≥ 0",
        ),
        (
            "paper-velocity.toml",
            "controller.damping_threshold=-1",
            "≥ 0",
        ),
        ("paper-velocity.toml", "controller.damping_max=nan", "≥ 0"),
        (
            "paper-velocity.toml",
            "trocar.insertion_deceleration_m_s2=-1",
            "positive",
        ),
        (
            "paper-velocity.toml",
            "trocar.insertion_range_m=[0.3, 0.1]",
            "0 ≤ min < max",
        ),
        (
            "paper-acceleration.toml",
            "controller.rcm_accel_kp=-1",
            "≥ 0",
        ),
        (
            "paper-acceleration.toml",
            "controller.rcm_accel_kd=1e4",
            "K·T = 10",
        ),
        (
            "paper-acceleration.toml",
            "controller.tip_accel_gain=inf",
            "≥ 0",
        ),
        (
            "paper-acceleration.toml",
            "controller.look_ahead=2000",
            "at most 1000",
        ),
    ] {
        let key = set.split('=').next().unwrap();
        let out = pivot(&["check", &scene(scene_file), "--set", set]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(key) && err.contains(needle), "{set}: {err}");
    }
}
