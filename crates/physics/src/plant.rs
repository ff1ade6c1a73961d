//! The robot in a Rapier world: one rigid body per URDF link (URDF masses and inertias,
//! collision primitives) and a force-based motor on every moving joint driven to the
//! commanded position with velocity feed-forward, as a position-controlled arm is. Two
//! models of the arm's dynamics ([`ArmModel`]): Rapier's reduced-coordinate multibody, one
//! joint per URDF joint (the default); or pivot's own in joint space, with the links driven
//! kinematically in Rapier for their contacts with the trocar.

use nalgebra::{Isometry3, Matrix6xX, Point3, Vector3};
use pivot_kinematics::{
    Chain, ChainData, JointMotion, LinkDescription, LinkId, RobotDescription, Shape,
};

use crate::free_body_contact::FreeBodyContacts;
use crate::joint_space_arm::JointSpaceArm;
pub use crate::motor::MotorGains;
use rapier3d_f64::glamx::{DQuat, DVec3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::*;

use crate::convert;
pub use crate::model_choice::{ArmModel, ContactModel};

/// Robot colliders touch only the environment (the trocar), never each other: adjacent
/// link cylinders overlap at every joint.
pub const ROBOT_GROUP: Group = Group::GROUP_1;
pub const ENVIRONMENT_GROUP: Group = Group::GROUP_2;

#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    pub arm: ArmModel,
    pub contact: ContactModel,
    /// Physics step (s); one per control period.
    pub dt_s: f64,
    /// Base frame (m/s²).
    pub gravity: Vector3<f64>,
    pub solver_iterations: usize,
    /// Per moving joint, chain order.
    pub gains: Vec<MotorGains>,
}

#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error("{got} joint values, the robot has {expected} moving joints")]
    DofMismatch { expected: usize, got: usize },
    #[error("{count} motor gains given, the robot has {dof} moving joints")]
    GainCount { count: usize, dof: usize },
    #[error("joint \"{0}\" could not be added to the multibody")]
    Joint(String),
    #[error("{0}")]
    Dynamics(#[from] crate::arm_dynamics::DynamicsError),
    #[error(
        "pivot's contact model needs the joint-space arm; the multibody's contacts are Rapier's"
    )]
    ContactNeedsJointSpace,
}

/// Mass given to a moving link that has none in the URDF (kg), so the multibody's mass
/// matrix stays invertible.
const MIN_LINK_MASS: f64 = 1e-3;

pub struct RobotPlant {
    pub world: PhysicsWorld,
    /// One rigid body per moving joint's child, plus the base; links joined by fixed joints
    /// share their parent's body.
    bodies: Vec<RigidBodyHandle>,
    /// For each link (chain order): its body and its pose in that body's frame.
    link_body: Vec<(usize, Isometry3<f64>)>,
    arm: Arm,
    gains: Vec<MotorGains>,
    gravity: Vector3<f64>,
    compensation: Option<GravityCompensation>,
    q: Vec<f64>,
    dq: Vec<f64>,
}

/// The arm's dynamics as simulated.
enum Arm {
    Multibody {
        /// Multibody joint of each moving joint, chain order.
        motors: Vec<MultibodyJointHandle>,
        /// Free axis of each moving joint.
        axes: Vec<JointAxis>,
    },
    JointSpace(Box<JointSpaceArm>),
}

/// The arm's own low-level controller holds it against gravity, as a torque-sensing arm
/// does: the gravity torque of the measured configuration, from the kinematic model's
/// centre-of-mass Jacobians, added to each motor as a target offset τ/k.
struct GravityCompensation {
    chain: Chain,
    data: ChainData,
    /// (link, centre of mass in the link frame, mass).
    masses: Vec<(LinkId, Point3<f64>, f64)>,
    jacobian: Matrix6xX<f64>,
    torque: Vec<f64>,
}

fn motor_axis(motion: JointMotion) -> JointAxis {
    match motion {
        JointMotion::Prismatic => JointAxis::LinX,
        _ => JointAxis::AngX,
    }
}

/// The collider of a URDF collision shape; meshes are not simulated (the bundled robots
/// carry fitted capsules). A cylinder is simulated as the capsule of its radius and
/// length (its ends rounded), which is cheaper to collide.
fn collider(shape: &Shape) -> Option<ColliderBuilder> {
    Some(match shape {
        // Parry's capsules run along y, URDF's shapes along z.
        Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
            ColliderBuilder::capsule_y(length / 2.0, *radius)
        }
        Shape::Sphere { radius } => ColliderBuilder::ball(*radius),
        Shape::Box { size } => ColliderBuilder::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0),
        Shape::Mesh { .. } => return None,
    })
}

