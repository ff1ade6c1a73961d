//! The robot as its URDF describes it, read once: the kinematic [`Chain`] from base to tip,
//! and for every link on it the inertia, the collision shapes and the visuals, and for
//! every joint (fixed ones too) its frame, axis and effort. The physics and the renderer
//! are built from this, in the spirit of Pinocchio's one reader for every model.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::{Chain, KinematicsError};

/// A geometric primitive in its link's frame (URDF conventions: cylinders and capsules
/// along z).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Box {
        size: Vector3<f64>,
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// `length` between the centres of the end caps.
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A mesh file, as the URDF names it (not loaded), and the URDF's per-axis scale.
    Mesh {
        filename: String,
        scale: Vector3<f64>,
    },
}

/// A link's mass properties.
#[derive(Clone, Debug, PartialEq)]
pub struct Inertial {
    pub mass_kg: f64,
    /// Centre of mass in the link frame (m).
    pub com: Point3<f64>,
    /// Inertia tensor about the centre of mass, in the link frame (kg m²).
    pub inertia: Matrix3<f64>,
}

/// A shape drawn for a link, with its colour (linear RGBA as the URDF gives it, from the
/// visual's own material or a named one; `None` without either).
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    pub origin: Isometry3<f64>,
    pub shape: Shape,
    pub rgba: Option<[f64; 4]>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LinkDescription {
    pub name: String,
    /// `None` for a massless link.
    pub inertial: Option<Inertial>,
    /// Collision shapes, each in the link frame.
    pub collisions: Vec<(Isometry3<f64>, Shape)>,
    pub visuals: Vec<Visual>,
    /// The link's place in the URDF file (0 = first link written), for drawing in the
    /// file's order.
    pub urdf_order: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointMotion {
    Revolute,
    Prismatic,
    Fixed,
}

/// The joint from link `index` to link `index + 1` of [`RobotDescription::links`].
#[derive(Clone, Debug, PartialEq)]
pub struct JointDescription {
    pub name: String,
    pub motion: JointMotion,
    /// Joint frame in the parent link frame (the URDF origin).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame (x for a fixed joint).
    pub axis: Vector3<f64>,
    /// Effort limit (N m or N).
    pub effort: f64,
    /// The line of the joint's `<limit>` element (or of the joint), for messages.
    pub limit_line: Option<usize>,
}

/// The serial chain from base to tip with everything the URDF says of its links:
/// `links.len() == joints.len() + 1`, in chain order.
#[derive(Clone, Debug)]
pub struct RobotDescription {
    pub chain: Chain,
    pub links: Vec<LinkDescription>,
    pub joints: Vec<JointDescription>,
    /// The file it was read from.
    pub file: PathBuf,
}

/// A URDF pose as an isometry (rpy: fixed-axis x, then y, then z).
fn isometry(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let (xyz, rpy) = (*p.xyz, *p.rpy);
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn shape(g: &urdf_rs::Geometry) -> Shape {
    match g {
        urdf_rs::Geometry::Box { size } => Shape::Box {
            size: Vector3::new(size[0], size[1], size[2]),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
            filename: filename.clone(),
            scale: scale.map_or(Vector3::repeat(1.0), |s| Vector3::new(s[0], s[1], s[2])),
        },
    }
}

fn inertial(i: &urdf_rs::Inertial) -> Option<Inertial> {
    // A NaN mass is refused by the lint before this; no mass (0) is a massless link.
    if i.mass.value.is_nan() || i.mass.value <= 0.0 {
        return None;
    }
    let frame = isometry(&i.origin);
    let t = &i.inertia;
    let local = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let r = frame.rotation.to_rotation_matrix();
    Some(Inertial {
        mass_kg: i.mass.value,
        com: Point3::from(frame.translation.vector),
        inertia: r.matrix() * local * r.matrix().transpose(),
    })
}

impl RobotDescription {
    /// Reads a URDF file and describes the serial chain from `base` down to `tip`.
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base: &str,
        tip: &str,
    ) -> Result<Self, KinematicsError> {
        let path = path.as_ref();
        let text = crate::load::read_text(path)?;
        Self::from_urdf_str(&text, path, base, tip)
    }

    /// Like [`RobotDescription::from_urdf_file`] for URDF text already in memory; `file`
    /// names it in error messages.
    pub fn from_urdf_str(
        text: &str,
        file: impl AsRef<Path>,
        base: &str,
        tip: &str,
    ) -> Result<Self, KinematicsError> {
        let file = file.as_ref().to_path_buf();
        let robot = crate::load::parse(text, &file)?;
        let (chain, path) = crate::load::build(&robot, file.clone(), base, tip)?;
        let named = |name: &str| {
            robot
                .materials
                .iter()
                .find(|m| m.name == name)
                .and_then(|m| m.color.as_ref().map(|c| *c.rgba))
        };
        let link = |name: &str| -> LinkDescription {
            let (urdf_order, l) = robot
                .links
                .iter()
                .enumerate()
                .find(|(_, l)| l.name == name)
                .expect("`build` refused a chain through an undefined link");
            LinkDescription {
                name: name.to_string(),
                inertial: inertial(&l.inertial),
                collisions: l
                    .collision
                    .iter()
                    .map(|c| (isometry(&c.origin), shape(&c.geometry)))
                    .collect(),
                visuals: l
                    .visual
                    .iter()
                    .map(|v| Visual {
                        origin: isometry(&v.origin),
                        shape: shape(&v.geometry),
                        rgba: v.material.as_ref().and_then(|m| {
                            m.color.as_ref().map(|c| *c.rgba).or_else(|| named(&m.name))
                        }),
                    })
                    .collect(),
                urdf_order,
            }
        };
        let mut links = vec![link(base)];
        let mut joints = Vec::with_capacity(path.len());
        for j in path {
            let motion = match j.joint_type {
                urdf_rs::JointType::Fixed => JointMotion::Fixed,
                urdf_rs::JointType::Prismatic => JointMotion::Prismatic,
                // `build` refused every other type.
                _ => JointMotion::Revolute,
            };
            let axis = match motion {
                JointMotion::Fixed => Vector3::x(),
                _ => Vector3::from(*j.axis.xyz).normalize(),
            };
            joints.push(JointDescription {
                name: j.name.clone(),
                motion,
                origin: isometry(&j.origin),
                axis,
                effort: j.limit.effort,
                limit_line: crate::lint::joint_limit_line(text, &j.name),
            });
            links.push(link(&j.child.link));
        }
        Ok(Self {
            chain,
            links,
            joints,
            file,
        })
    }

    /// The moving joints, in chain order (the controller's joint order), with their index
    /// in [`RobotDescription::joints`].
    pub fn moving_joints(&self) -> impl Iterator<Item = (usize, &JointDescription)> {
        self.joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.motion != JointMotion::Fixed)
    }

    /// The index of a link in [`RobotDescription::links`].
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }
}
