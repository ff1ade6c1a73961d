//! The `[physics]`, `[encoder]` and `[trocar.body]` sections: the physics plant's set-up,
//! checked and located.

use nalgebra::{Point3, Vector3};
use pivot_kinematics::{JointDescription, RobotDescription, Shape};

use super::locate::{finite3, Locator};
use super::schema::{ArmModelKey, ContactModelKey, SceneFile};
use super::SceneError;
use crate::run::physics_plant::PhysicsSetup;

use pivot_physics::{EncoderConfig, MotorGains, PlantConfig, TrocarConfig};

use super::checks::{
    at_most, readable, MAX_CAPSULES, MAX_ENCODER_ERROR_RAD, MAX_SOLVER_ITERATIONS,
    MAX_TROCAR_SIZE_M, MIN_QUANTUM_RAD,
};

pub(super) fn physics_setup(
    file: &SceneFile,
    model: &RobotDescription,
    period: f64,
    registered: &Point3<f64>,
    shaft_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<PhysicsSetup, SceneError> {
    let p = &file.physics;
    let gains = motor_gains(file, model, at)?;
    let gravity = finite3("physics.gravity_m_s2", p.gravity_m_s2, at)?;
    let encoder = encoder(file, at)?;
    let (shaft, shaft_radius_m) = shaft(file, model, at)?;
    let b = &file.trocar.body;
    let trocar = trocar_body(
        file,
        registered + finite3("trocar.body.offset_m", b.offset_m, at)?,
        shaft_axis,
        shaft_radius_m,
        at,
    )?;
    let push_n = finite3("trocar.body.push_n", b.push_n, at)?;
    at.non_negative(&[
        ("trocar.body.push_start_s", b.push_start_s),
        ("trocar.body.push_duration_s", b.push_duration_s),
    ])?;
    if p.contact == ContactModelKey::Pivot && p.arm != ArmModelKey::JointSpace {
        return Err(at.error(
            "physics.contact",
            "\"pivot\" needs physics.arm = \"joint-space\" (the multibody's contacts are Rapier's)",
        ));
    }
    let setup = PhysicsSetup {
        plant: PlantConfig {
            arm: p.arm.into(),
            contact: p.contact.into(),
            dt_s: period,
            gravity,
            solver_iterations: p.solver_iterations,
            gains,
        },
        encoder,
        trocar,
        shaft,
        push_n,
        push_start_s: b.push_start_s,
        push_duration_s: b.push_duration_s,
        position_tolerance_rad: p.position_tolerance_rad,
        velocity_tolerance: p.velocity_tolerance,
    };
    body_wall_integrable(&setup.trocar, period, at)?;
    Ok(setup)
}

/// Each moving joint's motor: the scene's gains (per joint where it says), the URDF's
/// effort as the largest force. Also checks the solver's iterations and the per-joint keys.
fn motor_gains(
    file: &SceneFile,
    model: &RobotDescription,
    at: &Locator,
) -> Result<Vec<MotorGains>, SceneError> {
    let p = &file.physics;
    let names: Vec<&str> = model
        .chain
        .joints()
        .iter()
        .map(|j| j.name.as_str())
        .collect();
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
    let mut gains = Vec::new();
    for (_, j) in model.moving_joints() {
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
        if o.max_force.is_none() && !(g.max_force.is_finite() && g.max_force > 0.0) {
            return Err(urdf_effort_fault(model, j, g.max_force));
        }
        at.positive(&[(&format!("{key}.max_force"), g.max_force)])?;
        gains.push(g);
    }
    Ok(gains)
}

/// The encoder's noise and resolution, and the plant's tolerances for its truth.
fn encoder(file: &SceneFile, at: &Locator) -> Result<EncoderConfig, SceneError> {
    let p = &file.physics;
    let e = &file.encoder;
    at.non_negative(&[
        ("physics.position_tolerance_rad", p.position_tolerance_rad),
        ("physics.velocity_tolerance", p.velocity_tolerance),
        ("encoder.noise_rad", e.noise_rad),
        ("encoder.quantum_rad", e.quantum_rad),
    ])?;
    at_most(
        &[
            ("encoder.noise_rad", e.noise_rad),
            ("encoder.quantum_rad", e.quantum_rad),
        ],
        MAX_ENCODER_ERROR_RAD,
        "rad (an encoder that coarse reads nothing)",
        at,
    )?;
    if e.quantum_rad != 0.0 && e.quantum_rad < MIN_QUANTUM_RAD {
        return Err(at.error(
            "encoder.quantum_rad",
            format!(
                "{} rad is below {MIN_QUANTUM_RAD:e} rad (no encoder resolves that; 0 means none)",
                readable(e.quantum_rad)
            ),
        ));
    }
    Ok(EncoderConfig {
        noise_rad: e.noise_rad,
        quantum_rad: e.quantum_rad,
        delay: e.delay,
        seed: e.seed,
    })
}

/// The shaft's links (start, end) and its radius, from its collision cylinder.
fn shaft(
    file: &SceneFile,
    model: &RobotDescription,
    at: &Locator,
) -> Result<((usize, usize), f64), SceneError> {
    let r = &file.robot;
    let shaft = match (
        model.link_index(&r.shaft_start),
        model.link_index(&r.shaft_end),
    ) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(at.error("robot.shaft_start", "the shaft links are not on the chain")),
    };
    let radius = model.links[shaft.0]
        .collisions
        .iter()
        .find_map(|(_, c)| match c {
            Shape::Cylinder { radius, .. } => Some(*radius),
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
    Ok((shaft, radius))
}

/// The cannula in its body wall, centred at `centre` on the port axis.
fn trocar_body(
    file: &SceneFile,
    centre: Point3<f64>,
    axis: &Vector3<f64>,
    shaft_radius_m: f64,
    at: &Locator,
) -> Result<TrocarConfig, SceneError> {
    let b = &file.trocar.body;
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
    at_most(
        &[
            ("trocar.body.clearance_m", b.clearance_m),
            ("trocar.body.length_m", b.length_m),
            ("trocar.body.capsule_radius_m", b.capsule_radius_m),
        ],
        MAX_TROCAR_SIZE_M,
        "m (larger than any body wall)",
        at,
    )?;
    Ok(TrocarConfig {
        centre,
        axis: *axis,
        clearance_m: b.clearance_m,
        shaft_radius_m,
        length_m: b.length_m,
        capsules: b.capsules,
        capsule_radius_m: b.capsule_radius_m,
        mass_kg: b.mass_kg,
        stiffness_n_m: b.stiffness_n_m,
        damping_n_s_m: b.damping_n_s_m,
        tilt_stiffness_n_m_rad: b.tilt_stiffness_n_m_rad,
        tilt_damping_n_m_s_rad: b.tilt_damping_n_m_s_rad,
    })
}

/// A joint whose URDF effort cannot be the motor's maximum force, reported at the URDF's
/// line (the URDF is at fault unless the scene overrides it).
fn urdf_effort_fault(
    model: &RobotDescription,
    joint: &JointDescription,
    effort: f64,
) -> SceneError {
    SceneError::new(
        model.file.display().to_string(),
        format!(
            "joint \"{}\": effort {}: the physics plant needs a positive effort limit \
             (the motor's maximum force); give one here or set physics.joints.{}.max_force \
             in the scene",
            joint.name,
            readable(effort),
            joint.name
        ),
    )
    .at_line(joint.limit_line)
}

/// The body wall's springs must be integrable at the control period (the physics step):
/// beyond the stable region the body gains energy every step and the run ends in NaN.
fn body_wall_integrable(t: &TrocarConfig, period: f64, at: &Locator) -> Result<(), SceneError> {
    let (figure, tilt) = t.integration_figure(period);
    if figure <= 4.0 {
        return Ok(());
    }
    let (side, k, c) = if tilt {
        ("tilt_", t.tilt_stiffness_n_m_rad, t.tilt_damping_n_m_s_rad)
    } else {
        ("", t.stiffness_n_m, t.damping_n_s_m)
    };
    // Blame the term that dominates: h²k or 2hc.
    let unit = match (tilt, period * k > 2.0 * c) {
        (false, true) => "stiffness_n_m",
        (false, false) => "damping_n_s_m",
        (true, true) => "stiffness_n_m_rad",
        (true, false) => "damping_n_m_s_rad",
    };
    let key = format!("trocar.body.{side}{unit}");
    Err(at.error(
        &key,
        format!(
            "stiffness {} with damping {} on the body's {} cannot be integrated at a step of {} s \
             (h²k/m + 2hc/m = {} must be ≤ 4): lower them, raise trocar.body.mass_kg or shorten controller.period_s",
            readable(k),
            readable(c),
            if tilt { "tilt inertia" } else { "mass" },
            readable(period),
            readable(figure)
        ),
    ))
}
