//! Both arm models (Rapier's multibody, pivot's joint-space dynamics with kinematic links)
//! are the same robot as the kinematic model (link poses agree at random configurations),
//! and their motors track what they are commanded.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pivot_kinematics::RobotDescription;
use pivot_physics::{ArmModel, ContactModel, MotorGains, PlantConfig, RobotPlant};
use pivot_testkit::Rng;

fn urdf(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/robots")
        .join(name)
}

const ARMS: [ArmModel; 2] = [ArmModel::Multibody, ArmModel::JointSpace];

fn config(dof: usize, arm: ArmModel) -> PlantConfig {
    PlantConfig {
        arm,
        contact: ContactModel::Rapier,
        dt_s: 1e-3,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        solver_iterations: 1,
        gains: vec![
            MotorGains {
                stiffness: 2e4,
                damping: 2e2,
                max_force: 1e3,
            };
            dof
        ],
    }
}

#[test]
fn link_poses_match_the_kinematic_model() {
    for arm in ARMS {
        link_poses_match(arm);
    }
}

fn link_poses_match(arm: ArmModel) {
    for (file, tip) in [
        ("gen3_7dof_instrument.urdf", "tool_tip_link"),
        ("gen3_6dof_rod.urdf", "tool_tip_link"),
    ] {
        let path = urdf(file);
        let model = RobotDescription::from_urdf_file(&path, "base_link", tip).unwrap();
        let chain = &model.chain;
        let n = chain.dof();
        let mut data = chain.new_data();
        let mut rng = Rng::seeded(7);
        let mut plant = RobotPlant::new(&model, &vec![0.0; n], &config(n, arm)).unwrap();
        for _ in 0..50 {
            let q: Vec<f64> = chain
                .joints()
                .iter()
                .map(|j| rng.uniform(j.lower.max(-2.5), j.upper.min(2.5)))
                .collect();
            plant.set_positions(&q);
            chain.forward_kinematics(&q, &mut data).unwrap();
            for (i, link) in model.links.iter().enumerate() {
                let want = data.link_pose(chain.link(&link.name).unwrap());
                let got = plant.link_pose(i);
                let dp = (got.translation.vector - want.translation.vector).norm();
                let dr =
                    (got.rotation.to_rotation_matrix().matrix() - want.rotation.matrix()).amax();
                assert!(
                    dp < 1e-9 && dr < 1e-9,
                    "{arm:?} {file} {}: {dp} m, {dr}",
                    link.name
                );
            }
            let (mut qr, mut dqr) = (vec![0.0; n], vec![0.0; n]);
            plant.joint_state(&mut qr, &mut dqr);
            for k in 0..n {
                assert!(
                    (qr[k] - q[k]).abs() < 1e-12,
                    "joint {k}: {} vs {}",
                    qr[k],
                    q[k]
                );
            }
        }
    }
}

/// Every joint follows a 1 rad/s sinusoid (amplitude 0.3 rad, 0.53 Hz) under gravity, with
/// gravity compensation: the multibody (one solver iteration) within 1.5 mrad, about one
/// period of motion at that speed; the joint-space arm, whose motors' implicit law is
/// solved exactly, within 0.3 mrad.
#[test]
fn motors_track_a_one_radian_per_second_sinusoid_on_every_joint() {
    for (arm, bound) in [
        (ArmModel::Multibody, 1.5e-3),
        (ArmModel::JointSpace, 0.3e-3),
    ] {
        motors_track(arm, bound);
    }
}

fn motors_track(arm: ArmModel, bound: f64) {
    let path = urdf("gen3_7dof_instrument.urdf");
    let model = RobotDescription::from_urdf_file(&path, "base_link", "tool_tip_link").unwrap();
    let q0 = [0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0];
    let n = q0.len();
    let mut plant = RobotPlant::new(&model, &q0, &config(n, arm)).unwrap();
    plant.compensate_gravity(&model).unwrap();
    let (amp, w) = (0.3, 1.0 / 0.3);
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let (mut qc, mut dqc) = (vec![0.0; n], vec![0.0; n]);
    let mut worst = vec![0.0f64; n];
    for k in 0..3000 {
        let t = (k + 1) as f64 * 1e-3;
        for j in 0..n {
            qc[j] = q0[j] + amp * (w * t).sin();
            dqc[j] = amp * w * (w * t).cos();
        }
        plant.command(&qc, &dqc);
        plant.step();
        plant.joint_state(&mut q, &mut dq);
        if k > 200 {
            for j in 0..n {
                worst[j] = worst[j].max((q[j] - qc[j]).abs());
            }
        }
    }
    eprintln!("{arm:?}: worst tracking error per joint (rad): {worst:?}");
    for (j, e) in worst.iter().enumerate() {
        assert!(*e < bound, "{arm:?} joint {j}: {e} rad");
    }
}

