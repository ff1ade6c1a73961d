//! Regression tests of the hard limits and the port, each named after what it pins down:
//! starts on a bound read through real encoders, the insertion range, RCM loss as an
//! event, and the non-finite guard.

use std::path::{Path, PathBuf};

use pivot_twin::run::rcm_watch::StopKind;
use pivot_twin::{run, RunOptions, RunResult, Scene};

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name)
}

fn run_with(name: &str, sets: &[&str]) -> (Scene, RunResult) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(&scene_path(name), &sets).unwrap();
    let result = run(&scene, RunOptions::default()).unwrap();
    (scene, result)
}

/// Issue 12, case 1: joint 1 starts exactly on its lower bound, read through a noisy
/// encoder on the physics plant. The command used to start at the reading (−4.5e-6 rad)
/// and stay beyond the bound for thousands of periods at acceleration level.
#[test]
fn start_on_a_bound_read_through_a_noisy_encoder_is_never_commanded_beyond_it() {
    let (scene, r) = run_with(
        "paper-acceleration.toml",
        &[
            "duration_s=2",
            "limits.joints.joint_1.position=[0.0, 0.35]",
            "encoder.noise_rad=1e-5",
        ],
    );
    assert_eq!(crate::common::first_crossing(&scene, &r.trace), None);
    assert_eq!(r.summary.violations.position, 0);
    // The first command starts on the bound, not at the reading.
    assert!(r.trace.q_cmd[0] >= 0.0, "q_cmd = {}", r.trace.q_cmd[0]);
}

/// Issue 12, case 1 at velocity level: a start 3e-5 rad inside the bound read through a
/// 1e-4 rad encoder quantum (reads 0, outside). The box used to be formed at the reading
/// and crossed: 0.03 rad/s in the first period, 30 rad/s² against a 9.2 rad/s² limit.
#[test]
fn start_near_a_bound_read_through_a_coarse_encoder_has_no_acceleration_spike() {
    let (scene, r) = run_with(
        "paper-velocity.toml",
        &[
            "duration_s=2",
            "robot.initial_q[0]=3e-5",
            "limits.joints.joint_1.position=[3e-5, 0.423]",
            "encoder.quantum_rad=1e-4",
        ],
    );
    assert_eq!(crate::common::first_crossing(&scene, &r.trace), None);
    let limit = &scene.limits[0];
    let first_acc = r.trace.dq_cmd[0].abs() / scene.period_s();
    assert!(first_acc <= limit.acceleration_max, "{first_acc} rad/s²");
    assert_eq!(r.summary.violations.acceleration, 0);
}

/// A 4 s helix on the ideal plant advancing `pitch_m` along the shaft per 2 s lap.
fn helix_along_the_shaft(pitch_m: f64) -> Vec<String> {
    [
        "duration_s=4",
        "plant=\"ideal\"",
        "input={ kind = \"helix\" }",
        "input.radius_m=0.02",
        // The old name of input.lap_s, still accepted (scenes/README.md, "Renamed keys").
        "input.period_s=2.0",
        "input.ramp_s=0.2",
        &format!("input.pitch_m={pitch_m}"),
    ]
    .map(String::from)
    .to_vec()
}

/// Issue 12, case 2: a helix along the shaft withdraws the instrument (and, reversed,
/// pushes it in) far beyond the shaft; the insertion depth stays within its range, is held
/// at the bound for a while, and lateral motion goes on meanwhile.
#[test]
fn withdrawing_or_pushing_in_stops_at_the_insertion_range() {
    for pitch in [-0.3, 0.3] {
        let sets = helix_along_the_shaft(pitch);
        let scene = Scene::load(&scene_path("paper-velocity.toml"), &sets).unwrap();
        let r = run(&scene, RunOptions::default()).unwrap();
        let range = scene.controller.insertion.unwrap();
        let s = &r.summary;
        assert!(s.completed, "{:?}", s.stopped);
        assert!(
            s.insertion.min_m >= range.min_m - 1e-6 && s.insertion.max_m <= range.max_m + 1e-6,
            "pitch {pitch}: depth {}..{} against {:?}",
            s.insertion.min_m,
            s.insertion.max_m,
            range
        );
        // It did reach the bound (within 5 mm: the joint limits scale the tip task down on
        // the way, so the envelope is approached more slowly), and was held there.
        let reached = if pitch < 0.0 {
            s.insertion.min_m - range.min_m
        } else {
            range.max_m - s.insertion.max_m
        };
        assert!(
            reached < 5e-3,
            "pitch {pitch}: {reached} m short of the bound"
        );
        assert!(
            s.insertion.periods_at_bound > 100,
            "{}",
            s.insertion.periods_at_bound
        );
        // While held at the bound the tip still moves sideways.
        let lateral = (0..r.trace.len())
            .filter(|&k| r.trace.insertion_limited[k])
            .map(|k| {
                let v = r.trace.twist_ach[k].fixed_rows::<3>(0).into_owned();
                (v - scene.port_axis * v.dot(&scene.port_axis)).norm()
            })
            .fold(0.0, f64::max);
        assert!(lateral > 0.01, "lateral speed at the bound {lateral} m/s");
        assert_eq!(crate::common::first_crossing(&scene, &r.trace), None);
        assert!(s.rcm.model_max_m < 1e-3, "RCM {}", s.rcm.model_max_m);
    }
}

