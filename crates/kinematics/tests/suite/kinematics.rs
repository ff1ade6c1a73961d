//! Kinematics checked against independent references: the published q = 0 poses,
//! Kinova's classic DH table, central finite differences, and closed forms.

use nalgebra::{DMatrix, Matrix3, Matrix6xX, Point3, Vector3};
use pivot_kinematics::{Chain, ChainData, KinematicsError, LinkId};
use pivot_testkit::Rng;

fn robot(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/robots")
        .join(name)
}

struct Model {
    file: &'static str,
    tip: &'static str,
}

const MODELS: [Model; 4] = [
    Model {
        file: "gen3_7dof.urdf",
        tip: "end_effector_link",
    },
    Model {
        file: "gen3_6dof.urdf",
        tip: "end_effector_link",
    },
    Model {
        file: "gen3_7dof_instrument.urdf",
        tip: "tool_tip_link",
    },
    Model {
        file: "gen3_6dof_rod.urdf",
        tip: "tool_tip_link",
    },
];

fn load(file: &str, tip: &str) -> Chain {
    Chain::from_urdf_file(robot(file), "base_link", tip).unwrap()
}

/// Random joint positions inside the limits (continuous joints in [−π, π]).
fn random_q(chain: &Chain, rng: &mut Rng) -> Vec<f64> {
    chain
        .joints()
        .iter()
        .map(|j| {
            rng.uniform(
                j.lower.max(-std::f64::consts::PI),
                j.upper.min(std::f64::consts::PI),
            )
        })
        .collect()
}

fn tip_position(
    chain: &Chain,
    data: &mut ChainData,
    q: &[f64],
    link: LinkId,
    point: &Point3<f64>,
) -> Vector3<f64> {
    chain.forward_kinematics(q, data).unwrap();
    data.point_position(link, point).coords
}

#[test]
fn q_zero_end_effector_positions_match_robots_md() {
    for (file, want) in [
        ("gen3_7dof.urdf", Vector3::new(0.0, -0.02486, 1.18738)),
        ("gen3_6dof.urdf", Vector3::new(0.0, 0.00135, 1.17663)),
    ] {
        let chain = load(file, "end_effector_link");
        let mut data = chain.new_data();
        let q = vec![0.0; chain.dof()];
        let got = tip_position(&chain, &mut data, &q, chain.tip(), &Point3::origin());
        assert!((got - want).amax() < 1e-4, "{file}: {got:?} vs {want:?}");
    }
}

#[test]
fn bundled_models_have_the_published_joints() {
    let seven = load("gen3_7dof_instrument.urdf", "tool_tip_link");
    let names: Vec<&str> = seven.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "joint_1",
            "joint_2",
            "joint_3",
            "joint_4",
            "joint_5",
            "joint_6",
            "joint_7",
            "wrist_pitch_joint",
            "wrist_yaw_joint"
        ]
    );
    let j = seven.joints();
    assert!(
        j[0].lower.is_infinite() && j[2].upper.is_infinite(),
        "joint_1 and joint_3 are continuous"
    );
    assert_eq!((j[1].lower, j[1].upper), (-2.24, 2.24));
    assert_eq!(j[3].upper, 2.57);
    assert_eq!(j[5].upper, 2.09);
    assert_eq!(j[0].velocity, 1.3963);
    assert_eq!(j[6].velocity, 1.2218);
    for frame in [
        "shaft_start_link",
        "shaft_end_link",
        "tool_tip_link",
        "end_effector_link",
    ] {
        assert!(seven.link(frame).is_some(), "{frame} missing");
    }
    let six = load("gen3_6dof_rod.urdf", "tool_tip_link");
    assert_eq!(six.dof(), 6);
    assert_eq!(six.joints()[2].upper, 2.57);
    assert!(six.joints()[3].upper.is_infinite());
}