/// The joint-space arm feels the cannula, with either contact model: with the cannula
/// placed 1 mm further off the shaft than its clearance, the shaft presses it against the
/// body wall, and once settled the contact forces on the arm are the wall's pull carried
/// back through the shaft, Jᵀ(−k Δx) at the port (Δx the cannula's displacement): the
/// same direction, and the same size within the lever arm the two rings add. With pivot's
/// contact the force it reports on the cannula also balances the wall's pull k|Δx| (the
/// cannula at rest); Rapier's contact pairs report their normal impulses only, printed.
#[test]
fn the_joint_space_arm_is_pushed_back_by_the_cannula_it_presses() {
    for contact in [ContactModel::Rapier, ContactModel::Pivot] {
        pushed_back_by_the_cannula(contact);
    }
}

fn pushed_back_by_the_cannula(contact: ContactModel) {
    use pivot_physics::{Trocar, TrocarConfig};
    let path = urdf("gen3_7dof_instrument.urdf");
    let model = RobotDescription::from_urdf_file(&path, "base_link", "tool_tip_link").unwrap();
    let chain = &model.chain;
    let q0 = [0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0];
    let n = q0.len();
    let mut data = chain.new_data();
    chain.forward_kinematics(&q0, &mut data).unwrap();
    let origin = |name: &str| data.link_pose(chain.link(name).unwrap()).translation.vector;
    let (start, end) = (origin("shaft_start_link"), origin("shaft_end_link"));
    let axis = (end - start).normalize();
    let across = axis.cross(&Vector3::z()).normalize();
    let port = end - axis * 0.1;
    let (clearance, shaft_radius) = (5e-4, 0.004);
    let stiffness = 500.0;
    let config_trocar = TrocarConfig {
        centre: (port + across * (clearance + 1e-3)).into(),
        axis,
        clearance_m: clearance,
        shaft_radius_m: shaft_radius,
        length_m: 0.04,
        capsules: 12,
        capsule_radius_m: 2e-3,
        mass_kg: 0.05,
        stiffness_n_m: stiffness,
        damping_n_s_m: 5.0,
        tilt_stiffness_n_m_rad: 0.05,
        tilt_damping_n_m_s_rad: 1e-3,
    };
    let config = PlantConfig {
        contact,
        ..config(n, ArmModel::JointSpace)
    };
    let mut plant = RobotPlant::new(&model, &q0, &config).unwrap();
    plant.compensate_gravity(&model).unwrap();
    let trocar = Trocar::insert(&mut plant.world, &config_trocar);
    let zeros = vec![0.0; n];
    for _ in 0..1500 {
        plant.command(&q0, &zeros);
        trocar.apply_body_wall(&mut plant.world, &Vector3::zeros());
        plant.step();
    }
    let displacement = trocar.centre(&plant.world) - trocar.rest_centre();
    assert!(
        displacement.norm() > 5e-4,
        "the cannula was pushed {displacement}"
    );
    let on_arm = plant.contact_forces().unwrap().to_vec();
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    plant.joint_state(&mut q, &mut dq);
    chain.forward_kinematics(&q, &mut data).unwrap();
    let shaft = chain.link("shaft_start_link").unwrap();
    let at = data.link_pose(shaft).inverse() * nalgebra::Point3::from(port);
    let mut jac = nalgebra::Matrix6xX::zeros(n);
    chain.point_jacobian(&data, shaft, &at, &mut jac);
    let force = -displacement * stiffness;
    let expected: Vec<f64> = (0..n)
        .map(|k| (0..3).map(|r| jac[(r, k)] * force[r]).sum())
        .collect();
    let (a, b) = (
        nalgebra::DVector::from_vec(on_arm.clone()),
        nalgebra::DVector::from_vec(expected.clone()),
    );
    let cos = a.dot(&b) / (a.norm() * b.norm());
    assert!(
        cos > 0.9 && (a.norm() / b.norm() - 1.0).abs() < 0.3,
        "{contact:?}: contact forces {on_arm:?} against the wall's pull {expected:?} (cos {cos})"
    );
    let pull = stiffness * displacement.norm();
    let reported = plant
        .own_contact_force_n()
        .unwrap_or_else(|| trocar.contact_force(&plant.world));
    eprintln!("{contact:?}: contact force {reported} N, the wall's pull {pull} N");
    if contact == ContactModel::Pivot {
        assert!(
            (reported / pull - 1.0).abs() < 0.02,
            "pivot's contact reports {reported} N against the wall's pull {pull} N"
        );
    }
}