/// Without the range (the old behaviour) the same withdrawal pulls the tip out of the
/// port: the test above can fail.
#[test]
fn without_the_range_the_same_withdrawal_leaves_the_port() {
    let sets = helix_along_the_shaft(-0.3);
    let mut scene = Scene::load(&scene_path("paper-velocity.toml"), &sets).unwrap();
    scene.controller.insertion = None;
    let r = run(&scene, RunOptions::default()).unwrap();
    assert!(
        r.summary.insertion.min_m < 0.01,
        "{}",
        r.summary.insertion.min_m
    );
}

/// Issue 12, case 3: an RCM error above the alarm is an event in the log and the summary,
/// and with `on_rcm_lost = "stop"` (the default) the robot is brought to rest and the run
/// ends there, not completed.
#[test]
fn an_rcm_error_above_the_alarm_is_an_event_and_stops_the_robot() {
    // An alarm below what the controller holds on this run after settling (about 10 µm).
    let (scene, r) = run_with(
        "paper-velocity.toml",
        &["duration_s=3", "controller.rcm_alarm_m=5e-6"],
    );
    let s = &r.summary;
    assert!(!s.completed);
    assert_eq!(s.stop_kind, Some(StopKind::RcmLost));
    // A start at the port is watched from its first period: no settling time is blind.
    let first = s.rcm.lost.first().expect("a lost event");
    assert!(first.max_m > 5e-6, "{first:?}");
    assert_eq!(s.rcm.converged_by_s, 0.0);
    // At rest at the end, with no limit crossed on the way.
    let n = r.trace.joints;
    let last = &r.trace.dq_cmd[(r.trace.len() - 1) * n..];
    assert!(last.iter().all(|v| v.abs() < 1e-4), "{last:?}");
    assert_eq!(crate::common::first_crossing(&scene, &r.trace), None);
    // Every flagged period is inside a reported event, and the other way round.
    let flagged = r.trace.rcm_lost.iter().filter(|&&l| l).count();
    assert_eq!(flagged, s.rcm.lost_periods);
    assert!(flagged > 0);

    // With "warn" the run goes on to the end and reports the same first event.
    let (_, w) = run_with(
        "paper-velocity.toml",
        &[
            "duration_s=3",
            "controller.rcm_alarm_m=5e-6",
            "controller.on_rcm_lost=\"warn\"",
        ],
    );
    assert!(w.summary.completed);
    assert_eq!(w.summary.rcm.lost[0].start_s, first.start_s);
}

