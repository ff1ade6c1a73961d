//! The trocar: a cannula through the body wall. Parry has no torus, so each end of the
//! cannula is a ring of capsules around the port axis, on one dynamic body that a compliant
//! body wall (a spring-damper in translation and in tilt) holds where it was placed. The
//! shaft runs through it with clearance and pushes it when it presses on a ring.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use crate::convert;
use crate::plant::{ENVIRONMENT_GROUP, ROBOT_GROUP};

#[derive(Clone, Debug, PartialEq)]
pub struct TrocarConfig {
    /// Where the cannula's centre really is (base frame, m); the controller's registered
    /// point may differ.
    pub centre: Point3<f64>,
    /// Port axis (unit, base frame): the shaft direction at insertion.
    pub axis: Vector3<f64>,
    /// Gap between the shaft and the ring's inner surface (m).
    pub clearance_m: f64,
    pub shaft_radius_m: f64,
    /// Distance between the two rings (m).
    pub length_m: f64,
    /// Capsules per ring and their radius (m).
    pub capsules: usize,
    pub capsule_radius_m: f64,
    pub mass_kg: f64,
    /// Body wall: lateral stiffness (N/m) and damping (N s/m), tilt stiffness (N m/rad)
    /// and damping (N m s/rad).
    pub stiffness_n_m: f64,
    pub damping_n_s_m: f64,
    pub tilt_stiffness_n_m_rad: f64,
    pub tilt_damping_n_m_s_rad: f64,
}

impl TrocarConfig {
    /// Tilt inertia of the body (kg m², about a diameter): a rod of its mass and length.
    pub fn tilt_inertia_kg_m2(&self) -> f64 {
        (self.mass_kg * self.length_m.powi(2) / 12.0).max(1e-7)
    }

    /// How far the body wall's spring-dampers are inside the stable region of the
    /// physics step `dt_s` (their forces are explicit): for stiffness k and damping c on
    /// inertia m, symplectic Euler is stable iff h²k/m + 2hc/m ≤ 4. Returns the larger of
    /// the lateral and tilt figures, with whether the tilt one is larger; above 4 the body
    /// gains energy every step.
    pub fn integration_figure(&self, dt_s: f64) -> (f64, bool) {
        let figure = |k: f64, c: f64, m: f64| (dt_s * dt_s * k + 2.0 * dt_s * c) / m;
        let lateral = figure(self.stiffness_n_m, self.damping_n_s_m, self.mass_kg);
        let tilt = figure(
            self.tilt_stiffness_n_m_rad,
            self.tilt_damping_n_m_s_rad,
            self.tilt_inertia_kg_m2(),
        );
        (lateral.max(tilt), tilt > lateral)
    }
}

/// The cannula body in a physics world.
#[derive(Clone, Debug)]
pub struct Trocar {
    pub body: RigidBodyHandle,
    pub colliders: Vec<ColliderHandle>,
    rest: Isometry3<f64>,
    config: TrocarConfig,
}

impl Trocar {
    pub fn insert(world: &mut PhysicsWorld, config: &TrocarConfig) -> Trocar {
        let axis = config.axis.normalize();
        let rotation =
            UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let rest = Isometry3::from_parts(Translation3::from(config.centre.coords), rotation);
        let inertia = config.tilt_inertia_kg_m2();
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(convert::pose(&rest))
                .gravity_scale(0.0)
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(
                    rapier3d_f64::glamx::DVec3::ZERO,
                    config.mass_kg,
                    rapier3d_f64::glamx::DVec3::splat(inertia),
                )),
        );
        let groups =
            InteractionGroups::new(ENVIRONMENT_GROUP, ROBOT_GROUP, InteractionTestMode::And);
        // Capsule centre-line circle: the shaft surface + clearance + the capsule's radius.
        let ring = config.shaft_radius_m + config.clearance_m + config.capsule_radius_m;
        let mut colliders = Vec::new();
        for z in [-config.length_m / 2.0, config.length_m / 2.0] {
            for i in 0..config.capsules {
                let at = |k: usize| {
                    let a = std::f64::consts::TAU * k as f64 / config.capsules as f64;
                    rapier3d_f64::glamx::DVec3::new(ring * a.cos(), ring * a.sin(), z)
                };
                let c = ColliderBuilder::capsule_from_endpoints(
                    at(i),
                    at(i + 1),
                    config.capsule_radius_m,
                )
                .density(0.0)
                .friction(0.2)
                .collision_groups(groups);
                colliders.push(world.insert_collider(c, Some(body)));
            }
        }
        Trocar {
            body,
            colliders,
            rest,
            config: config.clone(),
        }
    }

    /// The body wall's pull back towards rest, applied before each step.
    pub fn apply_body_wall(&self, world: &mut PhysicsWorld, external_force: &Vector3<f64>) {
        let (force, torque) = self.body_wall_wrench(world);
        let rb = &mut world.bodies[self.body];
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force(convert::vec(&(force + external_force)), true);
        rb.add_torque(convert::vec(&torque), true);
    }

    /// The body wall's spring-damper force (N) and torque (N m) on the cannula now, about
    /// its centre, in the base frame: the cannula's load on the tissue is their opposite.
    pub fn body_wall_wrench(&self, world: &PhysicsWorld) -> (Vector3<f64>, Vector3<f64>) {
        let rb = &world.bodies[self.body];
        let pose = convert::to_isometry(rb.position());
        let c = &self.config;
        let dx = pose.translation.vector - self.rest.translation.vector;
        let v = Vector3::new(rb.linvel().x, rb.linvel().y, rb.linvel().z);
        let w = Vector3::new(rb.angvel().x, rb.angvel().y, rb.angvel().z);
        let tilt = (pose.rotation * self.rest.rotation.inverse()).scaled_axis();
        let force = -dx * c.stiffness_n_m - v * c.damping_n_s_m;
        let torque = -tilt * c.tilt_stiffness_n_m_rad - w * c.tilt_damping_n_m_s_rad;
        (force, torque)
    }

    /// Where the cannula's centre is now (base frame).
    pub fn centre(&self, world: &PhysicsWorld) -> Point3<f64> {
        let t = world.bodies[self.body].translation();
        Point3::new(t.x, t.y, t.z)
    }

    /// The cannula's pose now (base frame; its z axis is the port axis).
    pub fn pose(&self, world: &PhysicsWorld) -> Isometry3<f64> {
        convert::to_isometry(world.bodies[self.body].position())
    }

    /// Where it was placed.
    pub fn rest_centre(&self) -> Point3<f64> {
        Point3::from(self.rest.translation.vector)
    }

    /// Magnitude of the contact force the robot exerts on the cannula in the last step (N).
    pub fn contact_force(&self, world: &PhysicsWorld) -> f64 {
        let mut impulse = rapier3d_f64::glamx::DVec3::ZERO;
        for &c in &self.colliders {
            for pair in world.narrow_phase.contact_pairs_with(c) {
                let sign = if pair.collider1 == c { 1.0 } else { -1.0 };
                impulse += pair.total_impulse() * sign;
            }
        }
        impulse.length() / world.integration_parameters.dt
    }
}