/// Kinova's user-guide DH table (classic DH after a fixed Rx(π)); the guide rounds its
/// lengths, so it agrees with the exact URDF figures to about half a millimetre.
#[test]
fn gen3_7dof_matches_the_user_guide_dh_table() {
    use std::f64::consts::PI;
    let chain = load("gen3_7dof.urdf", "end_effector_link");
    let mut data = chain.new_data();
    let rows = [
        (PI / 2.0, -0.2848, 0.0),
        (PI / 2.0, -0.0118, PI),
        (PI / 2.0, -0.4208, PI),
        (PI / 2.0, -0.0128, PI),
        (PI / 2.0, -0.3143, PI),
        (PI / 2.0, 0.0, PI),
        (PI, -0.1674, PI),
    ];
    let mut rng = Rng::seeded(11);
    for _ in 0..100 {
        let q = random_q(&chain, &mut rng);
        let mut t = nalgebra::Matrix4::<f64>::identity();
        t.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&nalgebra::Rotation3::from_euler_angles(PI, 0.0, 0.0).into_inner());
        for (i, &(alpha, d, offset)) in rows.iter().enumerate() {
            let (st, ct) = (q[i] + offset).sin_cos();
            let (sa, ca) = f64::sin_cos(alpha);
            let a = nalgebra::Matrix4::new(
                ct,
                -st * ca,
                st * sa,
                0.0,
                st,
                ct * ca,
                -ct * sa,
                0.0,
                0.0,
                sa,
                ca,
                d,
                0.0,
                0.0,
                0.0,
                1.0,
            );
            t *= a;
        }
        let dh = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        let ours = tip_position(&chain, &mut data, &q, chain.tip(), &Point3::origin());
        assert!(
            (dh - ours).norm() < 1e-3,
            "q = {q:?}: DH {dh:?} vs URDF {ours:?}"
        );
    }
}

/// Angular velocity from the finite-difference rotation derivative: ω× = Ṙ Rᵀ.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

fn finite_difference_jacobian(
    chain: &Chain,
    q: &[f64],
    link: LinkId,
    point: &Point3<f64>,
) -> DMatrix<f64> {
    let h = 1e-6;
    let n = chain.dof();
    let mut data = chain.new_data();
    chain.forward_kinematics(q, &mut data).unwrap();
    let r0 = *data.link_pose(link).rotation.matrix();
    let mut jac = DMatrix::zeros(6, n);
    for j in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[j] += h;
        qm[j] -= h;
        chain.forward_kinematics(&qp, &mut data).unwrap();
        let (pp, rp) = (
            data.point_position(link, point).coords,
            *data.link_pose(link).rotation.matrix(),
        );
        chain.forward_kinematics(&qm, &mut data).unwrap();
        let (pm, rm) = (
            data.point_position(link, point).coords,
            *data.link_pose(link).rotation.matrix(),
        );
        let v = (pp - pm) / (2.0 * h);
        let w = vee(&((rp - rm) / (2.0 * h) * r0.transpose()));
        for r in 0..3 {
            jac[(r, j)] = v[r];
            jac[(r + 3, j)] = w[r];
        }
    }
    jac
}

fn analytic_jacobian(
    chain: &Chain,
    q: &[f64],
    link: LinkId,
    point: &Point3<f64>,
) -> Matrix6xX<f64> {
    let mut data = chain.new_data();
    chain.forward_kinematics(q, &mut data).unwrap();
    let mut jac = Matrix6xX::zeros(chain.dof());
    chain.point_jacobian(&data, link, point, &mut jac);
    jac
}

#[test]
fn every_jacobian_matches_central_differences_at_random_configurations() {
    for (m, model) in MODELS.iter().enumerate() {
        let chain = load(model.file, model.tip);
        let mut rng = Rng::seeded(100 + m as u64);
        for case in 0..120 {
            let q = random_q(&chain, &mut rng);
            // The tip, and a random point on a random link of the chain.
            let link = if case % 2 == 0 {
                chain.tip()
            } else {
                LinkId(rng.below(chain.link_names().len()))
            };
            let point = Point3::new(
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
            );
            let fd = finite_difference_jacobian(&chain, &q, link, &point);
            let an = analytic_jacobian(&chain, &q, link, &point);
            let err = (DMatrix::from_iterator(6, chain.dof(), an.iter().copied()) - &fd).amax();
            assert!(
                err < 1e-6,
                "{} link {} case {case}: |J − J_fd| = {err:e}",
                model.file,
                chain.link_names()[link.0]
            );
        }
    }
}

#[test]
fn bias_acceleration_matches_finite_differences_of_j_times_qdot() {
    let h = 1e-6;
    for (m, model) in MODELS.iter().enumerate() {
        let chain = load(model.file, model.tip);
        let mut data = chain.new_data();
        let mut rng = Rng::seeded(200 + m as u64);
        for case in 0..100 {
            let q = random_q(&chain, &mut rng);
            let dq: Vec<f64> = (0..chain.dof()).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let link = if case % 2 == 0 {
                chain.tip()
            } else {
                LinkId(rng.below(chain.link_names().len()))
            };
            let point = Point3::new(
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
            );
            let step = |sign: f64| -> Vec<f64> {
                q.iter().zip(&dq).map(|(q, d)| q + sign * h * d).collect()
            };
            let dqv = nalgebra::DVector::from_column_slice(&dq);
            let jp = analytic_jacobian(&chain, &step(1.0), link, &point) * &dqv;
            let jm = analytic_jacobian(&chain, &step(-1.0), link, &point) * &dqv;
            let fd = (jp - jm) / (2.0 * h);
            chain.forward_kinematics(&q, &mut data).unwrap();
            let bias = chain
                .point_bias_acceleration(&data, link, &point, &dq)
                .unwrap();
            let err = (nalgebra::DVector::from_column_slice(bias.as_slice()) - fd).amax();
            assert!(
                err < 1e-6,
                "{} case {case}: |J̇q̇ − fd| = {err:e}",
                model.file
            );
        }
    }
}

