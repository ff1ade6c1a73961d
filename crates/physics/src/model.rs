//! The URDF as the physics needs it: the links from base to tip with their inertia and
//! collision primitives, and the joints between them. Read with urdf-rs; the kinematics
//! crate keeps its own, lighter model of the same file.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

/// A collision primitive in its link's frame (URDF conventions: cylinders along z).
#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    Cylinder { radius: f64, length: f64 },
    Sphere { radius: f64 },
    Box { size: Vector3<f64> },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Inertial {
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Point3<f64>,
    /// Inertia tensor about the centre of mass, in the link frame (kg m²).
    pub inertia: Matrix3<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LinkModel {
    pub name: String,
    pub inertial: Option<Inertial>,
    pub collisions: Vec<(Isometry3<f64>, Primitive)>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointMotion {
    Revolute,
    Prismatic,
    Fixed,
}

/// The joint from link `index` to link `index + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    pub name: String,
    pub motion: JointMotion,
    /// Joint frame in the parent link frame (the URDF origin).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Effort limit (N m or N), for the motor's force limit.
    pub effort: f64,
}

/// The serial chain base → tip: `links.len() == joints.len() + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    pub links: Vec<LinkModel>,
    pub joints: Vec<JointModel>,
}

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{file}: {message}")]
    Urdf { file: String, message: String },
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let (xyz, rpy) = (*p.xyz, *p.rpy);
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

impl RobotModel {
    pub fn from_urdf_file(path: &Path, base: &str, tip: &str) -> Result<Self, ModelError> {
        let file = path.display().to_string();
        let err = |message: String| ModelError::Urdf {
            file: file.clone(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let robot = std::panic::catch_unwind(|| urdf_rs::read_from_string(&text))
            .map_err(|_| err("the XML could not be read".into()))?
            .map_err(|e| err(e.to_string()))?;
        Self::from_robot(&robot, base, tip).map_err(err)
    }

    fn from_robot(robot: &urdf_rs::Robot, base: &str, tip: &str) -> Result<Self, String> {
        // Walk up from the tip through each link's parent joint.
        let mut joints = Vec::new();
        let mut at = tip.to_string();
        while at != base {
            let joint = robot
                .joints
                .iter()
                .find(|j| j.child.link == at)
                .ok_or_else(|| format!("no chain from \"{base}\" down to \"{tip}\""))?;
            joints.push(joint);
            at = joint.parent.link.clone();
            if joints.len() > robot.joints.len() {
                return Err("the joints form a loop".into());
            }
        }
        joints.reverse();
        let link = |name: &str| -> Result<LinkModel, String> {
            let l = robot
                .links
                .iter()
                .find(|l| l.name == name)
                .ok_or_else(|| format!("no link \"{name}\""))?;
            let i = &l.inertial;
            let inertial = (i.mass.value > 0.0).then(|| {
                let frame = pose(&i.origin);
                let t = &i.inertia;
                let local = Matrix3::new(
                    t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
                );
                let r = frame.rotation.to_rotation_matrix();
                Inertial {
                    mass: i.mass.value,
                    com: Point3::from(frame.translation.vector),
                    inertia: r.matrix() * local * r.matrix().transpose(),
                }
            });
            let collisions = l
                .collision
                .iter()
                .filter_map(|c| {
                    let shape = match &c.geometry {
                        urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Cylinder {
                            radius: *radius,
                            length: *length,
                        },
                        urdf_rs::Geometry::Sphere { radius } => {
                            Primitive::Sphere { radius: *radius }
                        }
                        urdf_rs::Geometry::Box { size } => Primitive::Box {
                            size: Vector3::new(size[0], size[1], size[2]),
                        },
                        // Meshes and capsules are not simulated (none in our models).
                        _ => return None,
                    };
                    Some((pose(&c.origin), shape))
                })
                .collect();
            Ok(LinkModel {
                name: name.to_string(),
                inertial,
                collisions,
            })
        };
        let mut links = vec![link(base)?];
        let mut out = Vec::new();
        for j in joints {
            let motion = match j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    JointMotion::Revolute
                }
                urdf_rs::JointType::Prismatic => JointMotion::Prismatic,
                urdf_rs::JointType::Fixed => JointMotion::Fixed,
                ref other => {
                    return Err(format!("joint \"{}\": {other:?} is not supported", j.name))
                }
            };
            let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
            let axis = if motion == JointMotion::Fixed {
                Vector3::x()
            } else {
                a.try_normalize(1e-12)
                    .ok_or_else(|| format!("joint \"{}\": zero axis", j.name))?
            };
            out.push(JointModel {
                name: j.name.clone(),
                motion,
                origin: pose(&j.origin),
                axis,
                effort: j.limit.effort,
            });
            links.push(link(&j.child.link)?);
        }
        Ok(Self { links, joints: out })
    }

    /// The moving joints, in chain order (the controller's joint order).
    pub fn moving_joints(&self) -> impl Iterator<Item = (usize, &JointModel)> {
        self.joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.motion != JointMotion::Fixed)
    }

    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }
}
