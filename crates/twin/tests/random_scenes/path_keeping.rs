//! The tip keeps to the commanded direction on seeded random valid scenes at velocity
//! level with the acceleration window (issue 13), and the same scenes at acceleration level
//! under looser bounds (issue 27): user acceleration limits down to 0.3 rad/s², every input
//! kind, both robots and plants. From each trace, recomputed here
//! with angles and cross products (independently of `path_summary`) and compared with the
//! summary's fields:
//! - a bounded share of the moving periods off direction (> 10° from the command, a zero
//!   command counting as 180°), over the family;
//! - in every case that runs to the end, no off-direction episode drifting far sideways
//!   (cases stopped on an RCM loss command zero and brake; they are counted, not bounded);
//! - in every case that runs to the end with the RCM held, no episode drifting further than
//!   the larger of 1 mm and the distance the tip needed to stop along its path when the
//!   episode began (every joint braking at the same fraction, at its acceleration limit):
//!   the tip leaves its direction only as far as the limits force it to;
//! - no commanded limit crossed.

use nalgebra::Vector3;
use pivot_twin::run::rcm_watch::StopKind;
use pivot_twin::{run, RunOptions, Scene};

use crate::common;
use crate::generator::{case_with, Base, Options};

/// Issue 13's bounds: at most 2 % of the moving periods off direction, and no episode over
/// 1 mm in a case that runs to the end. Measured: 1.07 % and 1.26 % on the halves, worst
/// episode 0.49 mm (0.6 s cases: the start's ramp weighs more than in the 1,000 cases of
/// 2 s, which keep issue 27's 1 %); the paper's controller (`PIVOT_PATH_MODE=paper`) gives about 17 % and
/// 42 mm. What keeps the episodes short is the cap on the tip's stopping distance
/// (`controller.tip_stop_distance_m`, 1.5 mm): without it (`PIVOT_RANDOM_SET=
/// 'controller.tip_stop_distance_m=0'`) a figure-eight or helix turning faster than the
/// joints' acceleration limits can turn the tip drifted up to 2.6 mm (case 499).
const MAX_OFF_SHARE: f64 = 0.02;
const MAX_EPISODE_M: f64 = GOAL_EPISODE_M;
/// The 1,000 cases of 2 s: one case that ran to the end over 1 mm (364, 1.09 mm), and
/// 1.79 mm in case 38 after its RCM was lost; every episode within the stopping bound.
const MAX_EPISODE_MANY_M: f64 = 4e-3;

const OPTIONS: Options = Options {
    velocity_window_only: true,
    min_acceleration: 0.3,
    off_port: false,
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
    /// Episodes that drift further sideways than the larger of 1 mm and the distance the
    /// tip needed to stop along its path when the episode began.
    beyond_braking: usize,
    /// The largest drift of an episode over that allowance (m).
    worst_beyond_m: f64,
}

/// The joint motion of each period and the acceleration limits, for the distance the tip
/// needs to stop along its path: every joint slowed at the same fraction (the synchronized
/// stop) is at rest after T_s = maxᵢ |q̇ᵢ| / Aᵢ, the tip having travelled |v| T_s / 2.
struct Braking<'a> {
    dq: &'a [f64],
    acceleration_max: Vec<f64>,
}

impl Braking<'_> {
    fn distance_m(&self, k: usize, tip_speed: f64) -> f64 {
        let n = self.acceleration_max.len();
        let stop_s = (0..n)
            .map(|i| self.dq[k * n + i].abs() / self.acceleration_max[i])
            .fold(0.0, f64::max);
        tip_speed * stop_s / 2.0
    }
}

/// The smallest allowance of an episode (m): the goal.
const GOAL_EPISODE_M: f64 = 1e-3;

