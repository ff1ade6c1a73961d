//! The run as solids: the robot's URDF visuals (primitives and mesh files) at the links' poses (forward kinematics of
//! the plant's joint positions, which is exact for Rapier's reduced-coordinate multibody),
//! the cannula at its simulated pose, the body wall, the registered RCM point, the tip's
//! path so far, and a floor.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use pivot_kinematics::{Chain, ChainData, LinkId};
use pivot_twin::Scene;

pub use crate::colour::{linear_to_srgb, srgb_to_linear};
use crate::content::{FrameContent, Rgba, Solid};
use crate::mesh::Mesh;
use crate::robot_parts::{robot_parts, Part, RobotParts};
use crate::RenderError;

/// The background as it appears in pictures (sRGB-encoded).
pub const BACKGROUND_SRGB: [f64; 3] = [0.93, 0.94, 0.96];

/// Linear-light colours of what the URDF does not describe.
pub const CANNULA: Rgba = [0.25, 0.27, 0.3, 0.55];
pub const BODY_WALL: Rgba = [0.8, 0.42, 0.33, 0.35];
pub const RCM_MARKER: Rgba = [0.85, 0.05, 0.05, 1.0];
pub const TIP_PATH: Rgba = [0.95, 0.55, 0.02, 1.0];
pub const FLOOR: Rgba = [0.32, 0.34, 0.38, 1.0];
pub const PEDESTAL: Rgba = [0.12, 0.13, 0.15, 1.0];

/// Cannula and wall dimensions (m).
#[derive(Clone, Copy, Debug)]
struct Port {
    /// The registered RCM point the controller pivots about (base frame).
    rcm: Point3<f64>,
    rest: Isometry3<f64>,
    cannula_radius: f64,
    cannula_length: f64,
}

/// Constant description of what is drawn, plus a kinematics workspace.
pub struct RobotView {
    chain: Chain,
    data: ChainData,
    parts: Vec<Part>,
    /// The mesh files the parts draw, shared with every frame's content.
    meshes: Arc<[Mesh]>,
    warnings: Vec<String>,
    tip: LinkId,
    port: Port,
    /// Height of the floor (m): below the robot's base and the port.
    floor_z: f64,
}

impl RobotView {
    /// The visuals (or collision shapes, as the scene says) of every link of the scene's
    /// chain, in the URDF's order, with their mesh files read.
    pub fn new(scene: &Scene) -> Result<RobotView, RenderError> {
        let chain = scene.chain.clone();
        let RobotParts {
            parts,
            meshes,
            warnings,
        } = robot_parts(scene)?;
        let cannula = scene.cannula();
        let port = Port {
            rcm: scene.trocar,
            rest: cannula.rest,
            cannula_radius: cannula.radius_m,
            cannula_length: cannula.length_m,
        };
        // The floor lies under the port with room for the patient; the robot stands on a
        // pedestal when its base is higher.
        let floor_z = (port.rest.translation.z - 0.25).min(0.0);
        Ok(RobotView {
            floor_z,
            meshes,
            warnings,
            data: chain.new_data(),
            tip: chain.tip(),
            chain,
            parts,
            port,
        })
    }

    /// Solids drawn for the robot (a capsule counts three: a cylinder and two spheres).
    pub fn part_count(&self) -> usize {
        self.parts.len()
    }

    /// Mesh files read (each once, however many links name it).
    pub fn mesh_count(&self) -> usize {
        self.meshes.len()
    }

    /// Triangles of the mesh files read.
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.indices.len() / 3).sum()
    }

    /// Mesh files that could not be read and were replaced by collision shapes.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Puts the robot at `q` (forward kinematics, once per frame).
    pub fn set_pose(&mut self, q: &[f64]) -> Result<(), RenderError> {
        self.chain
            .forward_kinematics(q, &mut self.data)
            .map_err(|e| RenderError::Kinematics(e.to_string()))
    }

    /// The tool tip link's pose at the current pose (base frame).
    pub fn tip(&self) -> Isometry3<f64> {
        isometry(self.data.link_pose(self.tip))
    }

    /// The meshes the robot's [`Solid::Mesh`] parts name, in
    /// [`crate::content::MeshKind::loaded`] order.
    pub fn meshes(&self) -> &Arc<[Mesh]> {
        &self.meshes
    }

    /// The registered RCM point (base frame).
    pub fn rcm(&self) -> Point3<f64> {
        self.port.rcm
    }

    /// Fills `content` with the robot at its current pose, the port and the path.
    pub fn fill(
        &self,
        content: &mut FrameContent,
        cannula: Option<&Isometry3<f64>>,
        tip_path: &[Point3<f64>],
    ) {
        content.clear();
        content.set_meshes(&self.meshes);
        self.fill_surroundings(content);
        self.each_part(|pose, solid, colour| content.solid(&pose, solid, colour));
        let (pose, solid, colour) = self.cannula(cannula);
        content.solid(&pose, &solid, colour);
        for w in tip_path.windows(2) {
            content.rod(&w[0], &w[1], 0.0012, true, TIP_PATH);
        }
    }

    /// What stays put whatever the robot does: the floor (and a pedestal when the base
    /// stands higher), the body wall at the port and the registered RCM point.
    pub fn fill_surroundings(&self, content: &mut FrameContent) {
        let floor = self.floor_z;
        content.solid(
            &Isometry3::translation(0.0, 0.0, floor - 0.005),
            &Solid::Box {
                size: Vector3::new(3.0, 3.0, 0.01),
            },
            FLOOR,
        );
        if floor < -0.01 {
            content.solid(
                &Isometry3::translation(0.0, 0.0, floor / 2.0),
                &Solid::Box {
                    size: Vector3::new(0.16, 0.16, -floor),
                },
                PEDESTAL,
            );
        }
        // The abdominal wall: level, at the port.
        let wall = Isometry3::from(self.port.rest.translation);
        content.solid(
            &wall,
            &Solid::Box {
                size: Vector3::new(0.16, 0.16, 0.006),
            },
            BODY_WALL,
        );
        content.sphere(
            &self.port.rcm,
            0.8 * self.port.cannula_radius.max(0.004),
            RCM_MARKER,
        );
    }

    /// Each of the robot's parts at the current pose (world pose, solid, colour), in the
    /// same order every time.
    pub fn each_part(&self, mut f: impl FnMut(Isometry3<f64>, &Solid, Rgba)) {
        for part in &self.parts {
            let link = isometry(self.data.link_pose(part.link));
            f(link * part.local, &part.solid, part.colour);
        }
    }

    /// Each part where it sits on its link: the link's index in the chain, the part's
    /// pose in the link frame, the solid and its colour (the order of [`RobotView::each_part`]).
    pub fn each_part_on_its_link(&self, mut f: impl FnMut(usize, &Isometry3<f64>, &Solid, Rgba)) {
        for part in &self.parts {
            f(part.link.0, &part.local, &part.solid, part.colour);
        }
    }

    /// The chain the parts hang on.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The cannula at its simulated pose (at rest when the plant simulates none).
    pub fn cannula(&self, pose: Option<&Isometry3<f64>>) -> (Isometry3<f64>, Solid, Rgba) {
        let solid = Solid::Cylinder {
            radius: self.port.cannula_radius,
            length: self.port.cannula_length,
        };
        (pose.copied().unwrap_or(self.port.rest), solid, CANNULA)
    }
}

fn isometry(m: &nalgebra::IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        m.translation,
        UnitQuaternion::from_rotation_matrix(&m.rotation),
    )
}