/// A registered trocar 5 mm off the shaft with a slow arm: the RCM task is scaled from
/// the first period. While the error closes inside its convergence envelope that is a
/// short period, counted and reported, not a loss. An arm too slow to close it is lost as
/// soon as its shortfall, held while it stops, would carry the error past the envelope:
/// within its first periods, long before the envelope itself comes down.
#[test]
fn a_scaled_rcm_task_at_the_start_is_a_loss_only_when_it_falls_behind() {
    let base = Scene::load(&scene_path("paper-velocity.toml"), &[]).unwrap();
    let side = base.port_axis.cross(&nalgebra::Vector3::z()).normalize();
    let p = base.trocar.coords + side * 5e-3;
    let trocar = format!(
        "trocar={{ position_m = [{:?}, {:?}, {:?}] }}",
        p.x, p.y, p.z
    );
    let run_at = |a: &str| {
        run_with(
            "paper-velocity.toml",
            &[
                "duration_s=1.5",
                "plant=\"ideal\"",
                a,
                &trocar,
                "controller.on_rcm_lost=\"warn\"",
            ],
        )
    };
    let (scene, r) = run_at("limits.acceleration_rad_s2=0.5");
    let s = &r.summary;
    assert!(
        s.scaling.scaled_periods[0] > 0,
        "the RCM task was never scaled"
    );
    assert!(
        s.rcm.short_periods > 0 && s.rcm.lost.is_empty(),
        "{:?}",
        s.rcm
    );
    assert!((s.rcm.initial_error_m - 5e-3).abs() < 1e-4);
    assert!(s.rcm.converged_by_s > scene.rcm_watch.settling_s);

    let (scene, slow) = run_at("limits.acceleration_rad_s2=0.005");
    let first = slow
        .summary
        .rcm
        .lost
        .first()
        .expect("a loss for the slow arm");
    assert!(first.start_s < 0.05, "{first:?}");
    assert!(
        first.max_m < scene.rcm_watch.threshold_m(first.start_s),
        "{first:?}"
    );
}

/// Issue 12, case 703 of the large family: at acceleration level a helix withdrawing at
/// 0.15 m/s with angular input, joint 5 in a narrow range. The insertion range held the
/// commanded twist, but the tip task fit at no scale for 20 periods, and the command
/// closest to it weighed the insertion row like any other: the depth ran 4.5 mm past the
/// range's 20 mm bound (RCM held). The insertion component now weighs 100× in the tip
/// task's rows while the range binds.
#[test]
fn an_infeasible_tip_task_at_the_insertion_bound_keeps_the_range() {
    let (scene, r) = run_with(
        "paper-velocity.toml",
        &[
            "duration_s=2",
            "plant=\"ideal\"",
            "controller.level=\"acceleration\"",
            "controller.on_rcm_lost=\"warn\"",
            "controller.period_s=0.0007563871905818002",
            "limits.joints.joint_5.position=[-0.2799946180567967, 0.1392339571758225]",
            "trocar.insertion_depth_m=0.09988960360296162",
            "input={ kind = \"helix\" }",
            "input.radius_m=0.016109656182706506",
            "input.lap_s=1.6373819250902009",
            "input.ramp_s=0.03198927746759587",
            "input.pitch_m=-0.24498218600556063",
            "input.angular_rad_s=[0.18488339889686617, 0.029098241437730765, -0.08364482599176579]",
        ],
    );
    let range = scene.controller.insertion.unwrap();
    let s = &r.summary;
    let infeasible = r
        .trace
        .status
        .iter()
        .filter(|t| t[1] == pivot_sns::TaskStatus::Infeasible)
        .count();
    assert!(infeasible > 0, "the tip task never became infeasible");
    assert!(
        s.insertion.min_m >= range.min_m - 1e-4,
        "depth {} m, {} m past the bound",
        s.insertion.min_m,
        range.min_m - s.insertion.min_m
    );
}

/// Issue 12, case 606 of the large family (with the default `on_rcm_lost = "stop"`): at
/// acceleration level, five joints with speed limits of 0.012–0.06 rad/s; the RCM task is
/// short from the first periods, and zeroing the tip command did not stop the arm: joints
/// saturated at their acceleration bounds drove the shaft into the port at 0.5 m/s
/// (model RCM error 100 mm, depth at the shaft's end). The stop now brakes as the on-path
/// e-stop does. (The loss needs the paper's feedback on the measured velocity: with
/// pivot's defaults the RCM holds, `case_606_holds_the_port_with_the_feedback_on_the_command`.)
#[test]
fn the_rcm_loss_stop_at_acceleration_level_brakes_instead_of_driving_on() {
    let (scene, r) = run_606("stop", PAPER_FEEDBACK);
    let range = scene.controller.insertion.unwrap();
    let s = &r.summary;
    assert_eq!(s.stop_kind, Some(StopKind::RcmLost), "{:?}", s.stopped);
    assert!(
        s.insertion.max_m <= range.max_m && s.insertion.min_m >= range.min_m,
        "depth {}–{} m",
        s.insertion.min_m,
        s.insertion.max_m
    );
    assert!(s.rcm.model_max_m < 1e-3, "RCM {} m", s.rcm.model_max_m);
}