#[test]
fn chains_through_fixed_joints_keep_every_frame() {
    let chain = load("gen3_7dof_instrument.urdf", "tool_tip_link");
    // 9 moving joints, 4 fixed ones (flange, mount, shaft, tip): 14 links.
    assert_eq!(chain.dof(), 9);
    assert_eq!(chain.link_names().len(), 14);
    let mut data = chain.new_data();
    let q = vec![0.0; 9];
    chain.forward_kinematics(&q, &mut data).unwrap();
    let ee = data
        .link_pose(chain.link("end_effector_link").unwrap())
        .translation
        .vector;
    let start = data
        .link_pose(chain.link("shaft_start_link").unwrap())
        .translation
        .vector;
    let end = data
        .link_pose(chain.link("shaft_end_link").unwrap())
        .translation
        .vector;
    let tip = data.link_pose(chain.tip()).translation.vector;
    // At q = 0 the arm stands straight up, so the instrument continues along +z.
    assert!(
        (start - ee - Vector3::new(0.0, 0.0, 0.05)).amax() < 1e-9,
        "{:?}",
        start - ee
    );
    assert!((end - start - Vector3::new(0.0, 0.0, 0.40)).amax() < 1e-9);
    assert!((tip - end - Vector3::new(0.0, 0.0, 0.019)).amax() < 1e-9);
    // A fixed joint at the tip changes nothing in the moving part of the Jacobian: the
    // tool tip's Jacobian equals that of the same point taken on wrist_yaw_link.
    let on_yaw = analytic_jacobian(
        &chain,
        &q,
        chain.link("wrist_yaw_link").unwrap(),
        &Point3::new(0.0, 0.0, 0.010),
    );
    let on_tip = analytic_jacobian(&chain, &q, chain.tip(), &Point3::origin());
    assert!((on_yaw - on_tip).amax() < 1e-12);
    // The shaft links are moved by the seven arm joints only.
    assert_eq!(chain.dofs_moving(chain.link("shaft_end_link").unwrap()), 7);
    // A sub-chain that starts and ends inside the robot.
    let sub = Chain::from_urdf_file(
        robot("gen3_7dof_instrument.urdf"),
        "half_arm_2_link",
        "shaft_end_link",
    )
    .unwrap();
    assert_eq!(sub.dof(), 4);
    assert_eq!(sub.joints()[0].name, "joint_4");
}

#[test]
fn prismatic_joint_matches_closed_form() {
    let urdf = r#"<robot name="slider">
      <link name="base"/><link name="carriage"/><link name="arm"/><link name="tip"/>
      <joint name="rail" type="prismatic"><parent link="base"/><child link="carriage"/>
        <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="1 0 0"/>
        <limit lower="-0.5" upper="0.5" effort="10" velocity="0.3"/></joint>
      <joint name="hinge" type="revolute"><parent link="carriage"/><child link="arm"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="end" type="fixed"><parent link="arm"/><child link="tip"/>
        <origin xyz="0.2 0 0" rpy="0 0 0"/></joint>
    </robot>"#;
    let chain = Chain::from_urdf_str(urdf, "slider.urdf", "base", "tip").unwrap();
    let mut data = chain.new_data();
    let (d, th) = (0.3, 0.7);
    chain.forward_kinematics(&[d, th], &mut data).unwrap();
    let tip = data.point_position(chain.tip(), &Point3::origin()).coords;
    let want = Vector3::new(d + 0.2 * th.cos(), 0.2 * th.sin(), 0.1);
    assert!((tip - want).amax() < 1e-14);
    let jac = analytic_jacobian(&chain, &[d, th], chain.tip(), &Point3::origin());
    let want_cols = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-0.2 * th.sin(), 0.2 * th.cos(), 0.0, 0.0, 0.0, 1.0],
    ];
    for (c, col) in want_cols.iter().enumerate() {
        for (r, v) in col.iter().enumerate() {
            assert!((jac[(r, c)] - v).abs() < 1e-14, "J[{r},{c}]");
        }
    }
    // Centripetal acceleration of the tip about the hinge: −ω² r along the arm.
    let w = 1.5;
    let bias = chain
        .point_bias_acceleration(&data, chain.tip(), &Point3::origin(), &[0.4, w])
        .unwrap();
    let want_acc = Vector3::new(-w * w * 0.2 * th.cos(), -w * w * 0.2 * th.sin(), 0.0);
    assert!(
        (bias.fixed_rows::<3>(0) - want_acc).amax() < 1e-13,
        "{bias:?}"
    );
}