fn mass_properties(link: &LinkDescription) -> Option<MassProperties> {
    let m = link.inertial.as_ref()?;
    let t = &m.inertia;
    Some(MassProperties::with_inertia_matrix(
        convert::point(&m.com),
        m.mass_kg,
        rapier3d_f64::glamx::DMat3::from_cols_array(&[
            t[(0, 0)],
            t[(1, 0)],
            t[(2, 0)],
            t[(0, 1)],
            t[(1, 1)],
            t[(2, 1)],
            t[(0, 2)],
            t[(1, 2)],
            t[(2, 2)],
        ]),
    ))
}

/// Rapier's multibody joints with their motors, one per moving joint, joining the bodies
/// of `link_body` (each link's body and its pose in it).
fn multibody_joints(
    model: &RobotDescription,
    world: &mut PhysicsWorld,
    bodies: &[RigidBodyHandle],
    link_body: &[(usize, Isometry3<f64>)],
    q0: &[f64],
    config: &PlantConfig,
) -> Result<Arm, PlantError> {
    let dof = q0.len();
    let mut motors = Vec::with_capacity(dof);
    let mut axes = Vec::with_capacity(dof);
    for (k, (i, j)) in model.moving_joints().enumerate() {
        let (parent_body, parent_in_body) = link_body[i];
        // The joint frame turned so that its x axis is the URDF axis: the free axis.
        let align = DQuat::from_rotation_arc(DVec3::X, convert::vec(&j.axis));
        let frame1 = convert::pose(&(parent_in_body * j.origin)) * Pose::from_rotation(align);
        let frame2 = Pose::from_rotation(align);
        let mut data: GenericJoint = match j.motion {
            JointMotion::Prismatic => PrismaticJointBuilder::new(DVec3::X).build().into(),
            _ => RevoluteJointBuilder::new(DVec3::X).build().into(),
        };
        data.set_local_frame1(frame1);
        data.set_local_frame2(frame2);
        data.set_contacts_enabled(false);
        let g = config.gains[k];
        let axis = motor_axis(j.motion);
        data.set_motor_model(axis, MotorModel::ForceBased);
        data.set_motor(axis, q0[k], 0.0, g.stiffness, g.damping);
        data.set_motor_max_force(axis, g.max_force);
        axes.push(axis);
        let child_body = link_body[i + 1].0;
        let handle = world
            .insert_multibody_joint(bodies[parent_body], bodies[child_body], data)
            .ok_or_else(|| PlantError::Joint(j.name.clone()))?;
        motors.push(handle);
    }
    Ok(Arm::Multibody { motors, axes })
}

