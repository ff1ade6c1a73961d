//! The joint-space arm of the physics plant: pivot's own dynamics of the chain
//! ([`ArmDynamics`]) with the links as kinematic bodies in the Rapier world, placed at each
//! step's configuration so the cannula meets them, and the cannula's contact forces on
//! them carried back to the joints for the next step. The contacts are Rapier's step's,
//! or pivot's own (`free_body_contact`, no Rapier step) when `own_contact` is set.

use nalgebra::{Isometry3, Matrix6xX, Point3, Vector3};
use pivot_kinematics::{ChainData, LinkId, RobotDescription};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::*;

use crate::arm_dynamics::ArmDynamics;
use crate::convert;
use crate::free_body_contact::FreeBodyContacts;
use crate::motor::MotorGains;

/// The joint-space arm: its state, the motors' targets, and the contact forces of the
/// last step as generalized forces.
pub(crate) struct JointSpaceArm {
    pub dynamics: ArmDynamics,
    /// The chain's links and workspace for the link poses after a step.
    pub data: ChainData,
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    pub target_q: Vec<f64>,
    pub target_dq: Vec<f64>,
    pub contact_torque: Vec<f64>,
    pub jacobian: Matrix6xX<f64>,
    /// Each body's frame on the chain (the link it starts with), body order.
    pub body_link: Vec<LinkId>,
    /// Robot colliders with the index of their body.
    pub colliders: Vec<(ColliderHandle, usize)>,
    /// Each body's pose at `q` (base frame), from the last [`Self::pose_links`].
    body_poses: Vec<Pose>,
    /// Pivot's contact with the free bodies in place of Rapier's step, when chosen.
    pub own_contact: Option<FreeBodyContacts>,
}

impl JointSpaceArm {
    /// The arm of `model` at rest at `q0`, its links the bodies of `body_links` (each
    /// body's links, the body's frame the first's), with the robot's colliders and the
    /// index of their body.
    pub fn new(
        model: &RobotDescription,
        body_links: &[Vec<usize>],
        q0: &[f64],
        gravity: Vector3<f64>,
        colliders: Vec<(ColliderHandle, usize)>,
    ) -> Self {
        let dof = q0.len();
        let chain = &model.chain;
        let body_link = body_links
            .iter()
            .map(|links| {
                chain
                    .link(&model.links[links[0]].name)
                    .expect("every described link is on the chain")
            })
            .collect();
        JointSpaceArm {
            dynamics: ArmDynamics::new(model, gravity),
            data: chain.new_data(),
            q: q0.to_vec(),
            dq: vec![0.0; dof],
            target_q: q0.to_vec(),
            target_dq: vec![0.0; dof],
            contact_torque: vec![0.0; dof],
            jacobian: Matrix6xX::zeros(dof),
            body_poses: vec![Pose::IDENTITY; body_links.len()],
            body_link,
            colliders,
            own_contact: None,
        }
    }

    /// Each link body's pose at `q` into `body_poses` (the base keeps its own); false
    /// when the configuration is not finite.
    fn pose_links(&mut self) -> bool {
        let chain = self.dynamics.chain();
        if chain.forward_kinematics(&self.q, &mut self.data).is_err() {
            return false;
        }
        for (b, &link) in self.body_link.iter().enumerate().skip(1) {
            self.body_poses[b] = convert::pose(&Isometry3::from_parts(
                self.data.link_pose(link).translation,
                nalgebra::UnitQuaternion::from_rotation_matrix(&self.data.link_pose(link).rotation),
            ));
        }
        true
    }

    /// Moves the link bodies to the pose of the configuration `q`: at once (`teleport`,
    /// set-up) or as the kinematic target of the next Rapier step, which gives the
    /// bodies the velocity the contacts see.
    pub fn place_links(
        &mut self,
        world: &mut PhysicsWorld,
        bodies: &[RigidBodyHandle],
        teleport: bool,
    ) {
        if !self.pose_links() {
            return;
        }
        for (b, &pose) in self.body_poses.iter().enumerate().skip(1) {
            let rb = &mut world.bodies[bodies[b]];
            if teleport {
                rb.set_position(pose, true);
            }
            rb.set_next_kinematic_position(pose);
        }
    }

