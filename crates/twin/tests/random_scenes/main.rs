//! Hard limits and the port on seeded random valid scenes (see `generator`): for every
//! period of every case, checked from the trace independently of the summary's counts,
//! - no commanded position, speed or acceleration beyond its limit (by more than 1e-9);
//! - the insertion depth inside its range (the large family counts and prints the cases
//!   where it is not instead of failing them);
//! - no non-finite value;
//! - every period with the model RCM error above the alarm (after the settling time)
//!   inside a reported `rcm.lost` event;
//! - the run either completes or stops because the RCM was lost (never a controller
//!   error or a non-finite value).
//!
//! CI runs a few hundred short cases; `cargo test --release -p pivot-twin --test
//! random_scenes -- --ignored --nocapture` runs the large family and prints the figures
//! for the note. `PIVOT_CASES=path` also writes each case's overrides, one JSON array a
//! line, to replay them through `pivot run`; `PIVOT_RANDOM_SET='key=value;…'` adds
//! overrides to every case (e.g. `physics.arm="joint-space"`).

#[path = "../common/mod.rs"]
mod common;
mod generator;
mod path_keeping;

use std::io::Write;

use generator::{case, case_with, Base, Case, Options};
use pivot_twin::run::rcm_watch::StopKind;
use pivot_twin::{run, RunOptions, RunResult, Scene};

/// The insertion depth may pass its bound by at most this (m): the depth is the model's
/// at the measured state, so encoder noise moves it by micrometres.
const INSERTION_TOLERANCE_M: f64 = 1e-4;

/// What one case showed.
struct Outcome {
    periods: usize,
    rcm_events: usize,
    /// Largest model RCM error from the settling time on (m).
    rcm_after_settling_m: f64,
    stopped_rcm: bool,
    /// An RCM-loss stop in a run whose model RCM error stayed under half the alarm from
    /// start to rest (a false stop). A stop predicted from a short RCM task whose error
    /// then keeps growing in the stop was no false alarm, even if it stayed under half the
    /// alarm when the loss was called.
    false_stop: bool,
    /// Stopped for an RCM loss in the first period.
    stopped_at_start: bool,
    /// The rule before issue 26 (the RCM task not met in any period, or the error above
    /// the alarm after 0.5 s) would have stopped the case (with `on_rcm_lost = "stop"`).
    old_rule_stop: bool,
    insertion: InsertionBeyond,
}

/// How far the insertion depth passed its range (m; 0: never), while the RCM was lost (a
/// reported event) and otherwise, and when it first did.
#[derive(Default)]
struct InsertionBeyond {
    while_lost_m: f64,
    otherwise_m: f64,
    first: Option<f64>,
}

