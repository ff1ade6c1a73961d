//! Building a [`Chain`] from URDF text with urdf-rs.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Unit, Vector3};

use crate::chain::{Axis, FixedRotation, Motion, Segment};
use crate::{Chain, JointKind, JointSpec, KinematicsError, RobotDescription};

impl Chain {
    /// Reads a URDF file and extracts the serial chain from `base` down to `tip` (the
    /// chain of [`RobotDescription::from_urdf_file`]).
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base: &str,
        tip: &str,
    ) -> Result<Chain, KinematicsError> {
        RobotDescription::from_urdf_file(path, base, tip).map(|d| d.chain)
    }

    /// Like [`Chain::from_urdf_file`] for URDF text already in memory; `file` names it in
    /// error messages.
    pub fn from_urdf_str(
        text: &str,
        file: impl AsRef<Path>,
        base: &str,
        tip: &str,
    ) -> Result<Chain, KinematicsError> {
        RobotDescription::from_urdf_str(text, file, base, tip).map(|d| d.chain)
    }
}

/// A URDF file's text (UTF-8, a byte-order mark skipped, bad bytes located).
pub(crate) fn read_text(path: &Path) -> Result<String, KinematicsError> {
    let bytes = std::fs::read(path).map_err(|source| KinematicsError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    crate::text::decode(&path.display().to_string(), bytes).map_err(|e| KinematicsError::Parse {
        file: path.to_path_buf(),
        line: e.line,
        message: e.message,
    })
}

/// The URDF parsed, after the lint; every failure located in `file`.
pub(crate) fn parse(text: &str, file: &Path) -> Result<urdf_rs::Robot, KinematicsError> {
    crate::lint::check(text, file)?;
    // urdf-rs panics on some malformed input deep in its XML layer; never let that out.
    match std::panic::catch_unwind(|| urdf_rs::read_from_string(text)) {
        Ok(Ok(robot)) => Ok(robot),
        Ok(Err(e)) => Err(parse_error(text, file.to_path_buf(), e.to_string())),
        Err(_) => Err(parse_error(
            text,
            file.to_path_buf(),
            "the XML could not be read".into(),
        )),
    }
}

/// Places a urdf-rs failure in the text: XML syntax errors at the position the XML reader
/// stops; structural errors (an unknown joint type, a missing attribute) at the first line
/// naming the offending token the message quotes.
fn parse_error(text: &str, file: PathBuf, message: String) -> KinematicsError {
    use xml::common::Position;
    let mut reader = xml::reader::EventReader::new(text.as_bytes());
    loop {
        match reader.next() {
            Ok(xml::reader::XmlEvent::EndDocument) => break,
            Ok(_) => {}
            Err(e) => {
                return KinematicsError::Parse {
                    file,
                    line: Some(e.position().row as usize + 1),
                    message: e.msg().to_string(),
                }
            }
        }
    }
    let token = message.split('`').nth(1).filter(|t| !t.is_empty());
    let line = token.and_then(|t| {
        let quoted = format!("\"{t}\"");
        let lines = || text.lines().enumerate();
        lines()
            .find(|(_, l)| l.contains(&quoted))
            .or_else(|| lines().find(|(_, l)| l.contains(t)))
            .map(|(i, _)| i + 1)
    });
    KinematicsError::Parse {
        file,
        line,
        message,
    }
}

/// The chain from `base` to `tip`, and the URDF joints along it (base first).
pub(crate) fn build<'r>(
    robot: &'r urdf_rs::Robot,
    file: PathBuf,
    base: &str,
    tip: &str,
) -> Result<(Chain, Vec<&'r urdf_rs::Joint>), KinematicsError> {
    let known = || {
        let mut names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        names.sort_unstable();
        names.join(", ")
    };
    for (role, link) in [("base", base), ("tip", tip)] {
        if !robot.links.iter().any(|l| l.name == link) {
            return Err(KinematicsError::UnknownLink {
                file,
                link: link.to_string(),
                role,
                known: known(),
            });
        }
    }

    // Each link has at most one parent joint in a tree; more is a malformed URDF.
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for joint in &robot.joints {
        if parent_joint
            .insert(joint.child.link.as_str(), joint)
            .is_some()
        {
            return Err(KinematicsError::InvalidJoint {
                file,
                joint: joint.name.clone(),
                detail: format!(
                    "link \"{}\" is the child of more than one joint",
                    joint.child.link
                ),
            });
        }
    }

    // Walk up from the tip until the base; reaching the root first means no path.
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut link = tip;
    while link != base {
        let Some(joint) = parent_joint.get(link) else {
            return Err(KinematicsError::NoPath {
                file,
                base: base.into(),
                tip: tip.into(),
                detail: format!("walking up from the tip reaches the root link \"{link}\" without passing the base"),
            });
        };
        if path.len() > robot.joints.len() {
            return Err(KinematicsError::NoPath {
                file,
                base: base.into(),
                tip: tip.into(),
                detail: "the joints form a cycle".into(),
            });
        }
        // Every link on the chain must be defined: its inertia, shapes and visuals are
        // read from it.
        if !robot.links.iter().any(|l| l.name == joint.parent.link) {
            return Err(KinematicsError::InvalidJoint {
                file,
                joint: joint.name.clone(),
                detail: format!("parent link \"{}\" is not defined", joint.parent.link),
            });
        }
        path.push(joint);
        link = joint.parent.link.as_str();
    }
    path.reverse();

    let mut link_names = vec![base.to_string()];
    let mut segments = Vec::with_capacity(path.len());
    let mut joints = Vec::new();
    let mut dofs_before_link = vec![0];
    for &joint in &path {
        let origin = pose(&joint.origin).ok_or_else(|| KinematicsError::InvalidJoint {
            file: file.clone(),
            joint: joint.name.clone(),
            detail: format!(
                "origin xyz/rpy must be finite, got {:?} / {:?}",
                *joint.origin.xyz, *joint.origin.rpy
            ),
        })?;
        let motion = match joint.joint_type {
            urdf_rs::JointType::Fixed => Motion::Fixed,
            urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic => {
                let spec = joint_spec(joint, &file)?;
                let axis = Axis::new(&spec.axis.into_inner());
                let dof = joints.len();
                let motion = if spec.kind == JointKind::Prismatic {
                    Motion::Prismatic { axis, dof }
                } else {
                    Motion::Revolute { axis, dof }
                };
                joints.push(spec);
                motion
            }
            ref other => {
                return Err(KinematicsError::UnsupportedJoint {
                    file,
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        };
        let t = origin.translation.vector;
        segments.push(Segment {
            translation: t,
            translation_axes: [t.x != 0.0, t.y != 0.0, t.z != 0.0],
            rotation: FixedRotation::new(origin.rotation.matrix()),
            motion,
        });
        link_names.push(joint.child.link.clone());
        dofs_before_link.push(joints.len());
    }

    let chain = Chain {
        source: file.display().to_string(),
        link_names,
        segments,
        joints,
        dofs_before_link,
    };
    Ok((chain, path))
}

fn pose(p: &urdf_rs::Pose) -> Option<IsometryMatrix3<f64>> {
    let (xyz, rpy) = (*p.xyz, *p.rpy);
    if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    Some(IsometryMatrix3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        // URDF rpy: fixed-axis X, then Y, then Z, i.e. R = Rz(yaw) Ry(pitch) Rx(roll).
        Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

fn joint_spec(joint: &urdf_rs::Joint, file: &Path) -> Result<JointSpec, KinematicsError> {
    let invalid = |detail: String| KinematicsError::InvalidJoint {
        file: file.to_path_buf(),
        joint: joint.name.clone(),
        detail,
    };
    let raw = Vector3::from(*joint.axis.xyz);
    if !raw.iter().all(|v| v.is_finite()) || raw.norm() < 1e-12 {
        return Err(invalid(format!(
            "axis must be a finite nonzero vector, got {:?}",
            *joint.axis.xyz
        )));
    }
    let limit = &joint.limit;
    let kind = match joint.joint_type {
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        _ => JointKind::Revolute,
    };
    let (lower, upper) = if kind == JointKind::Continuous {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (limit.lower, limit.upper)
    };
    if lower.is_nan() || upper.is_nan() || lower > upper {
        return Err(invalid(format!(
            "limit lower ({lower}) must not exceed upper ({upper})"
        )));
    }
    if !(limit.velocity.is_finite() && limit.velocity > 0.0) {
        return Err(invalid(format!(
            "limit velocity must be positive and finite, got {}",
            limit.velocity
        )));
    }
    Ok(JointSpec {
        name: joint.name.clone(),
        kind,
        axis: Unit::new_normalize(raw),
        lower,
        upper,
        velocity: limit.velocity,
        effort: limit.effort,
    })
}
