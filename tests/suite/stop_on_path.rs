//! The stop on the path end to end: the tip's direction on the bundled scenes,
//! recomputed from log.csv independently of the summary; the on-path e-stop keeping the
//! shaft at the port where the paper's per-joint e-stop lets it go; the task stack that
//! needs more joints than the chain has refused at load.

use std::path::Path;

use crate::common::{bundled_run, csv, pivot, read_summary, run_quietly, scene, scratch, stderr};

/// From log.csv: (moving periods, off direction, worst episode's sideways drift in m,
/// frozen periods), by the definitions of docs/STOPPING.md.
fn path_figures(dir: &std::path::Path, period_s: f64) -> (usize, usize, f64, usize) {
    let (header, rows) = csv(&dir.join("log.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let v = |r: &Vec<String>, prefix: &str| -> [f64; 3] {
        ["vx", "vy", "vz"].map(|a| r[col(&format!("{prefix}.{a}"))].parse().unwrap())
    };
    let norm = |a: [f64; 3]| a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (mut moving, mut off, mut worst, mut frozen, mut episode) = (0, 0, 0.0f64, 0, 0.0);
    for r in &rows {
        let (c, a) = (v(r, "tip_cmd"), v(r, "tip_ach"));
        let (nc, na) = (norm(c), norm(a));
        let along = if nc > 1e-9 {
            (0..3).map(|i| a[i] * c[i]).sum::<f64>() / nc
        } else {
            0.0
        };
        if nc > 1e-3 && along < 0.1 * nc {
            frozen += 1;
        }
        if na <= 1e-3 {
            episode = 0.0;
            continue;
        }
        moving += 1;
        let angle = if nc > 1e-9 {
            (along / na).clamp(-1.0, 1.0).acos().to_degrees()
        } else {
            180.0
        };
        if angle > 10.0 {
            off += 1;
            let across = (na * na - along * along).max(0.0).sqrt();
            let sideways = if nc > 1e-9 {
                across + (-along).max(0.0)
            } else {
                na
            };
            episode += sideways * period_s;
            worst = worst.max(episode);
        } else {
            episode = 0.0;
        }
    }
    (moving, off, worst, frozen)
}

/// From log.csv: the shortest run of periods with the tip scaled down (s), the largest
/// tip acceleration (m/s², backward differences of the commanded tip velocity), and the
/// longest run of periods whose tip status differs from the period before.
fn smoothness(dir: &std::path::Path, period_s: f64) -> (f64, f64, usize) {
    let (header, rows) = csv(&dir.join("log.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (scale, status) = (col("scale.tip"), col("status.tip"));
    let v: Vec<[f64; 3]> = rows
        .iter()
        .map(|r| ["vx", "vy", "vz"].map(|a| r[col(&format!("tip_ach.{a}"))].parse().unwrap()))
        .collect();
    let (mut shortest, mut dip, mut accel) = (f64::INFINITY, 0usize, 0.0f64);
    let (mut run, mut longest) = (0usize, 0usize);
    for (k, r) in rows.iter().enumerate() {
        let s: f64 = r[scale].parse().unwrap();
        if s < 1.0 - 1e-9 {
            dip += 1;
        } else if dip > 0 {
            shortest = shortest.min(dip as f64 * period_s);
            dip = 0;
        }
        if k > 0 {
            let dv = (0..3).map(|i| (v[k][i] - v[k - 1][i]).powi(2)).sum::<f64>();
            accel = accel.max(dv.sqrt() / period_s);
            run = if r[status] != rows[k - 1][status] {
                run + 1
            } else {
                0
            };
            longest = longest.max(run);
        }
    }
    (shortest, accel, longest)
}

/// paper-velocity scaled as the paper's Fig. 4 shows it, in stretches entered and left
/// smoothly: no dip of the tip's scale shorter than 100 ms, the tip's acceleration at
/// most 1 m/s² and no run of more than 4 status flips. With the paper's controller (no
/// null-space damping level) the tip's scale dipped six times for 24–55 ms, down to
/// 0.10, with tip accelerations up to 3.1 m/s², as joint 1 braked at its position limit.
#[test]
fn paper_velocity_scales_in_smooth_stretches() {
    let (dir, out) = bundled_run(Path::new(&scene("paper-velocity.toml")));
    assert!(out.status.success(), "{}", stderr(out));
    let period = read_summary(dir)["period_s"].as_f64().unwrap();
    let (shortest, accel, flips) = smoothness(dir, period);
    assert!(shortest.is_finite(), "the tip was never scaled");
    assert!(shortest >= 0.1, "a scale dip of {shortest} s");
    assert!(accel <= 1.0, "tip acceleration {accel} m/s²");
    assert!(flips <= 4, "a run of {flips} status flips");
}

/// At velocity level with the acceleration window (the default), on both velocity-level
/// bundled scenes: at most 0.1 % of the moving periods off direction and no episode over
/// 0.2 mm sideways; the summary's fields equal the log's.
#[test]
fn the_tip_keeps_its_direction_on_the_bundled_scenes() {
    for name in ["paper-velocity.toml", "gen3-6dof-translation.toml"] {
        let (dir, out) = bundled_run(Path::new(&scene(name)));
        assert!(out.status.success(), "{name}: {}", stderr(out));
        let s = read_summary(dir);
        let period = s["period_s"].as_f64().unwrap();
        let (moving, off, worst, frozen) = path_figures(dir, period);
        let tip = &s["tip"];
        let get = |k: &str| tip[k].as_f64().unwrap();
        assert_eq!(get("moving_periods") as usize, moving, "{name}");
        assert!(
            (get("off_direction_periods") as usize).abs_diff(off) <= 1,
            "{name}"
        );
        assert_eq!(get("frozen_periods") as usize, frozen, "{name}");
        assert!((get("max_off_path_m") - worst).abs() < 1e-12, "{name}");
        assert!(moving > 1000, "{name}: the tip hardly moved");
        assert!(
            off as f64 <= 1e-3 * moving as f64,
            "{name}: {off} of {moving} off"
        );
        assert!(worst <= 2e-4, "{name}: {worst} m sideways");
        assert_eq!(s["violations"]["position"], 0);
        assert_eq!(s["violations"]["acceleration"], 0);
    }
}

/// paper-acceleration's e-stops: with the paper's per-joint braking (the scene's setting,
/// for Fig. 8) the shaft leaves the port by millimetres; with the on-path e-stop the model
/// RCM error during every e-stop stays under 1 mm, and no limit is crossed either way.
#[test]
fn the_on_path_estop_keeps_the_shaft_at_the_port() {
    let mut rcm_during = Vec::new();
    for estop in ["per-joint", "on-path"] {
        let dir = scratch(&format!("estop-{estop}"));
        let set = format!("controller.estop=\"{estop}\"");
        let out = run_quietly("paper-acceleration.toml", &dir, &[&set]);
        assert!(out.status.success(), "{estop}: {}", stderr(&out));
        let s = read_summary(&dir);
        assert_eq!(s["violations"]["position"], 0, "{estop}");
        assert_eq!(s["acceleration_beyond_amax"], 0, "{estop}");
        let events = s["estop"]["events"].as_array().unwrap();
        assert!(!events.is_empty(), "{estop}: no e-stop");
        // The summary's figure, from the log.
        let (header, rows) = csv(&dir.join("log.csv"));
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let (e, r) = (col("estop"), col("rcm_error_m"));
        let from_log = rows
            .iter()
            .filter(|row| row[e] == "1")
            .map(|row| row[r].parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        let summary = s["estop"]["rcm_max_m"].as_f64().unwrap();
        assert!(
            (summary - from_log).abs() < 1e-12,
            "{estop}: {summary} vs {from_log}"
        );
        rcm_during.push(summary);
        let _ = std::fs::remove_dir_all(&dir);
    }
    let (per_joint, on_path) = (rcm_during[0], rcm_during[1]);
    assert!(on_path <= 1e-3, "on-path e-stop: {on_path} m");
    assert!(
        per_joint > 2.0 * on_path,
        "per-joint {per_joint} m, on-path {on_path} m"
    );
}

/// Issue 13: a 6-row tip task beside the 2-row RCM on the 6-DoF rod arm can never be met;
/// the scene is refused at load, naming the key, unless the conflict is asked for.
#[test]
fn tasks_needing_more_joints_than_the_chain_are_refused_unless_asked_for() {
    let out = pivot(&[
        "check",
        &scene("gen3-6dof-translation.toml"),
        "--set",
        "controller.translation_only=false",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("controller.translation_only"), "{text}");
    assert!(
        text.contains("8 degrees of freedom") && text.contains("6 joints"),
        "{text}"
    );
    let dir = scratch("conflict");
    let out = run_quietly(
        "gen3-6dof-translation.toml",
        &dir,
        &[
            "duration_s=0.2",
            "controller.translation_only=false",
            "controller.allow_task_conflict=true",
        ],
    );
    assert_ne!(out.status.code(), Some(2), "{}", stderr(&out));
    let summary = read_summary(&dir);
    let steps = summary["steps"].as_u64().unwrap();
    let conflict = summary["scaling"]["conflict_periods"][1].as_u64().unwrap();
    let infeasible = summary["scaling"]["infeasible_periods"][1]
        .as_u64()
        .unwrap();
    // Every period but the first (zero input at t = 0, trivially met).
    assert!(conflict + infeasible + 1 >= steps, "{}", summary["scaling"]);
    let _ = std::fs::remove_dir_all(&dir);
}