fn check(bases: &[Base], c: &Case) -> Result<Outcome, String> {
    let base = &bases[c.base];
    let scene = Scene::load(&base.path, &c.overrides)
        .map_err(|e| format!("a generated scene was refused: {e}"))?;
    let RunResult { summary, trace } =
        run(&scene, RunOptions::default()).map_err(|e| format!("run failed: {e}"))?;
    match summary.stop_kind {
        None | Some(StopKind::RcmLost) => {}
        Some(k) => return Err(format!("stopped ({k:?}): {:?}", summary.stopped)),
    }
    if let Some(crossing) = common::first_crossing(&scene, &trace) {
        return Err(crossing);
    }
    let n = trace.joints;
    let mut insertion = InsertionBeyond::default();
    for k in 0..trace.len() {
        let depth = trace.insertion_depth_m[k];
        if let Some(r) = scene.controller.insertion {
            let beyond = (r.min_m - depth).max(depth - r.max_m);
            if beyond > INSERTION_TOLERANCE_M {
                let slot = match trace.rcm_lost[k] {
                    true => &mut insertion.while_lost_m,
                    false => &mut insertion.otherwise_m,
                };
                *slot = slot.max(beyond);
                insertion.first.get_or_insert(trace.t_s[k]);
            }
        }
        let e = trace.rcm_error_m[k];
        let finite = e.is_finite()
            && depth.is_finite()
            && trace.twist_ach[k].iter().all(|v| v.is_finite())
            && trace.dq_lo[k * n..(k + 1) * n]
                .iter()
                .all(|v| v.is_finite())
            && trace.dq_hi[k * n..(k + 1) * n]
                .iter()
                .all(|v| v.is_finite());
        if !finite {
            return Err(format!(
                "non-finite trace value at t = {:.4} s",
                trace.t_s[k]
            ));
        }
        let w = &scene.rcm_watch;
        if trace.t_s[k] >= w.converged_by_s() && e > w.alarm_m {
            let tk = trace.t_s[k];
            let covered = summary
                .rcm
                .lost
                .iter()
                .any(|ev| ev.start_s <= tk && ev.end_s.is_none_or(|end| tk <= end));
            if !covered {
                return Err(format!(
                    "RCM error {e} m above the alarm at t = {tk:.4} s outside every rcm.lost event"
                ));
            }
        }
    }
    let w = &scene.rcm_watch;
    let first_event = summary.rcm.lost.first();
    let stopped_rcm = summary.stop_kind == Some(StopKind::RcmLost);
    let old_rule = (0..trace.len()).any(|k| {
        trace.status[k][0] != pivot_sns::TaskStatus::Met
            || (trace.t_s[k] >= 0.5 && trace.rcm_error_m[k] > w.alarm_m)
    });
    Ok(Outcome {
        false_stop: stopped_rcm && summary.rcm.model_max_m < 0.5 * w.alarm_m,
        stopped_at_start: stopped_rcm && first_event.is_some_and(|e| e.start_s == 0.0),
        old_rule_stop: old_rule && w.on_lost == pivot_twin::run::rcm_watch::OnRcmLost::Stop,
        periods: trace.len(),
        rcm_events: summary.rcm.lost.len(),
        rcm_after_settling_m: summary.rcm.after_settling_max_m,
        stopped_rcm,
        insertion,
    })
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Runs cases `range` of the family and fails naming every failing case with the command
/// that reproduces it.
/// `strict_insertion`: a depth beyond its range fails the case (otherwise it is counted
/// and printed: the large family's acceleration-level cases where the tip task is
/// infeasible and the arm coasts, which the stop on the path of issue 13 addresses).
fn family(seed: u64, range: std::ops::Range<u64>, duration_s: f64, strict_insertion: bool) {
    let bases = Base::both();
    let mut dump = std::env::var_os("PIVOT_CASES").map(|p| {
        std::io::BufWriter::new(std::fs::File::create(p).expect("PIVOT_CASES is writable"))
    });
    let (mut failures, mut outcomes) = (Vec::new(), Vec::new());
    // `PIVOT_RANDOM_ONLY=3,17` runs just those cases of the family.
    let only: Option<Vec<u64>> = std::env::var("PIVOT_RANDOM_ONLY")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect());
    for i in range {
        if only.as_ref().is_some_and(|o| !o.contains(&i)) {
            continue;
        }
        let mut c = case(&bases, seed, i, duration_s);
        // Experiments: more overrides for every case, `;`-separated (as path_keeping's).
        if let Ok(extra) = std::env::var("PIVOT_RANDOM_SET") {
            c.overrides
                .extend(extra.split(';').filter(|s| !s.is_empty()).map(String::from));
        }
        if let Some(w) = dump.as_mut() {
            let scene = bases[c.base].path.display().to_string();
            let line = serde_json::json!({"case": i, "scene": scene, "set": c.overrides});
            writeln!(w, "{line}").unwrap();
        }
        let result = check(&bases, &c).and_then(|o| match o.insertion.first {
            Some(t) if !strict_insertion => {
                println!(
                    "case {i}: insertion depth beyond its range from t = {t:.4} s, by {:.3e} m (RCM lost) / {:.3e} m (RCM held)",
                    o.insertion.while_lost_m, o.insertion.otherwise_m
                );
                Ok(o)
            }
            Some(t) if strict_insertion => Err(format!(
                "insertion depth beyond its range by {:.3e} m from t = {t:.4} s",
                o.insertion.while_lost_m.max(o.insertion.otherwise_m)
            )),
            _ => Ok(o),
        });
        let replay = || {
            let sets: Vec<String> = c.overrides.iter().map(|o| format!("--set '{o}'")).collect();
            format!(
                "pivot run {} {}",
                bases[c.base].path.display(),
                sets.join(" ")
            )
        };
        match result {
            Ok(o) => {
                if o.false_stop || o.stopped_at_start {
                    failures.push(format!(
                        "case {i}: an RCM-loss stop {} (false stop)\n  {}",
                        if o.stopped_at_start {
                            "at t = 0"
                        } else {
                            "with the error under half the alarm"
                        },
                        replay()
                    ));
                }
                outcomes.push(o);
            }
            Err(e) => failures.push(format!("case {i}: {e}\n  {}", replay())),
        }
    }
    let mut after: Vec<f64> = outcomes.iter().map(|o| o.rcm_after_settling_m).collect();
    after.sort_by(f64::total_cmp);
    for (label, of) in [
        (
            "while the RCM was lost",
            (|o: &Outcome| o.insertion.while_lost_m) as fn(&Outcome) -> f64,
        ),
        ("with the RCM held", |o: &Outcome| o.insertion.otherwise_m),
    ] {
        let beyond: Vec<f64> = outcomes.iter().map(of).filter(|&b| b > 0.0).collect();
        println!(
            "seed {seed}: {} cases with the insertion depth beyond its range {label}, by at most {:.3e} m",
            beyond.len(),
            beyond.iter().copied().fold(0.0, f64::max)
        );
    }
    if !after.is_empty() {
        println!(
            "seed {seed}: {} cases passed, {} failed; {} periods; {} with RCM events ({} stopped on them); \
             model RCM error after settling per case: max {:.3e} m, p99 {:.3e} m, median {:.3e} m",
            outcomes.len(),
            failures.len(),
            outcomes.iter().map(|o| o.periods).sum::<usize>(),
            outcomes.iter().filter(|o| o.rcm_events > 0).count(),
            outcomes.iter().filter(|o| o.stopped_rcm).count(),
            after[after.len() - 1],
            percentile(&after, 99.0),
            percentile(&after, 50.0),
        );
    }
    let count = |f: fn(&Outcome) -> bool| outcomes.iter().filter(|o| f(o)).count();
    println!(
        "seed {seed}: stopped for an RCM loss: {} of {} ({} at t = 0, {} with the error under half the alarm throughout); \
         the rule before issue 26 would have stopped {}",
        count(|o| o.stopped_rcm),
        outcomes.len(),
        count(|o| o.stopped_at_start),
        count(|o| o.false_stop),
        count(|o| o.old_rule_stop),
    );
    assert!(
        failures.is_empty(),
        "{} of the cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn limits_and_port_hold_on_random_scenes_first_half() {
    family(12, 0..150, 0.8, true);
}

#[test]
fn limits_and_port_hold_on_random_scenes_second_half() {
    family(12, 150..300, 0.8, true);
}

/// The large family for the note (about 1,500 cases of 2 s); strict about the insertion
/// range since issue 12's last cases (375, 606, 703) were fixed.
#[test]
#[ignore]
fn limits_and_port_hold_on_many_random_scenes() {
    let count = std::env::var("PIVOT_RANDOM_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1500);
    family(1200, 0..count, 2.0, true);
}

/// A case of the large family as it was found: drawn before some starts were moved off
/// the port, so without that draw.
fn as_found(bases: &[Base], seed: u64, index: u64) -> Case {
    let options = Options {
        off_port: false,
        ..Options::default()
    };
    case_with(bases, seed, index, 2.0, options)
}

/// Case 666 of the large family on the joint-space arm (acceleration level, T = 0.52 ms):
/// a link driven into the cannula met it as an infinite mass, Rapier separated them with
/// a 37 kN impulse, and fed back to the wrist's light joints it made the arm diverge to a
/// non-finite state in a few steps. The contact forces fed back are now capped at each
/// motor's largest force; the case keeps its limits and its port.
#[test]
fn a_link_driven_into_the_cannula_does_not_blow_up_the_joint_space_arm() {
    let bases = Base::both();
    let mut c = as_found(&bases, 1200, 666);
    c.overrides.push("physics.arm=\"joint-space\"".into());
    if let Err(e) = check(&bases, &c) {
        panic!("case 666 on the joint-space arm: {e}");
    }
}

/// Case 404 of the large family (gen3-6dof-translation, joint 1 braking at 0.65 rad/s²,
/// joint 4 in a 0.11 rad range): when the synchronized stop's bounds left the RCM task
/// short, the period used to be solved in the hard box; for 360 periods joint 4 ran on
/// towards its limit alone, the RCM was lost all the same, and in the stop that followed
/// the model RCM error reached 17.6 mm and the insertion left its range by 20 mm. Such a
/// period is now solved in the hard box with the tip's command at zero (the tip gives way
/// to the RCM), so nothing drives joint 4 on, and the depth is held at its envelope.
#[test]
fn the_synchronized_stop_holds_when_it_leaves_the_rcm_short() {
    let bases = Base::both();
    let c = as_found(&bases, 1200, 404);
    match check(&bases, &c) {
        Ok(o) => assert!(
            o.rcm_after_settling_m < 1e-3,
            "case 404: model RCM error {} m after settling",
            o.rcm_after_settling_m
        ),
        Err(e) => panic!("case 404: {e}"),
    }
}