fn recompute(
    cmd: &[nalgebra::Vector6<f64>],
    ach: &[nalgebra::Vector6<f64>],
    t: f64,
    braking: &Braking,
) -> Tip {
    let mut tip = Tip::default();
    let (mut episode, mut allowance, mut beyond) = (0.0f64, 0.0f64, false);
    // The stopping distance along the path one period before (m).
    let mut stop_before = 0.0;
    for (k, (c, a)) in cmd.iter().zip(ach).enumerate() {
        let c = Vector3::new(c[0], c[1], c[2]);
        let a = Vector3::new(a[0], a[1], a[2]);
        let stop_now = braking.distance_m(k, a.norm());
        if a.norm() <= 1e-3 {
            (episode, beyond) = (0.0, false);
            stop_before = stop_now;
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
            if episode == 0.0 {
                allowance = GOAL_EPISODE_M.max(stop_before);
            }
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
            if episode > allowance {
                tip.beyond_braking += usize::from(!beyond);
                beyond = true;
                tip.worst_beyond_m = tip.worst_beyond_m.max(episode - allowance);
            }
        } else {
            (episode, beyond) = (0.0, false);
        }
        stop_before = stop_now;
    }
    tip
}

/// What a family must show: the share of moving periods off direction, the longest
/// episode of a case that runs to the end, and whether every episode must stay within the
/// tip's stopping distance along its path; `level` adds overrides to every case.
struct Bounds {
    max_share: f64,
    max_episode_m: f64,
    within_braking: bool,
    level: &'static [&'static str],
}

/// Issue 13's bounds at velocity level.
const VELOCITY: Bounds = Bounds {
    max_share: MAX_OFF_SHARE,
    max_episode_m: MAX_EPISODE_M,
    within_braking: true,
    level: &[],
};

/// At acceleration level with pivot's defaults (the feedback on the command's velocity,
/// K_a = 100/s), issue 27's bounds: at most 2 % of the moving periods off direction and
/// every episode within the stopping bound. Measured: 1.66 % and 1.59 % on the halves,
/// worst episode 0.59 mm, none beyond the bound. With K_a = 30/s 3.7–4.4 % and one case
/// beyond (0.18 mm over); with the paper's feedback on the measured velocity 38 % and 107
/// cases (`PIVOT_RANDOM_SET='controller.velocity_feedback="measured"'`).
const ACCELERATION: Bounds = Bounds {
    max_share: 0.02,
    max_episode_m: MAX_EPISODE_M,
    within_braking: true,
    level: &["controller.level=\"acceleration\""],
};

