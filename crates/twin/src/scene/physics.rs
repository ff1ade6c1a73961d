//! The `[physics]`, `[encoder]` and `[trocar.body]` sections: the physics plant's set-up,
//! checked and located.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use pivot_kinematics::Chain;

use super::resolve::{finite3, Locator};
use super::schema::SceneFile;
use super::SceneError;

use pivot_physics::model::Primitive;
use pivot_physics::{EncoderConfig, MotorGains, PlantConfig, RobotModel, TrocarConfig};

use super::checks::{MAX_CAPSULES, MAX_SOLVER_ITERATIONS};

/// Everything the physics plant needs, checked.
#[derive(Clone, Debug)]
pub struct PhysicsSetup {
    pub model: RobotModel,
    pub plant: PlantConfig,
    pub encoder: EncoderConfig,
    pub trocar: TrocarConfig,
    /// Link indices (in `model`) of the shaft's start and end.
    pub shaft: (usize, usize),
    pub push_n: Vector3<f64>,
    pub push_start_s: f64,
    pub push_duration_s: f64,
    /// Tolerances for counting plant joint values beyond limits: rad, fraction of speed.
    pub position_tolerance_rad: f64,
    pub velocity_tolerance: f64,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn physics_setup(
    file: &SceneFile,
    urdf: &Path,
    chain: &Chain,
    period: f64,
    registered: &Point3<f64>,
    shaft_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<PhysicsSetup, SceneError> {
    let r = &file.robot;
    let p = &file.physics;
    let model = RobotModel::from_urdf_file(urdf, &r.base, &r.tip)
        .map_err(|e| at.error("robot.urdf", e.to_string()))?;
    let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    for name in p.joints.keys() {
        if !names.contains(&name.as_str()) {
            return Err(at.error(
                &format!("physics.joints.{name}"),
                format!(
                    "no joint \"{name}\" on the chain; joints: {}",
                    names.join(", ")
                ),
            ));
        }
    }
    if !(1..=MAX_SOLVER_ITERATIONS).contains(&p.solver_iterations) {
        return Err(at.error(
            "physics.solver_iterations",
            format!(
                "{}: must be from 1 to {MAX_SOLVER_ITERATIONS} (more only slow the step down)",
                p.solver_iterations
            ),
        ));
    }
    let gravity = finite3("physics.gravity_m_s2", p.gravity_m_s2, at)?;
    let mut gains = Vec::new();
    for (k, (_, j)) in model.moving_joints().enumerate() {
        let o = p.joints.get(&j.name).cloned().unwrap_or_default();
        let key = format!("physics.joints.{}", j.name);
        let g = MotorGains {
            stiffness: o.stiffness.unwrap_or(p.stiffness),
            damping: o.damping.unwrap_or(p.damping),
            max_force: o.max_force.unwrap_or(j.effort),
        };
        at.positive(&[
            (&format!("{key}.stiffness"), g.stiffness),
            (&format!("{key}.damping"), g.damping),
        ])?;
        at.positive(&[(&format!("{key}.max_force"), g.max_force)])
            .map_err(|mut e| {
                e.message.push_str(" (the URDF gives no effort limit?)");
                e
            })?;
        debug_assert_eq!(names[k], j.name);
        gains.push(g);
    }
    let e = &file.encoder;
    at.non_negative(&[
        ("physics.position_tolerance_rad", p.position_tolerance_rad),
        ("physics.velocity_tolerance", p.velocity_tolerance),
        ("encoder.noise_rad", e.noise_rad),
        ("encoder.quantum_rad", e.quantum_rad),
    ])?;
    let shaft = match (
        model.link_index(&r.shaft_start),
        model.link_index(&r.shaft_end),
    ) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(at.error("robot.shaft_start", "the shaft links are not on the chain")),
    };
    let shaft_radius = model.links[shaft.0]
        .collisions
        .iter()
        .find_map(|(_, c)| match c {
            Primitive::Cylinder { radius, .. } => Some(*radius),
            _ => None,
        })
        .ok_or_else(|| {
            at.error(
                "robot.shaft_start",
                format!(
                    "link \"{}\" has no collision cylinder to be the shaft",
                    r.shaft_start
                ),
            )
        })?;
    let b = &file.trocar.body;
    let offset = finite3("trocar.body.offset_m", b.offset_m, at)?;
    at.positive(&[
        ("trocar.body.clearance_m", b.clearance_m),
        ("trocar.body.length_m", b.length_m),
        ("trocar.body.capsule_radius_m", b.capsule_radius_m),
        ("trocar.body.mass_kg", b.mass_kg),
        ("trocar.body.stiffness_n_m", b.stiffness_n_m),
        ("trocar.body.damping_n_s_m", b.damping_n_s_m),
        (
            "trocar.body.tilt_stiffness_n_m_rad",
            b.tilt_stiffness_n_m_rad,
        ),
        (
            "trocar.body.tilt_damping_n_m_s_rad",
            b.tilt_damping_n_m_s_rad,
        ),
    ])?;
    if !(3..=MAX_CAPSULES).contains(&b.capsules) {
        return Err(at.error(
            "trocar.body.capsules",
            format!(
                "{} capsules: a ring needs at least 3 and at most {MAX_CAPSULES}",
                b.capsules
            ),
        ));
    }
    let push_n = finite3("trocar.body.push_n", b.push_n, at)?;
    at.non_negative(&[
        ("trocar.body.push_start_s", b.push_start_s),
        ("trocar.body.push_duration_s", b.push_duration_s),
    ])?;
    Ok(PhysicsSetup {
        plant: PlantConfig {
            dt_s: period,
            gravity,
            solver_iterations: p.solver_iterations,
            gains,
        },
        encoder: EncoderConfig {
            noise_rad: e.noise_rad,
            quantum_rad: e.quantum_rad,
            delay: e.delay,
            seed: e.seed,
        },
        trocar: TrocarConfig {
            centre: registered + offset,
            axis: *shaft_axis,
            clearance_m: b.clearance_m,
            shaft_radius_m: shaft_radius,
            length_m: b.length_m,
            capsules: b.capsules,
            capsule_radius_m: b.capsule_radius_m,
            mass_kg: b.mass_kg,
            stiffness_n_m: b.stiffness_n_m,
            damping_n_s_m: b.damping_n_s_m,
            tilt_stiffness_n_m_rad: b.tilt_stiffness_n_m_rad,
            tilt_damping_n_m_s_rad: b.tilt_damping_n_m_s_rad,
        },
        shaft,
        push_n,
        push_start_s: b.push_start_s,
        push_duration_s: b.push_duration_s,
        position_tolerance_rad: p.position_tolerance_rad,
        velocity_tolerance: p.velocity_tolerance,
        model,
    })
}
