//! The Rapier multibody is the same robot as the kinematic model (link poses agree at
//! random configurations), and its motors track what they are commanded.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pivot_kinematics::RobotDescription;
use pivot_physics::{MotorGains, PlantConfig, RobotPlant};
use pivot_testkit::Rng;

fn urdf(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/robots")
        .join(name)
}

fn config(dof: usize) -> PlantConfig {
    PlantConfig {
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
        let mut plant = RobotPlant::new(&model, &vec![0.0; n], &config(n)).unwrap();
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
                assert!(dp < 1e-9 && dr < 1e-9, "{file} {}: {dp} m, {dr}", link.name);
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
/// gravity compensation and one solver iteration: within 1.5 mrad, about one period of
/// motion at that speed.
#[test]
fn motors_track_a_one_radian_per_second_sinusoid_on_every_joint() {
    let path = urdf("gen3_7dof_instrument.urdf");
    let model = RobotDescription::from_urdf_file(&path, "base_link", "tool_tip_link").unwrap();
    let q0 = [0.0, 0.7, 0.0, 1.9, 0.0, 0.9, 0.0, 0.0, 0.0];
    let n = q0.len();
    let mut plant = RobotPlant::new(&model, &q0, &config(n)).unwrap();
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
    eprintln!("worst tracking error per joint (rad): {worst:?}");
    for (j, e) in worst.iter().enumerate() {
        assert!(*e < 1.5e-3, "joint {j}: {e} rad");
    }
}
