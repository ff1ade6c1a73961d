//! The tip keeps to the commanded direction on seeded random valid scenes at velocity
//! level with the acceleration window (issue 13): user acceleration limits down to
//! 0.3 rad/s², every input kind, both robots and plants. From each trace, recomputed here
//! with angles and cross products (independently of `path_summary`) and compared with the
//! summary's fields:
//! - a bounded share of the moving periods off direction (> 10° from the command, a zero
//!   command counting as 180°), over the family;
//! - in every case that runs to the end, no off-direction episode drifting far sideways
//!   (cases stopped on an RCM loss command zero and brake; they are counted, not bounded);
//! - no commanded limit crossed.

use nalgebra::Vector3;
use pivot_twin::rcm_watch::StopKind;
use pivot_twin::{run, RunOptions, Scene};

use crate::common;
use crate::generator::{case_with, Base, Options};

/// Regression bounds, not the goals: issue 13 asks for 2 % and 1 mm, which pivot does not
/// reach yet (about 5 % and 3.5 mm on this family; the paper's controller, run with
/// `PIVOT_PATH_MODE=paper`, gives about 17 % and 42 mm). See the note for where
/// the remaining periods come from.
const MAX_OFF_SHARE: f64 = 0.07;
const MAX_EPISODE_M: f64 = 5e-3;

const OPTIONS: Options = Options {
    velocity_window_only: true,
    min_acceleration: 0.3,
};

/// One case's tip figures, recomputed from the trace.
#[derive(Default)]
struct Tip {
    moving: usize,
    off: usize,
    worst_episode_m: f64,
    /// Moving periods, and those off direction, while more than 1 mm/s is commanded.
    moving_commanded: usize,
    off_commanded: usize,
}

fn recompute(cmd: &[nalgebra::Vector6<f64>], ach: &[nalgebra::Vector6<f64>], t: f64) -> Tip {
    let mut tip = Tip::default();
    let mut episode = 0.0f64;
    for (c, a) in cmd.iter().zip(ach) {
        let c = Vector3::new(c[0], c[1], c[2]);
        let a = Vector3::new(a[0], a[1], a[2]);
        if a.norm() <= 1e-3 {
            episode = 0.0;
            continue;
        }
        tip.moving += 1;
        let commanded = c.norm() > 1e-3;
        tip.moving_commanded += usize::from(commanded);
        let zero = c.norm() <= 1e-9;
        let angle = if zero {
            180.0
        } else {
            a.angle(&c).to_degrees()
        };
        if angle > 10.0 {
            tip.off += 1;
            tip.off_commanded += usize::from(commanded);
            let sideways = if zero {
                a.norm()
            } else {
                let u = c.normalize();
                a.cross(&u).norm() + (-a.dot(&u)).max(0.0)
            };
            episode += sideways * t;
            tip.worst_episode_m = tip.worst_episode_m.max(episode);
        } else {
            episode = 0.0;
        }
    }
    tip
}