fn load_error(text: &str, base: &str, tip: &str) -> KinematicsError {
    Chain::from_urdf_str(text, "bad.urdf", base, tip).unwrap_err()
}

#[test]
fn bad_urdfs_name_the_file_and_the_element() {
    let missing = Chain::from_urdf_file("/nonexistent/robot.urdf", "a", "b").unwrap_err();
    assert!(matches!(missing, KinematicsError::Io { .. }));
    assert!(
        missing.to_string().contains("/nonexistent/robot.urdf"),
        "{missing}"
    );

    let malformed = load_error(
        "<robot name=\"x\">\n  <link name=\"a\">\n</robot>",
        "a",
        "a",
    );
    let text = malformed.to_string();
    assert!(
        matches!(malformed, KinematicsError::Parse { .. }) && text.starts_with("bad.urdf:3:"),
        "{text}"
    );

    let hinge = "<robot name=\"x\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<joint name=\"j\" type=\"hinge\">\n  <parent link=\"a\"/><child link=\"b\"/>\n</joint>\n</robot>";
    let text = load_error(hinge, "a", "b").to_string();
    assert!(
        text.starts_with("bad.urdf:4:") && text.contains("hinge"),
        "{text}"
    );

    let good = std::fs::read_to_string(robot("gen3_7dof.urdf")).unwrap();
    let unknown = load_error(&good, "base_link", "gripper_link").to_string();
    assert!(
        unknown.contains("\"gripper_link\"")
            && unknown.contains("tip")
            && unknown.contains("bad.urdf"),
        "{unknown}"
    );

    let reversed = load_error(&good, "end_effector_link", "base_link");
    assert!(
        matches!(reversed, KinematicsError::NoPath { .. }),
        "{reversed}"
    );
    assert!(reversed.to_string().contains("\"end_effector_link\""));

    let planar = good.replacen("type=\"revolute\"", "type=\"planar\"", 1);
    let unsupported = load_error(&planar, "base_link", "end_effector_link");
    assert!(
        matches!(&unsupported, KinematicsError::UnsupportedJoint { joint, kind, .. } if joint == "joint_2" && kind == "planar"),
        "{unsupported}"
    );

    let zero_axis = good.replacen("<axis xyz=\"0.0 0.0 1.0\"/>", "<axis xyz=\"0 0 0\"/>", 1);
    let err = load_error(&zero_axis, "base_link", "end_effector_link").to_string();
    assert!(err.contains("joint_1") && err.contains("axis"), "{err}");

    let crossed = good.replacen("lower=\"-2.24\"", "lower=\"3.0\"", 1);
    let err = load_error(&crossed, "base_link", "end_effector_link").to_string();
    assert!(err.contains("joint_2") && err.contains("lower"), "{err}");
}

#[test]
fn wrong_joint_vectors_are_errors_not_panics() {
    let chain = load("gen3_7dof.urdf", "end_effector_link");
    let mut data = chain.new_data();
    assert!(matches!(
        chain.forward_kinematics(&[0.0; 6], &mut data),
        Err(KinematicsError::DofMismatch {
            expected: 7,
            got: 6
        })
    ));
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    assert!(matches!(
        chain.forward_kinematics(&q, &mut data),
        Err(KinematicsError::NonFinite { index: 3, .. })
    ));
}