/// Case 606 as the family ran it, with `on_rcm_lost = "warn"`: the arm goes on after the
/// loss, and the same drive along the shaft is now an insertion runaway, braked as an
/// e-stop (the tip fitting at no scale, faster along the shaft than the range's envelope).
#[test]
fn an_insertion_runaway_at_acceleration_level_is_braked_as_an_estop() {
    let (scene, r) = run_606("warn", PAPER_FEEDBACK);
    let range = scene.controller.insertion.unwrap();
    let s = &r.summary;
    assert!(s.completed, "{:?}", s.stopped);
    assert!(!s.estop.events.is_empty());
    assert!(
        s.insertion.max_m <= range.max_m && s.insertion.min_m >= range.min_m,
        "depth {}–{} m",
        s.insertion.min_m,
        s.insertion.max_m
    );
}

/// The acceleration level's tasks with the feedback on the measured joint velocity, as
/// the paper writes them.
const PAPER_FEEDBACK: &[&str] = &["controller.velocity_feedback=\"measured\""];

/// Case 606 with pivot's defaults (the feedback on the command's velocity, K_a = 100/s):
/// the RCM task is short in most periods but the port holds (model error 35 µm), the
/// depth stays within 0.1 mm of its start and the run completes.
#[test]
fn case_606_holds_the_port_with_the_feedback_on_the_command() {
    let (_, r) = run_606("stop", &[]);
    let s = &r.summary;
    assert!(s.completed && s.rcm.lost.is_empty(), "{:?}", s.stopped);
    assert!(s.rcm.model_max_m < 1e-4, "RCM {} m", s.rcm.model_max_m);
    assert!(s.insertion.max_m - s.insertion.min_m < 1e-4);
}

fn run_606(on_rcm_lost: &str, extra: &[&str]) -> (Scene, RunResult) {
    let policy = format!("controller.on_rcm_lost=\"{on_rcm_lost}\"");
    let mut sets = vec![policy.as_str()];
    sets.extend_from_slice(extra);
    sets.extend_from_slice(&[
        "duration_s=2",
        "plant=\"physics\"",
        "controller.level=\"acceleration\"",
        "controller.period_s=0.0007221699919930063",
        "limits.acceleration_rad_s2=23.332441107417374",
        "limits.joints.joint_1.position=[-0.28721706108560396,0.0]",
        "limits.joints.joint_1.velocity=0.03589038794369802",
        "limits.joints.joint_1.acceleration=0.06988901303946875",
        "limits.joints.joint_3.position=[-0.3201785486481098,9.582893797986615e-5]",
        "limits.joints.joint_3.velocity=0.012158735623023543",
        "limits.joints.joint_5.position=[-0.487308292041009,0.0]",
        "limits.joints.joint_5.velocity=0.060971151811601274",
        "limits.joints.joint_6.position=[0.9,1.3535572292036404]",
        "limits.joints.joint_6.velocity=0.024093057374377128",
        "limits.joints.wrist_pitch_joint.position=[-0.24732322344511357,0.3892140109318527]",
        "limits.joints.wrist_pitch_joint.velocity=0.03806437308003122",
        "trocar.insertion_depth_m=0.09429718157123472",
        "encoder.quantum_rad=1e-5",
        "encoder.delay=true",
        "encoder.seed=413",
        "input={kind=\"figure-eight\"}",
        "input.radius_m=0.01691818543618679",
        "input.lap_s=4.510636171986944",
        "input.ramp_s=0.046418832909487215",
        "controller.translation_only=true",
    ]);
    run_with("paper-velocity.toml", &sets)
}