impl RobotPlant {
    /// Builds the robot at rest at `q0` (rad or m, moving joints in chain order).
    pub fn new(
        model: &RobotDescription,
        q0: &[f64],
        config: &PlantConfig,
    ) -> Result<Self, PlantError> {
        let dof = model.moving_joints().count();
        if q0.len() != dof {
            return Err(PlantError::DofMismatch {
                expected: dof,
                got: q0.len(),
            });
        }
        if config.gains.len() != dof {
            return Err(PlantError::GainCount {
                count: config.gains.len(),
                dof,
            });
        }
        if config.contact == ContactModel::Pivot && config.arm != ArmModel::JointSpace {
            return Err(PlantError::ContactNeedsJointSpace);
        }
        let mut world = PhysicsWorld::new();
        world.gravity = convert::vec(&config.gravity);
        world.integration_parameters.dt = config.dt_s;
        world.integration_parameters.num_solver_iterations = config.solver_iterations;
        // The port works in tenths of millimetres (a 0.5 mm clearance): scale Rapier's
        // tolerances (slop, prediction distance) from metre-sized scenes to centimetre ones.
        world.integration_parameters.length_unit = 0.01;

        // Links to bodies: a fixed joint keeps the child on its parent's body.
        let mut link_body = vec![(0usize, Isometry3::identity())];
        let mut body_links: Vec<Vec<usize>> = vec![vec![0]];
        for (i, j) in model.joints.iter().enumerate() {
            let (parent_body, parent_in_body) = link_body[i];
            if j.motion == JointMotion::Fixed {
                link_body.push((parent_body, parent_in_body * j.origin));
                body_links[parent_body].push(i + 1);
            } else {
                link_body.push((body_links.len(), Isometry3::identity()));
                body_links.push(vec![i + 1]);
            }
        }

        let groups =
            InteractionGroups::new(ROBOT_GROUP, ENVIRONMENT_GROUP, InteractionTestMode::And);
        let mut bodies = Vec::with_capacity(body_links.len());
        let mut robot_colliders = Vec::new();
        for (b, links) in body_links.iter().enumerate() {
            let builder = if b == 0 {
                RigidBodyBuilder::fixed()
            } else if config.arm == ArmModel::JointSpace {
                RigidBodyBuilder::kinematic_position_based()
            } else {
                RigidBodyBuilder::dynamic().can_sleep(false)
            };
            let mut mass = MassProperties::default();
            for &l in links {
                if let Some(m) = mass_properties(&model.links[l]) {
                    mass += m.transform_by(&convert::pose(&link_body[l].1));
                }
            }
            if b > 0 && mass.mass() < MIN_LINK_MASS {
                mass += MassProperties::new(
                    DVec3::ZERO,
                    MIN_LINK_MASS,
                    DVec3::splat(MIN_LINK_MASS * 1e-4),
                );
            }
            let handle = world.insert_body(builder.additional_mass_properties(mass));
            for &l in links {
                for (origin, shape) in &model.links[l].collisions {
                    let Some(builder) = collider(shape) else {
                        continue;
                    };
                    let mut frame = link_body[l].1 * origin;
                    if matches!(shape, Shape::Cylinder { .. } | Shape::Capsule { .. }) {
                        frame *= nalgebra::UnitQuaternion::from_axis_angle(
                            &Vector3::x_axis(),
                            std::f64::consts::FRAC_PI_2,
                        );
                    }
                    let c = builder
                        .position(convert::pose(&frame))
                        .density(0.0)
                        .collision_groups(groups);
                    robot_colliders.push((world.insert_collider(c, Some(handle)), b));
                }
            }
            bodies.push(handle);
        }
        let arm = if config.arm == ArmModel::JointSpace {
            let mut arm =
                JointSpaceArm::new(model, &body_links, q0, config.gravity, robot_colliders);
            if config.contact == ContactModel::Pivot {
                arm.own_contact = Some(FreeBodyContacts::new(&world, &arm.colliders));
            }
            Arm::JointSpace(Box::new(arm))
        } else {
            multibody_joints(model, &mut world, &bodies, &link_body, q0, config)?
        };
        let mut plant = Self {
            world,
            bodies,
            link_body,
            arm,
            gains: config.gains.clone(),
            gravity: config.gravity,
            compensation: None,
            q: vec![0.0; dof],
            dq: vec![0.0; dof],
        };
        plant.set_positions(q0);
        Ok(plant)
    }
    /// Turns on gravity compensation with the kinematic model of the same description.
    pub fn compensate_gravity(&mut self, model: &RobotDescription) -> Result<(), PlantError> {
        let chain = model.chain.clone();
        if chain.dof() != self.dof() {
            return Err(PlantError::DofMismatch {
                expected: self.dof(),
                got: chain.dof(),
            });
        }
        let masses = model
            .links
            .iter()
            .filter_map(|l| {
                let m = l.inertial.as_ref()?;
                Some((chain.link(&l.name)?, m.com, m.mass_kg))
            })
            .collect();
        self.compensation = Some(GravityCompensation {
            data: chain.new_data(),
            jacobian: Matrix6xX::zeros(chain.dof()),
            torque: vec![0.0; chain.dof()],
            masses,
            chain,
        });
        Ok(())
    }

    pub fn dof(&self) -> usize {
        self.gains.len()
    }

    /// Places every joint at `q` at rest (set-up only; it teleports the robot).
    pub fn set_positions(&mut self, q: &[f64]) {
        match &mut self.arm {
            Arm::Multibody { motors, axes } => {
                for (k, &h) in motors.iter().enumerate() {
                    let axis = axes[k];
                    let (mb, link) = self
                        .world
                        .multibody_joints
                        .get_mut(h)
                        .expect("joint exists");
                    let joint = &mut mb.link_mut(link).expect("link exists").joint;
                    let now = joint.coords()[axis as usize];
                    joint.apply_displacement(&[q[k] - now]);
                }
                if let Some((mb, _)) = motors
                    .first()
                    .and_then(|&h| self.world.multibody_joints.get_mut(h))
                {
                    mb.generalized_velocity_mut().fill(0.0);
                    mb.forward_kinematics(&self.world.bodies, true);
                    mb.update_rigid_bodies(&mut self.world.bodies, true);
                }
            }
            Arm::JointSpace(arm) => {
                arm.q.copy_from_slice(q);
                arm.dq.fill(0.0);
                arm.target_q.copy_from_slice(q);
                arm.target_dq.fill(0.0);
                arm.contact_torque.fill(0.0);
                arm.place_links(&mut self.world, &self.bodies, true);
            }
        }
    }

