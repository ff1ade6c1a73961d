//! The bundled Gen3 URDFs against Kinova's own xacro macros, read independently
//! (`kinova_reference.py`: Python's XML reader and numpy, not our generator or urdf-rs):
//! every link's mass, centre of mass and inertia tensor equal to the digit, the joints'
//! axes, limits and origins, and the generalized gravity forces of `ArmDynamics` at 20
//! seeded poses per arm equal to a numpy computation from the manufacturer's values.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use nalgebra::Vector3;
use pivot_kinematics::RobotDescription;
use pivot_physics::ArmDynamics;
use pivot_testkit::Rng;
use serde_json::Value;

const GRAVITY_Z: f64 = -9.81;

fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs the independent reader on `xacro` with `poses`; the test fails loudly when
/// Python or numpy is missing (`.ci/run` installs numpy; locally `pip install numpy`).
fn kinova_reference(xacro: &Path, poses: &[Vec<f64>], right_angles: bool) -> Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/suite/kinova_reference.py");
    let mut child = Command::new("python3")
        .arg(&script)
        .arg(xacro)
        .arg(GRAVITY_Z.to_string())
        .args(right_angles.then_some("--right-angles"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs (the Gen3 reference reader needs Python 3 with numpy)");
    let text: String = poses
        .iter()
        .map(|q| q.iter().map(|v| format!("{v:e} ")).collect::<String>() + "\n")
        .collect();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "kinova_reference.py failed (pip install numpy?): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn number(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn poses(robot: &RobotDescription, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng::seeded(seed);
    (0..20)
        .map(|_| {
            robot
                .chain
                .joints()
                .iter()
                .map(|j| rng.uniform(j.lower.max(-3.0), j.upper.min(3.0)))
                .collect()
        })
        .collect()
}

/// Masses, centres of mass and inertia tensors: equal, not close (the same decimals).
fn assert_inertials_equal(robot: &RobotDescription, reference: &Value, urdf: &str) {
    let links = reference["links"].as_object().unwrap();
    for (name, want) in links {
        let link = robot.links.iter().find(|l| &l.name == name);
        let got = link
            .and_then(|l| l.inertial.as_ref())
            .unwrap_or_else(|| panic!("{urdf}: link {name} has no inertial"));
        assert_eq!(got.mass_kg, number(&want["mass"]), "{urdf}: {name} mass");
        for k in 0..3 {
            assert_eq!(
                got.com[k],
                number(&want["com"][k]),
                "{urdf}: {name} com[{k}]"
            );
            for c in 0..3 {
                let w = number(&want["inertia"][k][c]);
                assert_eq!(got.inertia[(k, c)], w, "{urdf}: {name} inertia[{k}][{c}]");
            }
        }
    }
}

/// Axes and limits equal; the chain's joints are the xacro's moving joints in order.
fn assert_joints_equal(robot: &RobotDescription, reference: &Value, urdf: &str) {
    let moving: Vec<&Value> = reference["joints"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|j| j["type"] != "fixed")
        .collect();
    let joints = robot.chain.joints();
    assert_eq!(joints.len(), moving.len(), "{urdf}: joint count");
    for (got, want) in joints.iter().zip(moving) {
        assert_eq!(got.name, want["name"].as_str().unwrap(), "{urdf}");
        let axis = Vector3::from_iterator(want["axis"].as_array().unwrap().iter().map(number));
        assert_eq!(got.axis.into_inner(), axis, "{urdf}: {} axis", got.name);
        let limit = &want["limit"];
        assert_eq!(
            got.velocity,
            number(&limit["velocity"]),
            "{urdf}: {}",
            got.name
        );
        assert_eq!(got.effort, number(&limit["effort"]), "{urdf}: {}", got.name);
        if want["type"] == "revolute" {
            assert_eq!(got.lower, number(&limit["lower"]), "{urdf}: {}", got.name);
            assert_eq!(got.upper, number(&limit["upper"]), "{urdf}: {}", got.name);
        } else {
            assert!(got.lower == f64::NEG_INFINITY && got.upper == f64::INFINITY);
        }
    }
}

fn check_arm(urdf: &str, xacro: &str, seed: u64) {
    let root = repository();
    let robot = RobotDescription::from_urdf_file(
        root.join("assets/robots").join(urdf),
        "base_link",
        "end_effector_link",
    )
    .unwrap();
    let poses = poses(&robot, seed);
    let xacro = root.join("assets/robots/kinova-gen3").join(xacro);
    // Kinova's angles as written (rounded right angles, up to 7.3e-6 rad off), and as the
    // exact right angles our URDFs write: the second must agree to rounding.
    for (right_angles, tolerance) in [(false, 2e-4), (true, 1e-11)] {
        let reference = kinova_reference(&xacro, &poses, right_angles);
        assert_inertials_equal(&robot, &reference, urdf);
        assert_joints_equal(&robot, &reference, urdf);
        let worst = worst_gravity_error(&robot, &poses, &reference, tolerance, urdf);
        eprintln!(
            "{urdf}: gravity forces within {worst:.2e} N m of Kinova's at 20 poses \
             (right angles exact: {right_angles})"
        );
    }
}

/// The largest |g_pivot − g_Kinova| over the poses and joints; each within
/// `tolerance` (N m) + 2e-5 of the torque.
fn worst_gravity_error(
    robot: &RobotDescription,
    poses: &[Vec<f64>],
    reference: &Value,
    tolerance: f64,
    urdf: &str,
) -> f64 {
    let mut dynamics = ArmDynamics::new(robot, Vector3::new(0.0, 0.0, GRAVITY_Z));
    let zero = vec![0.0; robot.chain.dof()];
    let mut worst = 0.0f64;
    for (q, want) in poses.iter().zip(reference["gravity"].as_array().unwrap()) {
        dynamics.evaluate(q, &zero).unwrap();
        for (c, got) in dynamics.gravity_forces().iter().enumerate() {
            let w = number(&want[c]);
            let error = (got - w).abs();
            let bound = tolerance * (1.0 + w.abs());
            assert!(
                error <= bound,
                "{urdf}: q = {q:?}, joint {c}: {got} N m, Kinova's {w} N m (±{bound:e})"
            );
            worst = worst.max(error);
        }
    }
    worst
}

#[test]
fn the_7dof_gen3_has_kinovas_inertials_limits_and_gravity_torques() {
    check_arm("gen3_7dof.urdf", "7dof/gen3_macro.xacro", 29);
}

#[test]
fn the_6dof_gen3_has_kinovas_inertials_limits_and_gravity_torques() {
    check_arm("gen3_6dof.urdf", "6dof/gen3_macro.xacro", 30);
}

/// The instrument-carrying robots share the bare arms' links to the digit.
#[test]
fn the_tool_carrying_gen3s_keep_kinovas_arm_links() {
    let root = repository();
    for (urdf, xacro, tip) in [
        (
            "gen3_7dof_instrument.urdf",
            "7dof/gen3_macro.xacro",
            "tool_tip_link",
        ),
        (
            "gen3_6dof_rod.urdf",
            "6dof/gen3_macro.xacro",
            "tool_tip_link",
        ),
    ] {
        let robot = RobotDescription::from_urdf_file(
            root.join("assets/robots").join(urdf),
            "base_link",
            tip,
        )
        .unwrap();
        let xacro = root.join("assets/robots/kinova-gen3").join(xacro);
        let reference = kinova_reference(&xacro, &[], false);
        assert_inertials_equal(&robot, &reference, urdf);
    }
}