/// Campaign `paper-velocity-trocar`, case 69: joints 7 and wrist pitch start on bounds;
/// the tip task needed the exact LP, whose answer met the rows keeping the RCM task only
/// to the simplex's pivot tolerance (1.4e-9 against a residual tolerance of 1e-9). The RCM
/// task at full scale, its error 1e-16 m, was reported `conflict`, counted as lost, and
/// the run stopped. The LP's answer is now polished onto its equality rows.
#[test]
fn an_lp_answer_within_pivot_tolerance_does_not_lose_the_rcm() {
    let (_, r) = run_with(
        "paper-velocity.toml",
        &[
            "assert=[]",
            "duration_s=2",
            "plant=\"ideal\"",
            "input.ramp_s=0.3",
            "trocar.insertion_depth_m=0.12000000340396295",
            "limits.joints.wrist_pitch_joint.position=[0.0, 0.20176398994803277]",
            "limits.joints.wrist_pitch_joint.velocity=0.16883359032206702",
            "limits.joints.wrist_pitch_joint.acceleration=1.2471756907169365",
            "limits.joints.joint_3.position=[-0.24998264218655514, 0.38723659347862777]",
            "limits.joints.joint_3.velocity=0.1295248083367032",
            "limits.joints.joint_3.acceleration=4.340554180565603",
            "limits.joints.joint_7.position=[-0.41918327315292053, 0.0]",
            "limits.joints.joint_7.velocity=0.26726604116823116",
            "limits.joints.joint_7.acceleration=3.0983309725902957",
            "input.kind=\"circle\"",
            "input.radius_m=0.012412827552547023",
            "input.lap_s=6.674143068574335",
        ],
    );
    let s = &r.summary;
    assert!(s.completed, "{:?}", s.stopped);
    assert!(s.rcm.lost.is_empty(), "{:?}", s.rcm.lost);
    assert_eq!(s.scaling.conflict_periods[0], 0);
}

/// Issue 12, case 4: huge gains or input sizes overflow to NaN inside the solve; the run
/// stops at that period, says so, and records nothing non-finite. (A path radius or tip
/// gain of 1e308 is refused at load since issue 14; a recorded twist is not bounded.)
#[test]
fn a_non_finite_value_stops_the_run_at_its_period() {
    for set in ["input.radius_m=1e308", "controller.tip_gain=1e308"] {
        let err = Scene::load(&scene_path("paper-velocity.toml"), &[set.to_string()]);
        assert!(err.is_err(), "{set} is accepted");
    }
    let twists = std::env::temp_dir().join(format!("pivot-huge-twist-{}.csv", std::process::id()));
    std::fs::write(
        &twists,
        "t_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,0\n0.5,1e308,1e308,0,0,0,0\n1,1e308,0,1e308,0,0,0\n",
    )
    .unwrap();
    let input = format!(
        "input={{ kind = \"csv\", file = {:?} }}",
        twists.display().to_string()
    );
    // With the default "stop" policy a 1e308 input is scaled down whole and stays finite;
    // sliding subtracts its insertion part (inf − inf).
    for tip_infeasible in ["\"closest\"", "\"release\""] {
        let policy = format!("controller.tip_infeasible={tip_infeasible}");
        let set = &input;
        let (_, r) = run_with(
            "paper-velocity.toml",
            &[
                "duration_s=1",
                set,
                "controller.on_rcm_lost=\"warn\"",
                &policy,
            ],
        );
        let s = &r.summary;
        assert!(!s.completed, "{set}");
        assert_eq!(
            s.stop_kind,
            Some(StopKind::NonFinite),
            "{set}: {:?}",
            s.stopped
        );
        assert!(
            s.stopped.as_ref().unwrap().contains("period"),
            "{:?}",
            s.stopped
        );
        assert!(r.trace.q_cmd.iter().all(|v| v.is_finite()));
        assert!(r.trace.dq_cmd.iter().all(|v| v.is_finite()));
        assert!(s.violations.position + s.violations.velocity == 0);
    }
    let _ = std::fs::remove_file(&twists);
}

/// The plant's speeds against the limits, said plainly: the summary's largest true speed
/// share is the trace's own (recomputed from `dq_true`), and a run whose true speeds pass
/// (1 + tolerance) × a limit is counted in `measured_violations.velocity`.
#[test]
fn the_plants_true_speeds_are_reported_as_shares_of_their_limits() {
    let (scene, r) = run_with(
        "paper-velocity.toml",
        &["duration_s=2", "limits.joints.joint_1.velocity=0.05"],
    );
    let tr = &r.trace;
    let n = tr.joints;
    let mut worst = (0.0f64, 0);
    for k in 0..tr.len() {
        for (j, l) in scene.limits.iter().enumerate() {
            let share = tr.dq_true[k * n + j].abs() / l.velocity_max;
            if share > worst.0 {
                worst = (share, j);
            }
        }
    }
    let m = r
        .summary
        .measured_violations
        .as_ref()
        .expect("a physics run");
    assert_eq!(m.max_speed_share, worst.0);
    assert_eq!(m.max_speed_share_joint, worst.1);
    let over = m.max_speed_share > 1.0 + m.velocity_tolerance;
    assert_eq!(
        over,
        m.velocity > 0,
        "{} against {}",
        m.max_speed_share,
        m.velocity
    );
}