    /// The step of the links and the free bodies with pivot's contact (no Rapier step):
    /// the links move from their bodies' poses to those of `q`, the free bodies meet
    /// them, and the contacts' forces become the joints' for the next step, capped as in
    /// [`Self::read_contacts`].
    pub fn step_own_contact(
        &mut self,
        world: &mut PhysicsWorld,
        bodies: &[RigidBodyHandle],
        gains: &[MotorGains],
        h: f64,
    ) {
        self.contact_torque.fill(0.0);
        let Some(mut contacts) = self.own_contact.take() else {
            return;
        };
        if self.pose_links() {
            self.body_poses[0] = *world.bodies[bodies[0]].position();
            let poses = std::mem::take(&mut self.body_poses);
            contacts.step(world, bodies, &poses, h, |b, on_link, force| {
                self.add_point_force(
                    self.body_link[b],
                    &convert::to_point(on_link),
                    &convert::to_vector(force),
                );
            });
            for (b, &pose) in poses.iter().enumerate().skip(1) {
                world.bodies[bodies[b]].set_position(pose, false);
            }
            self.body_poses = poses;
            self.cap_contact_torque(gains);
        }
        self.own_contact = Some(contacts);
    }

    /// Adds the generalized force of `force` (N, base frame) at `in_link` (the link's
    /// frame) of `link`, through the point's Jacobian at the configuration in `data`.
    fn add_point_force(&mut self, link: LinkId, in_link: &Point3<f64>, force: &Vector3<f64>) {
        let chain = self.dynamics.chain();
        chain.point_jacobian(&self.data, link, in_link, &mut self.jacobian);
        for (k, t) in self.contact_torque.iter_mut().enumerate() {
            *t += (0..3)
                .map(|r| self.jacobian[(r, k)] * force[r])
                .sum::<f64>();
        }
    }

    /// Each joint's contact force at most its motor's largest (`gains`), see
    /// [`Self::read_contacts`].
    fn cap_contact_torque(&mut self, gains: &[MotorGains]) {
        for (t, g) in self.contact_torque.iter_mut().zip(gains) {
            *t = t.clamp(-g.max_force, g.max_force);
        }
    }

    /// The generalized forces (N m or N) of the cannula's contacts on the links in the
    /// last step: each pair's impulse over the step, applied at its deepest point,
    /// through the Jacobian of that point, each joint's at most its motor's largest force
    /// (`gains`). Read after the step, at its configuration.
    ///
    /// Why the cap: the links are kinematic, so a link driven into the cannula meets it
    /// with infinite mass and Rapier answers with whatever impulse separates them (37 kN
    /// in one random scene); fed back explicitly to a light wrist joint that diverges in
    /// a few steps. A contact pushing a joint harder than its motor can hold is beyond
    /// what this model represents; the multibody solves such contacts with both masses.
    pub fn read_contacts(&mut self, world: &PhysicsWorld, gains: &[MotorGains]) {
        self.contact_torque.fill(0.0);
        let h = world.integration_parameters.dt;
        let colliders = std::mem::take(&mut self.colliders);
        for &(c, b) in &colliders {
            for pair in world.narrow_phase.contact_pairs_with(c) {
                let Some((_, contact)) = pair.find_deepest_contact() else {
                    continue;
                };
                // Manifold normals point from collider 1 to collider 2; the impulse pushes
                // them apart.
                let (local, sign) = if pair.collider1 == c {
                    (contact.local_p1, -1.0)
                } else {
                    (contact.local_p2, 1.0)
                };
                let impulse = pair.total_impulse();
                if impulse.length_squared() == 0.0 {
                    continue;
                }
                let force = convert::to_vector(impulse) * (sign / h);
                let world_point = world.colliders[c].position().transform_point(local);
                let link = self.body_link[b];
                let in_link = self.data.link_pose(link).inverse() * convert::to_point(world_point);
                self.add_point_force(link, &in_link, &force);
            }
        }
        self.colliders = colliders;
        self.cap_contact_torque(gains);
    }
}
