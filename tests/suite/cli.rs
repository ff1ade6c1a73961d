//! End-to-end tests of the `pivot` binary: output formats checked against the libraries
//! and published figures, and bad input refused with exit code 2 and a message naming it.

use std::path::PathBuf;
use std::process::Output;

use crate::common::{pivot, root};
use pivot_sns::{Solver, Task};
use pivot_testkit::Rng;
use serde_json::Value;

fn robot(name: &str) -> String {
    root()
        .join("assets/robots")
        .join(name)
        .display()
        .to_string()
}

fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pivot-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn stdout_lines(out: &Output) -> Vec<Value> {
    assert!(
        out.status.success(),
        "pivot failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone())
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect()
}

fn refused(out: &Output, needles: &[&str]) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    for n in needles {
        assert!(err.contains(n), "message lacks {n:?}: {err}");
    }
    assert!(out.stdout.is_empty(), "nothing may be printed on refusal");
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn kinematics_prints_pose_and_jacobian_of_the_published_arm() {
    let urdf = robot("gen3_7dof.urdf");
    let out = pivot(&[
        "kinematics",
        "--urdf",
        &urdf,
        "--base",
        "base_link",
        "--tip",
        "end_effector_link",
        "--q",
        "0,0,0,0,0,0,0",
    ]);
    let line = &stdout_lines(&out)[0];
    let t: Vec<Vec<f64>> = line["T"].as_array().unwrap().iter().map(numbers).collect();
    assert_eq!(t.len(), 4);
    // docs/ROBOTS.md: at q = 0 the end effector is at (0, -0.02486, 1.18738).
    assert!(
        (t[0][3] - 0.0).abs() < 1e-4
            && (t[1][3] + 0.02486).abs() < 1e-4
            && (t[2][3] - 1.18738).abs() < 1e-4,
        "{t:?}"
    );
    assert_eq!(t[3], vec![0.0, 0.0, 0.0, 1.0]);
    let j: Vec<Vec<f64>> = line["J"].as_array().unwrap().iter().map(numbers).collect();
    assert_eq!((j.len(), j[0].len()), (6, 7));
    // Joint 1 turns about the base z axis (flipped by the roll of π): angular row 5 = −1.
    assert!((j[5][0] + 1.0).abs() < 1e-12, "{:?}", j[5]);
}

#[test]
fn kinematics_point_and_q_file_agree_with_the_library() {
    let urdf = robot("gen3_7dof_instrument.urdf");
    let chain =
        pivot_kinematics::Chain::from_urdf_file(&urdf, "base_link", "shaft_end_link").unwrap();
    let mut rng = Rng::seeded(4);
    let qs: Vec<Vec<f64>> = (0..5)
        .map(|_| (0..chain.dof()).map(|_| rng.uniform(-1.0, 1.0)).collect())
        .collect();
    let text: String = qs
        .iter()
        .map(|q| serde_json::to_string(q).unwrap() + "\n")
        .collect();
    let file = temp_file("q.jsonl", &format!("{text}\n"));
    let out = pivot(&[
        "kinematics",
        "--urdf",
        &urdf,
        "--base",
        "base_link",
        "--tip",
        "shaft_end_link",
        "--point",
        "0,0,-0.1",
        "--q-file",
        file.to_str().unwrap(),
    ]);
    let lines = stdout_lines(&out);
    assert_eq!(lines.len(), 5);
    let mut data = chain.new_data();
    let point = nalgebra::Point3::new(0.0, 0.0, -0.1);
    let mut jac = nalgebra::Matrix6xX::zeros(chain.dof());
    for (q, line) in qs.iter().zip(&lines) {
        chain.forward_kinematics(q, &mut data).unwrap();
        let p = data.point_position(chain.tip(), &point);
        let t = line["T"].as_array().unwrap();
        for i in 0..3 {
            assert_eq!(
                numbers(&t[i])[3],
                p[i],
                "translation is the point's position, to the last bit"
            );
        }
        chain.point_jacobian(&data, chain.tip(), &point, &mut jac);
        for (r, row) in line["J"].as_array().unwrap().iter().enumerate() {
            assert_eq!(numbers(row), jac.row(r).iter().copied().collect::<Vec<_>>());
        }
    }
}

#[test]
fn kinematics_refuses_bad_arguments_with_exit_code_2() {
    let urdf = robot("gen3_7dof.urdf");
    let base = ["kinematics", "--urdf", urdf.as_str(), "--base", "base_link"];
    let with = |extra: &[&str]| pivot(&[&base[..], extra].concat());
    refused(
        &with(&["--tip", "end_effector_link", "--q", "0,0,0"]),
        &["3 joint positions", "7 joints"],
    );
    refused(
        &with(&["--tip", "end_effector_link", "--q", "0,0,zero,0,0,0,0"]),
        &["--q", "entry 3", "zero"],
    );
    refused(
        &with(&["--tip", "gripper", "--q", "0"]),
        &["gripper", "gen3_7dof.urdf"],
    );
    refused(
        &with(&[
            "--tip",
            "end_effector_link",
            "--point",
            "1,2",
            "--q",
            "0,0,0,0,0,0,0",
        ]),
        &["--point"],
    );
    refused(&with(&["--q", "0"]), &["--tip"]);
    refused(
        &pivot(&[
            "kinematics",
            "--urdf",
            "/no/such.urdf",
            "--base",
            "a",
            "--tip",
            "b",
            "--q",
            "0",
        ]),
        &["/no/such.urdf"],
    );
    let bad = temp_file("bad.jsonl", "[0,0,0,0,0,0,0]\n[0,0,\"x\"]\n");
    let out = with(&[
        "--tip",
        "end_effector_link",
        "--q-file",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.jsonl:2"), "{err}");
    // The good first line was already printed: work before the fault is not lost.
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
}

#[test]
fn solve_prints_what_the_solver_computes() {
    let mut rng = Rng::seeded(8);
    let mut problems = Vec::new();
    let mut expected = Vec::new();
    let mut solver = Solver::default();
    for k in 0..40 {
        let p = rng.stack_problem(9, &[2, 6], [0.1, 1.0, 5.0, 20.0][k % 4]);
        let tasks: Vec<Value> = p
            .jacobians
            .iter()
            .zip(&p.targets)
            .map(|(j, dx)| {
                let rows: Vec<Vec<f64>> = (0..j.nrows())
                    .map(|r| j.row(r).iter().copied().collect())
                    .collect();
                serde_json::json!({"J": rows, "dx": dx.as_slice()})
            })
            .collect();
        problems.push(serde_json::json!({"id": format!("p{k}"), "n": 9, "lo": p.lo, "hi": p.hi, "tasks": tasks, "note": "ignored"}));
        let stack: Vec<Task> = p
            .jacobians
            .iter()
            .zip(&p.targets)
            .map(|(j, dx)| Task::new(j, dx))
            .collect();
        expected.push(solver.solve(&stack, &p.lo, &p.hi).unwrap().clone());
    }
    let file = temp_file(
        "problems.json",
        &serde_json::json!({ "problems": problems }).to_string(),
    );
    let lines = stdout_lines(&pivot(&["solve", file.to_str().unwrap()]));
    assert_eq!(lines.len(), 40);
    let mut statuses = std::collections::BTreeSet::new();
    for (k, (line, want)) in lines.iter().zip(&expected).enumerate() {
        assert_eq!(line["id"], format!("p{k}"));
        assert_eq!(
            numbers(&line["dq"]),
            want.dq.iter().copied().collect::<Vec<_>>()
        );
        assert_eq!(
            numbers(&line["scales"]),
            want.tasks.iter().map(|t| t.scale).collect::<Vec<_>>()
        );
        assert_eq!(
            numbers(&line["residual"]),
            want.tasks.iter().map(|t| t.residual).collect::<Vec<_>>()
        );
        let status: Vec<&str> = line["status"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap())
            .collect();
        assert_eq!(
            status,
            want.tasks
                .iter()
                .map(|t| t.status.name())
                .collect::<Vec<_>>()
        );
        statuses.extend(status.iter().map(|s| s.to_string()));
        let sat: Vec<usize> = line["saturated"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(sat, want.saturated);
    }
    assert!(
        statuses.contains("met") && statuses.contains("scaled"),
        "{statuses:?}"
    );
}

#[test]
fn solve_scales_a_hand_checked_problem() {
    // max s: dq0 = 0.5 s, dq1 + dq2 = 3 s with |dq| ≤ 1 → s = 2/3.
    let file = temp_file(
        "hand.json",
        r#"{"problems": [{"id": 1, "n": 3, "lo": [-1, -1, -1], "hi": [1, 1, 1],
            "tasks": [{"J": [[1, 0, 0], [0, 1, 1]], "dx": [0.5, 3]}]}]}"#,
    );
    let line = &stdout_lines(&pivot(&["solve", file.to_str().unwrap()]))[0];
    let s = numbers(&line["scales"])[0];
    assert!((s - 2.0 / 3.0).abs() < 1e-12, "{line}");
    assert_eq!(line["status"][0], "scaled");
    let dq = numbers(&line["dq"]);
    assert!(
        (dq[0] - 1.0 / 3.0).abs() < 1e-12
            && (dq[1] - 1.0).abs() < 1e-12
            && (dq[2] - 1.0).abs() < 1e-12
    );
}

#[test]
fn solve_refuses_bad_files_naming_problem_and_field() {
    let case = |name: &str, text: &str, needles: &[&str]| {
        let file = temp_file(name, text);
        refused(&pivot(&["solve", file.to_str().unwrap()]), needles);
    };
    let good = r#"{"id": "ok", "n": 2, "lo": [-1, -1], "hi": [1, 1], "tasks": [{"J": [[1, 0]], "dx": [0.1]}]}"#;
    case(
        "syntax.json",
        "{\"problems\": [",
        &["syntax.json:1:", "not valid JSON"],
    );
    case("noproblems.json", "{}", &["\"problems\""]);
    case(
        "short.json",
        &format!(
            r#"{{"problems": [{good}, {{"id": "p2", "n": 2, "lo": [-1], "hi": [1, 1], "tasks": []}}]}}"#
        ),
        &["\"p2\"", "lo", "1 entries, expected 2"],
    );
    case(
        "row.json",
        r#"{"problems": [{"id": "r", "n": 2, "lo": [-1, -1], "hi": [1, 1], "tasks": [{"J": [[1, 0, 0]], "dx": [0.1]}]}]}"#,
        &["\"r\"", "tasks[0].J[0]", "expected 2"],
    );
    case(
        "dx.json",
        r#"{"problems": [{"id": "d", "n": 2, "lo": [-1, -1], "hi": [1, 1], "tasks": [{"J": [[1, 0]], "dx": [null]}]}]}"#,
        &["\"d\"", "tasks[0].dx", "null"],
    );
    case(
        "crossed.json",
        r#"{"problems": [{"id": "c", "n": 2, "lo": [-1, 2], "hi": [1, 1], "tasks": []}]}"#,
        &["\"c\"", "lo[1]"],
    );
    case(
        "n.json",
        r#"{"problems": [{"id": "z", "n": 0, "lo": [], "hi": [], "tasks": []}]}"#,
        &["\"z\"", "n"],
    );
    refused(
        &pivot(&["solve", "/no/such/file.json"]),
        &["/no/such/file.json"],
    );
}

/// Every value at the edge of floating point: the solver must not answer `null` or claim
/// `met` for an answer it could not compute.
#[test]
fn solve_never_prints_null_or_met_for_an_overflowing_problem() {
    let big = 1e308;
    let problem = serde_json::json!({"problems": [{"id": "huge", "n": 3,
        "lo": [-big, -big, -big], "hi": [big, big, big],
        "tasks": [{"J": [[big, big, big]], "dx": [big]}]}]});
    let path = temp_file("huge.json", &problem.to_string());
    let out = pivot(&["solve", path.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(!text.contains("null"), "{text}");
    if out.status.success() {
        let line: Value = serde_json::from_str(text.trim()).unwrap();
        assert_ne!(line["status"][0], "met", "{text}");
    } else {
        refused(&out, &["huge", "not finite"]);
    }
}

/// A run that overflows to NaN stops at that period with exit code 4, a summary that says
/// so, and a log with nothing non-finite in it.
#[test]
fn a_run_that_meets_a_non_finite_value_exits_4() {
    let dir = std::env::temp_dir().join(format!("pivot-cli-nonfinite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A path radius of 1e308 m is refused at load now; a recorded twist is not bounded.
    let twists = dir.join("huge.csv");
    std::fs::write(
        &twists,
        "t_s,vx,vy,vz,wx,wy,wz\n0,0,0,0,0,0,0\n0.5,1e308,1e308,0,0,0,0\n1.5,1e308,1e308,0,0,0,0\n",
    )
    .unwrap();
    let input = format!(
        "input={{ kind = \"csv\", file = {:?} }}",
        twists.display().to_string()
    );
    let scene = root().join("scenes/paper-velocity.toml");
    let out = pivot(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "-q",
        "--set",
        "duration_s=1.5",
        "--set",
        "plant=\"ideal\"",
        "--set",
        &input,
        "--set",
        "controller.on_rcm_lost=\"warn\"",
        // Sliding removes the insertion part of the 1e308 twist (inf − inf); with the
        // default "stop" the whole twist is scaled down and stays finite.
        "--set",
        "controller.tip_infeasible=\"closest\"",
    ]);
    assert_eq!(
        out.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    assert_eq!(summary["stop_kind"], "non-finite");
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let rows = log.lines().count() - 1;
    assert_eq!(rows as u64, summary["steps"].as_u64().unwrap());
    for bad in ["NaN", "inf"] {
        assert!(!log.contains(bad), "the log holds {bad}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `"n": 3.0` is a whole number; a BOM before the JSON is skipped as in every input.
#[test]
fn solve_takes_a_whole_float_and_a_byte_order_mark() {
    let text = "\u{feff}{\"problems\": [{\"id\": \"f\", \"n\": 2.0, \"lo\": [-1, -1], \"hi\": [1, 1], \"tasks\": [{\"J\": [[1, 0]], \"dx\": [0.5]}]}]}";
    let path = temp_file("float-n.json", text);
    let lines = stdout_lines(&pivot(&["solve", path.to_str().unwrap()]));
    assert_eq!(lines[0]["dq"][0], 0.5);
    let path = temp_file("huge-n.json", &text.replace("2.0", "1e12"));
    refused(
        &pivot(&["solve", path.to_str().unwrap()]),
        &["n", "whole number"],
    );
}
