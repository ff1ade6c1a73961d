//! The joint-space arm of the physics plant: pivot's own dynamics of the chain
//! ([`ArmDynamics`]) with the links as kinematic bodies in the Rapier world, placed at each
//! step's configuration so the cannula meets them, and the cannula's contact forces on
//! them carried back to the joints for the next step.

use nalgebra::{Isometry3, Matrix6xX, Vector3};
use pivot_kinematics::{ChainData, LinkId, RobotDescription};
use rapier3d_f64::prelude::*;

use crate::arm_dynamics::ArmDynamics;
use crate::convert;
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
            body_link,
            colliders,
        }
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
        let chain = self.dynamics.chain();
        if chain.forward_kinematics(&self.q, &mut self.data).is_err() {
            return;
        }
        for (b, &link) in self.body_link.iter().enumerate().skip(1) {
            let pose = convert::pose(&Isometry3::from_parts(
                self.data.link_pose(link).translation,
                nalgebra::UnitQuaternion::from_rotation_matrix(&self.data.link_pose(link).rotation),
            ));
            let rb = &mut world.bodies[bodies[b]];
            if teleport {
                rb.set_position(pose, true);
            }
            rb.set_next_kinematic_position(pose);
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
        let chain = self.dynamics.chain();
        for &(c, b) in &self.colliders {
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
                chain.point_jacobian(&self.data, link, &in_link, &mut self.jacobian);
                for (k, t) in self.contact_torque.iter_mut().enumerate() {
                    *t += (0..3)
                        .map(|r| self.jacobian[(r, k)] * force[r])
                        .sum::<f64>();
                }
            }
        }
        for (t, g) in self.contact_torque.iter_mut().zip(gains) {
            *t = t.clamp(-g.max_force, g.max_force);
        }
    }
}