fn family(seed: u64, range: std::ops::Range<u64>, duration_s: f64) {
    let bases = Base::both();
    let (mut failures, mut moving, mut off, mut worst) = (Vec::new(), 0, 0, (0.0f64, 0));
    let mut cases = 0;
    // `PIVOT_PATH_MODE=paper` runs the family with the paper's controller (no synchronized
    // stop, an infeasible tip released) for the before/after comparison; it is expected to
    // fail the bounds.
    let paper = std::env::var("PIVOT_PATH_MODE").is_ok_and(|m| m == "paper");
    let (mut stopped_cases, mut off_after_stop) = (0, 0);
    let mut per_case: Vec<(usize, usize, u64)> = Vec::new();
    let (mut moving_cmd, mut off_cmd, mut worst_held) = (0, 0, 0.0f64);
    for i in range {
        let mut c = case_with(&bases, seed, i, duration_s, OPTIONS);
        if let Ok(only) = std::env::var("PIVOT_RANDOM_ONLY") {
            if !only.split(',').any(|x| x.trim().parse() == Ok(i)) {
                continue;
            }
            println!(
                "case {i}: pivot run {} {}",
                bases[c.base].path.display(),
                c.overrides
                    .iter()
                    .map(|o| format!("--set '{o}'"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        if paper {
            c.overrides
                .push("controller.synchronized_stop=false".into());
            c.overrides
                .push("controller.tip_infeasible=\"release\"".into());
        }
        let base = &bases[c.base];
        let scene = Scene::load(&base.path, &c.overrides).expect("a valid generated scene");
        let out = run(&scene, RunOptions::default()).expect("the run");
        let reproduce = || {
            let sets: Vec<String> = c.overrides.iter().map(|o| format!("--set '{o}'")).collect();
            format!("pivot run {} {}", base.path.display(), sets.join(" "))
        };
        if let Some(k) = out.summary.stop_kind.filter(|k| *k != StopKind::RcmLost) {
            failures.push(format!("case {i}: stopped ({k:?})\n  {}", reproduce()));
            continue;
        }
        if let Some(crossing) = common::first_crossing(&scene, &out.trace) {
            failures.push(format!("case {i}: {crossing}\n  {}", reproduce()));
            continue;
        }
        let period = scene.period_s;
        let tip = recompute(&out.trace.twist_cmd, &out.trace.twist_ach, period);
        let p = out.summary.tip.path;
        // The summary counts the same periods (an angle within rounding of 10° may differ).
        assert!(
            p.moving_periods == tip.moving
                && p.off_direction_periods.abs_diff(tip.off) <= 1
                && (p.max_off_path_m - tip.worst_episode_m).abs() <= 1e-9,
            "case {i}: summary {p:?} against the trace {} / {} / {}",
            tip.moving,
            tip.off,
            tip.worst_episode_m
        );
        let held = out.summary.stop_kind.is_none();
        if held && tip.worst_episode_m > MAX_EPISODE_M && !paper {
            failures.push(format!(
                "case {i}: an off-direction episode drifts {:.3} mm sideways\n  {}",
                tip.worst_episode_m * 1e3,
                reproduce()
            ));
        }
        moving += tip.moving;
        off += tip.off;
        per_case.push((tip.off, tip.moving, i));
        moving_cmd += tip.moving_commanded;
        off_cmd += tip.off_commanded;
        if out.summary.stop_kind.is_none() {
            worst_held = worst_held.max(tip.worst_episode_m);
        }
        if out.summary.stop_kind == Some(StopKind::RcmLost) {
            stopped_cases += 1;
            off_after_stop += tip.off;
        }
        if tip.worst_episode_m > worst.0 {
            worst = (tip.worst_episode_m, i);
        }
        cases += 1;
    }
    let share = off as f64 / moving.max(1) as f64;
    println!(
        "seed {seed}{}: {cases} cases, {moving} moving periods, {off} off direction ({:.3} %), \
         worst episode {:.4} mm (case {}); {stopped_cases} cases stopped on RCM loss, with \
         {off_after_stop} of the off-direction periods",
        if paper { " (paper mode)" } else { "" },
        100.0 * share,
        worst.0 * 1e3,
        worst.1
    );
    per_case.sort_unstable_by(|a, b| b.cmp(a));
    let top: Vec<String> = per_case
        .iter()
        .take(8)
        .map(|(o, m, i)| format!("case {i}: {o}/{m}"))
        .collect();
    println!("most off-direction periods: {}", top.join(", "));
    println!(
        "while more than 1 mm/s is commanded: {off_cmd} of {moving_cmd} moving periods off direction ({:.3} %); worst episode in cases that ran to the end {:.4} mm",
        100.0 * off_cmd as f64 / moving_cmd.max(1) as f64,
        worst_held * 1e3
    );
    assert!(
        failures.is_empty(),
        "{} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(
        share <= MAX_OFF_SHARE,
        "{off} of {moving} moving periods off direction"
    );
}

#[test]
fn the_tip_keeps_its_direction_on_random_scenes_first_half() {
    family(13, 0..260, 0.6);
}

#[test]
fn the_tip_keeps_its_direction_on_random_scenes_second_half() {
    family(13, 260..520, 0.6);
}

/// The large family for the note: `PIVOT_RANDOM_CASES` cases (default 1,000) of 2 s.
#[test]
#[ignore]
fn the_tip_keeps_its_direction_on_many_random_scenes() {
    let count = std::env::var("PIVOT_RANDOM_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    family(1300, 0..count, 2.0);
}