    /// Motor targets for the next step: position (rad) and velocity feed-forward (rad/s).
    pub fn command(&mut self, q: &[f64], dq: &[f64]) {
        self.update_gravity_torque();
        let offset = |k: usize, gains: &[MotorGains], c: &Option<GravityCompensation>| {
            c.as_ref().map_or(0.0, |c| c.torque[k] / gains[k].stiffness)
        };
        match &mut self.arm {
            Arm::Multibody { motors, axes } => {
                for (k, &h) in motors.iter().enumerate() {
                    let g = self.gains[k];
                    let target = q[k] + offset(k, &self.gains, &self.compensation);
                    let (mb, link) = self
                        .world
                        .multibody_joints
                        .get_mut(h)
                        .expect("joint exists");
                    let data = &mut mb.link_mut(link).expect("link exists").joint.data;
                    data.set_motor(axes[k], target, dq[k], g.stiffness, g.damping);
                }
            }
            Arm::JointSpace(arm) => {
                for k in 0..q.len() {
                    arm.target_q[k] = q[k] + offset(k, &self.gains, &self.compensation);
                    arm.target_dq[k] = dq[k];
                }
            }
        }
    }

    /// τ = −Σ J_com(q)ᵀ m g at the current configuration.
    fn update_gravity_torque(&mut self) {
        let Some(mut c) = self.compensation.take() else {
            return;
        };
        let (mut q, mut dq) = (std::mem::take(&mut self.q), std::mem::take(&mut self.dq));
        self.joint_state(&mut q, &mut dq);
        c.torque.fill(0.0);
        if c.chain.forward_kinematics(&q, &mut c.data).is_ok() {
            for &(link, com, mass) in &c.masses {
                c.chain.point_jacobian(&c.data, link, &com, &mut c.jacobian);
                let weight = self.gravity * mass;
                for (j, t) in c.torque.iter_mut().enumerate() {
                    *t -= (0..3).map(|r| c.jacobian[(r, j)] * weight[r]).sum::<f64>();
                }
            }
        }
        (self.q, self.dq) = (q, dq);
        self.compensation = Some(c);
    }

    /// Advances the physics one step. The joint-space arm steps its dynamics first (with
    /// the contact forces of the previous step), then the links move to the new
    /// configuration within Rapier's step, and the contacts' forces are read for the next.
    pub fn step(&mut self) {
        if let Arm::JointSpace(arm) = &mut self.arm {
            let h = self.world.integration_parameters.dt;
            let JointSpaceArm {
                dynamics,
                q,
                dq,
                target_q,
                target_dq,
                contact_torque,
                ..
            } = &mut **arm;
            let stepped = dynamics.step(
                (q, dq),
                (target_q, target_dq),
                &self.gains,
                contact_torque,
                h,
            );
            if stepped.is_err() {
                // Only a non-finite state fails (the step's matrix has the motors on its
                // diagonal): make it the readings, which the controller refuses.
                q.fill(f64::NAN);
                dq.fill(f64::NAN);
            }
            if arm.own_contact.is_some() {
                arm.step_own_contact(&mut self.world, &self.bodies, &self.gains, h);
                return;
            }
            arm.place_links(&mut self.world, &self.bodies, false);
        }
        self.world.step();
        if let Arm::JointSpace(arm) = &mut self.arm {
            arm.read_contacts(&self.world, &self.gains);
        }
    }

    /// The contact force on the cannula in the last step (N) when pivot's contact model
    /// solved it; `None` when Rapier did (read it from the cannula's contact pairs).
    pub fn own_contact_force_n(&self) -> Option<f64> {
        match &self.arm {
            Arm::JointSpace(arm) => arm.own_contact.as_ref().map(|c| c.force_n),
            Arm::Multibody { .. } => None,
        }
    }

    /// The true joint positions and velocities (before any encoder).
    pub fn joint_state(&self, q: &mut [f64], dq: &mut [f64]) {
        match &self.arm {
            Arm::Multibody { motors, axes } => {
                for (k, &h) in motors.iter().enumerate() {
                    let (mb, link) = self.world.multibody_joints.get(h).expect("joint exists");
                    let l = mb.link(link).expect("link exists");
                    q[k] = l.joint.coords()[axes[k] as usize];
                    dq[k] = mb.generalized_velocity()[l.assembly_id()];
                }
            }
            Arm::JointSpace(arm) => {
                q.copy_from_slice(&arm.q);
                dq.copy_from_slice(&arm.dq);
            }
        }
    }

    /// The generalized forces (N m or N, chain order) the cannula's contacts exerted on
    /// the joint-space arm in the last step; `None` for the multibody, whose contacts
    /// Rapier solves with it.
    pub fn contact_forces(&self) -> Option<&[f64]> {
        match &self.arm {
            Arm::JointSpace(arm) => Some(&arm.contact_torque),
            Arm::Multibody { .. } => None,
        }
    }

    /// The pose of link `index` (chain order) in the base frame.
    pub fn link_pose(&self, index: usize) -> Isometry3<f64> {
        let (body, in_body) = self.link_body[index];
        convert::to_isometry(self.world.bodies[self.bodies[body]].position()) * in_body
    }
}