/// Random chains with general axes and origins (not only the signed permutations and
/// coordinate axes of the bundled arms), prismatic joints and fixed joints mixed in.
#[test]
fn random_urdf_chains_match_finite_differences() {
    let mut rng = Rng::seeded(300);
    for case in 0..200 {
        let joints = 3 + rng.below(8);
        let mut urdf = String::from("<robot name=\"random\"><link name=\"l0\"/>");
        for j in 0..joints {
            let kind = ["revolute", "continuous", "prismatic", "fixed"][rng.below(4)];
            let axis = if rng.below(2) == 0 {
                let mut a = [0.0; 3];
                a[rng.below(3)] = if rng.below(2) == 0 { 1.0 } else { -1.0 };
                a
            } else {
                [rng.normal(), rng.normal(), rng.normal()]
            };
            let (xyz, rpy) = if rng.below(2) == 0 {
                (
                    [0.0, 0.0, rng.uniform(-0.3, 0.3)],
                    [std::f64::consts::FRAC_PI_2 * rng.below(4) as f64, 0.0, 0.0],
                )
            } else {
                (
                    [
                        rng.uniform(-0.3, 0.3),
                        rng.uniform(-0.3, 0.3),
                        rng.uniform(-0.3, 0.3),
                    ],
                    [
                        rng.uniform(-3.0, 3.0),
                        rng.uniform(-1.5, 1.5),
                        rng.uniform(-3.0, 3.0),
                    ],
                )
            };
            urdf += &format!(
                "<link name=\"l{}\"/><joint name=\"j{j}\" type=\"{kind}\"><parent link=\"l{j}\"/><child link=\"l{}\"/>\
                 <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><axis xyz=\"{} {} {}\"/>\
                 <limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/></joint>",
                j + 1, j + 1, xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2], axis[0], axis[1], axis[2]
            );
        }
        urdf += "</robot>";
        let chain =
            Chain::from_urdf_str(&urdf, "random.urdf", "l0", &format!("l{joints}")).unwrap();
        if chain.dof() == 0 {
            continue;
        }
        let q: Vec<f64> = (0..chain.dof()).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let point = Point3::new(
            rng.uniform(-0.2, 0.2),
            rng.uniform(-0.2, 0.2),
            rng.uniform(-0.2, 0.2),
        );
        let fd = finite_difference_jacobian(&chain, &q, chain.tip(), &point);
        let an = analytic_jacobian(&chain, &q, chain.tip(), &point);
        let err = (DMatrix::from_iterator(6, chain.dof(), an.iter().copied()) - &fd).amax();
        assert!(err < 1e-6, "case {case}: |J − J_fd| = {err:e}\n{urdf}");
        // J̇q̇ against central differences of J·q̇ (prismatic joints after revolute ones
        // exercise the Coriolis term).
        let h = 1e-6;
        let dq: Vec<f64> = (0..chain.dof()).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let dqv = nalgebra::DVector::from_column_slice(&dq);
        let step =
            |sign: f64| -> Vec<f64> { q.iter().zip(&dq).map(|(q, d)| q + sign * h * d).collect() };
        let fd_bias = (analytic_jacobian(&chain, &step(1.0), chain.tip(), &point) * &dqv
            - analytic_jacobian(&chain, &step(-1.0), chain.tip(), &point) * &dqv)
            / (2.0 * h);
        let mut data = chain.new_data();
        chain.forward_kinematics(&q, &mut data).unwrap();
        let bias = chain
            .point_bias_acceleration(&data, chain.tip(), &point, &dq)
            .unwrap();
        let err = (nalgebra::DVector::from_column_slice(bias.as_slice()) - fd_bias).amax();
        assert!(err < 1e-6, "case {case}: |J̇q̇ − fd| = {err:e}\n{urdf}");
        // And the pose agrees with composing the URDF transforms directly.
        let robot = urdf_reference_pose(&urdf, &q);
        let ours = data.link_pose(chain.tip()).to_homogeneous();
        assert!(
            (ours - robot).amax() < 1e-12,
            "case {case}: pose differs by {:e}",
            (ours - robot).amax()
        );
    }
}

/// Tip pose by composing each joint's origin and motion as 4×4 matrices (nalgebra's own
/// axis-angle), independent of the chain's specialised code paths.
fn urdf_reference_pose(urdf: &str, q: &[f64]) -> nalgebra::Matrix4<f64> {
    let robot = urdf_rs::read_from_string(urdf).unwrap();
    let mut t = nalgebra::Matrix4::identity();
    let mut dof = 0;
    for j in &robot.joints {
        let (xyz, rpy) = (*j.origin.xyz, *j.origin.rpy);
        let origin = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(xyz[0], xyz[1], xyz[2]),
            nalgebra::UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
        );
        t *= origin.to_homogeneous();
        let axis = nalgebra::Unit::new_normalize(Vector3::from(*j.axis.xyz));
        match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                t *= nalgebra::Rotation3::from_axis_angle(&axis, q[dof]).to_homogeneous();
                dof += 1;
            }
            urdf_rs::JointType::Prismatic => {
                t *= nalgebra::Translation3::from(axis.into_inner() * q[dof]).to_homogeneous();
                dof += 1;
            }
            _ => {}
        }
    }
    t
}