fn family(seed: u64, range: std::ops::Range<u64>, duration_s: f64, bounds: Bounds) {
    let max_episode_m = bounds.max_episode_m;
    let bases = Base::both();
    let (mut failures, mut moving, mut off, mut worst) = (Vec::new(), 0, 0, (0.0f64, 0));
    let mut cases = 0;
    // `PIVOT_PATH_MODE=paper` runs the family with the paper's controller (no synchronized
    // stop, an infeasible tip released, the RCM error unfiltered) for the before/after
    // comparison; it is expected to fail the bounds.
    let paper = std::env::var("PIVOT_PATH_MODE").is_ok_and(|m| m == "paper");
    let (mut stopped_cases, mut off_after_stop) = (0, 0);
    let mut per_case: Vec<(usize, usize, u64)> = Vec::new();
    let (mut moving_cmd, mut off_cmd, mut worst_held) = (0, 0, 0.0f64);
    // Cases that ran to the end with an episode over the 1 mm goal.
    let mut over_goal: Vec<String> = Vec::new();
    // Cases that ran to the end with an episode beyond its allowance (`Tip::beyond_braking`).
    let mut beyond: Vec<String> = Vec::new();
    for i in range {
        let mut c = case_with(&bases, seed, i, duration_s, OPTIONS);
        c.overrides
            .extend(bounds.level.iter().map(|s| s.to_string()));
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
        // Experiments: more overrides for every case, `;`-separated.
        if let Ok(extra) = std::env::var("PIVOT_RANDOM_SET") {
            c.overrides
                .extend(extra.split(';').filter(|s| !s.is_empty()).map(String::from));
        }
        if paper {
            c.overrides
                .push("controller.synchronized_stop=false".into());
            c.overrides
                .push("controller.tip_infeasible=\"release\"".into());
            c.overrides.push("controller.rcm_error_filter_s=0".into());
            c.overrides.push(UNCAPPED.into());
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
        let period = scene.period_s();
        let tip = recompute(
            &out.trace.twist_cmd,
            &out.trace.twist_ach,
            period,
            &braking_of(&scene, &out.trace),
        );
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
        if held && tip.worst_episode_m > max_episode_m && !paper {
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
            if tip.worst_episode_m > GOAL_EPISODE_M {
                over_goal.push(format!("{i} ({:.2} mm)", tip.worst_episode_m * 1e3));
            }
            // The tip is the second task: while the RCM is lost (`on_rcm_lost = "warn"`
            // runs on) it is not what the stopping distance bounds.
            if tip.beyond_braking > 0 && out.summary.rcm.lost.is_empty() {
                beyond.push(format!(
                    "{i} ({} episodes, {:.3} mm over)",
                    tip.beyond_braking,
                    tip.worst_beyond_m * 1e3
                ));
                if !paper && bounds.within_braking {
                    failures.push(format!(
                        "case {i}: {} episode(s) drift up to {:.3} mm further than 1 mm or the \
                         tip's stopping distance along its path\n  {}",
                        tip.beyond_braking,
                        tip.worst_beyond_m * 1e3,
                        reproduce()
                    ));
                }
            }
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
    println!(
        "cases that ran to the end with an episode over 1 mm: {} [{}]",
        over_goal.len(),
        over_goal.join(", ")
    );
    println!(
        "cases with an episode beyond max(1 mm, the stopping distance along the path): {} [{}]",
        beyond.len(),
        beyond.join(", ")
    );
    assert!(
        failures.is_empty(),
        "{} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(
        share <= bounds.max_share,
        "{off} of {moving} moving periods off direction"
    );
}

#[test]
fn the_tip_keeps_its_direction_on_random_scenes_first_half() {
    family(13, 0..260, 0.6, VELOCITY);
}

#[test]
fn the_tip_keeps_its_direction_on_random_scenes_second_half() {
    family(13, 260..520, 0.6, VELOCITY);
}

/// The same scenes at acceleration level, on both plants.
#[test]
fn the_tip_keeps_its_direction_at_acceleration_level_first_half() {
    family(13, 0..260, 0.6, ACCELERATION);
}

#[test]
fn the_tip_keeps_its_direction_at_acceleration_level_second_half() {
    family(13, 260..520, 0.6, ACCELERATION);
}

/// The large family for the note: `PIVOT_RANDOM_CASES` cases (default 1,000) of 2 s.
#[test]
#[ignore]
fn the_tip_keeps_its_direction_on_many_random_scenes() {
    let count = std::env::var("PIVOT_RANDOM_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let bounds = Bounds {
        max_share: 0.01,
        max_episode_m: MAX_EPISODE_MANY_M,
        ..VELOCITY
    };
    family(1300, 0..count, 2.0, bounds);
}

/// One case of a family, with `extra` overrides: its tip figures from the trace.
fn one_case(seed: u64, i: u64, duration_s: f64, extra: &[&str]) -> Tip {
    let bases = Base::both();
    let mut c = case_with(&bases, seed, i, duration_s, OPTIONS);
    c.overrides.extend(extra.iter().map(|s| s.to_string()));
    let scene = Scene::load(&bases[c.base].path, &c.overrides).expect("a valid generated scene");
    let out = run(&scene, RunOptions::default()).expect("the run");
    assert!(out.summary.stop_kind.is_none(), "case {i} stopped");
    assert!(common::first_crossing(&scene, &out.trace).is_none());
    recompute(
        &out.trace.twist_cmd,
        &out.trace.twist_ach,
        scene.period_s(),
        &braking_of(&scene, &out.trace),
    )
}

fn braking_of<'a>(scene: &Scene, trace: &'a pivot_twin::record::trace::Trace) -> Braking<'a> {
    Braking {
        dq: &trace.dq_cmd,
        acceleration_max: scene.limits.iter().map(|l| l.acceleration_max).collect(),
    }
}

/// The regression cases below pin defects found before the tip's stopping distance was
/// capped; the cap (which slows the tip before a turn) would hide them, so they run
/// without it.
const UNCAPPED: &str = "controller.tip_stop_distance_m=0";

/// Case 17 of the first half (a helix turning the tip at 0.3 rad/s, a 6-row tip task
/// that fits at no scale): measured in plain rad/s, the command closest to the ray kept
/// the turn and sent the tip 120° off its direction, 3.5 mm sideways; with the angular
/// rows weighed by 1 cm the tip keeps its direction.
#[test]
fn an_unrealizable_turning_tip_is_brought_closest_in_m_s_not_rad_s() {
    let weighed = one_case(13, 17, 0.6, &[UNCAPPED]);
    let plain = one_case(
        13,
        17,
        0.6,
        &[UNCAPPED, "controller.tip_angular_weight_m=1"],
    );
    assert!(
        weighed.worst_episode_m < 0.5e-3 && plain.worst_episode_m > 3e-3,
        "{} mm weighed, {} mm in rad/s",
        weighed.worst_episode_m * 1e3,
        plain.worst_episode_m * 1e3
    );
}

/// Case 206 of the first half (the physics plant, 1e-4 rad encoder noise and quantum, a
/// narrow acceleration window): the noise fed back at K_p = 10/s asked for more correction each
/// period than the window leaves, and the tip was off direction in most moving periods;
/// the filtered RCM error keeps it on its path.
#[test]
fn encoder_noise_fed_back_unfiltered_pushes_the_tip_off_its_path() {
    let filtered = one_case(13, 206, 0.6, &[UNCAPPED]);
    let raw = one_case(13, 206, 0.6, &[UNCAPPED, "controller.rcm_error_filter_s=0"]);
    let share = |t: &Tip| t.off as f64 / t.moving.max(1) as f64;
    assert!(
        share(&raw) > 0.3 && share(&filtered) < 0.1 * share(&raw),
        "off direction: {} of {} filtered, {} of {} raw",
        filtered.off,
        filtered.moving,
        raw.off,
        raw.moving
    );
}

/// Case 499 of the second half (a 14 mm figure-eight in 1.6 s, every joint at 0.46 rad/s²):
/// the command turned faster than the joints could turn the tip, and the tip, moving at
/// the full commanded speed into each turn, drifted 2.6 mm off its direction. With its
/// stopping distance capped it is slowed before the turns.
#[test]
fn a_tip_too_fast_to_turn_is_slowed_before_the_turn() {
    let capped = one_case(13, 499, 0.6, &[]);
    let free = one_case(13, 499, 0.6, &[UNCAPPED]);
    assert!(
        capped.worst_episode_m < 0.5e-3 && free.worst_episode_m > 2e-3,
        "{} mm capped, {} mm without the cap",
        capped.worst_episode_m * 1e3,
        free.worst_episode_m * 1e3
    );
}

/// Case 284 of the large family (a helix withdrawing along the shaft at 0.12 m/s, every
/// joint at 0.34 rad/s²): the insertion bound's envelope at the range's 0.2 m/s² was
/// steeper than the joints could brake, the tip fit at no scale at the bound and drifted
/// 30 mm sideways. Braked at what the joints give together, the episode stays under
/// 6.5 mm (6.2 mm with the depth held at its envelope's edge as a level above the tip;
/// the rest is the helix turning faster than the joints can turn the tip).
#[test]
fn the_insertion_bound_is_braked_no_harder_than_the_joints_can() {
    let tip = one_case(1300, 284, 2.0, &[UNCAPPED]);
    assert!(
        tip.worst_episode_m < 6.5e-3,
        "{} mm sideways",
        tip.worst_episode_m * 1e3
    );
}

/// Case 408 of the 1,000-case family (gen3-6dof-translation on the physics plant, four
/// joints held to 0.01–0.07 rad/s or narrow ranges): the RCM task could be met only
/// through a nearly singular direction of the two free joints, and the exact LP took the
/// scale it found there, 12 % of a 9 µm correction for 0.17 rad/s on both, so the shaft
/// slid 7 cm along the port and the tip drifted 58 mm off its command. An LP answer that
/// moves the task by less than the damping threshold per unit of joint motion is now left
/// to the damped greedy answer: the tip barely moves.
#[test]
fn the_lp_does_not_buy_the_rcm_a_sliver_through_a_singular_direction() {
    let tip = one_case(1300, 408, 2.0, &[]);
    assert!(
        tip.worst_episode_m < 1e-4 && tip.moving < 100,
        "{} moving periods, worst episode {} m",
        tip.moving,
        tip.worst_episode_m
    );
}
