//! The robot's drawable parts from its URDF: boxes, cylinders and spheres as they are,
//! capsules as a cylinder between two spheres, and mesh files read once each (however many
//! links name them). The scene chooses visuals or collision shapes, and whether a visual's
//! unreadable mesh stops the video (naming the URDF line) or draws the link's collision
//! shapes with a warning.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Isometry3, Translation3, Vector3};
use pivot_kinematics::{LinkDescription, LinkId, Shape};
use pivot_twin::scene::{DrawnGeometry, MissingMesh};
use pivot_twin::Scene;

use crate::colour::srgb_to_linear;
use crate::content::{MeshKind, Rgba, Solid};
use crate::mesh::Mesh;
use crate::mesh_file::{read_stl, simplified, MeshSearch, MAX_TRIANGLES};
use crate::RenderError;

/// A visual without a material colour.
pub const DEFAULT_VISUAL: Rgba = [0.6, 0.6, 0.6, 1.0];
/// Collision shapes, when they are what is drawn.
pub const COLLISION: Rgba = [0.9, 0.55, 0.15, 1.0];

/// One solid on a link of the chain.
#[derive(Clone, Debug)]
pub(crate) struct Part {
    pub link: LinkId,
    /// The solid's frame in the link frame.
    pub local: Isometry3<f64>,
    pub solid: Solid,
    pub colour: Rgba,
}

/// What the view draws of the robot.
pub(crate) struct RobotParts {
    pub parts: Vec<Part>,
    /// The meshes [`Solid::Mesh`] parts name, in [`MeshKind::loaded`] order.
    pub meshes: Arc<[Mesh]>,
    /// Meshes that could not be read and were replaced (`video.missing_mesh = "collision"`).
    pub warnings: Vec<String>,
}

/// Reads mesh files once each and keeps the robot's triangle count bounded.
struct MeshLoader<'a> {
    search: MeshSearch,
    urdf: &'a Path,
    /// The URDF's text, to name the line of a mesh that cannot be read.
    urdf_text: String,
    /// Each file read once per scale: (path, the scale's bits).
    index: HashMap<(PathBuf, [u64; 3]), MeshKind>,
    meshes: Vec<Mesh>,
    triangles: u64,
    /// Drawn meshes are simplified to this distance from the file's surface (m).
    tolerance_m: f64,
}

impl MeshLoader<'_> {
    fn load(&mut self, filename: &str, scale: &Vector3<f64>) -> Result<MeshKind, String> {
        let path = self.search.resolve(filename)?;
        let key = (path, [scale.x, scale.y, scale.z].map(f64::to_bits));
        if let Some(&kind) = self.index.get(&key) {
            return Ok(kind);
        }
        let path = &key.0;
        let mesh = read_stl(path, scale).map_err(|e| format!("{}: {e}", path.display()))?;
        let mesh = simplified(&mesh, self.tolerance_m);
        self.triangles += mesh.indices.len() as u64 / 3;
        if self.triangles > MAX_TRIANGLES {
            return Err(format!(
                "the robot's meshes pass {MAX_TRIANGLES} triangles in all (raise \
                 video.mesh_tolerance_m or decimate them)"
            ));
        }
        let kind = MeshKind::loaded(self.meshes.len());
        self.meshes.push(mesh);
        self.index.insert(key, kind);
        Ok(kind)
    }

    /// "line N: link L: mesh F: why", N the line of the link's element naming F.
    fn located(&self, link: &str, filename: &str, why: &str) -> String {
        let lines: Vec<&str> = self.urdf_text.lines().collect();
        let start = lines
            .iter()
            .position(|l| l.contains(&format!("name=\"{link}\"")) && l.contains("<link"))
            .unwrap_or(0);
        let line = (start..lines.len()).find(|&i| lines[i].contains(filename));
        let at = line.map_or(String::new(), |i| format!("line {}: ", i + 1));
        format!("{at}link {link}: mesh {filename}: {why}")
    }
}

/// The parts of every link on the scene's chain, in the URDF's order.
pub(crate) fn robot_parts(scene: &Scene) -> Result<RobotParts, RenderError> {
    let urdf = scene.urdf.as_path();
    let mut loader = MeshLoader {
        search: MeshSearch {
            urdf_dir: urdf.parent().unwrap_or(Path::new(".")).to_path_buf(),
            package_paths: scene.package_paths.clone(),
        },
        urdf,
        urdf_text: std::fs::read_to_string(urdf).unwrap_or_default(),
        index: HashMap::new(),
        meshes: Vec::new(),
        triangles: 0,
        tolerance_m: scene.video.mesh_tolerance_m,
    };
    let mut links: Vec<&LinkDescription> = scene.robot.links.iter().collect();
    links.sort_by_key(|l| l.urdf_order);
    let mut out = RobotParts {
        parts: Vec::new(),
        meshes: Arc::from(Vec::new()),
        warnings: Vec::new(),
    };
    for link in links {
        let Some(id) = scene.chain.link(&link.name) else {
            continue; // off the base → tip chain
        };
        match scene.video.robot {
            DrawnGeometry::Visual => visual_parts(scene, link, id, &mut loader, &mut out)?,
            DrawnGeometry::Collision => collision_parts(link, id, &mut out.parts),
        }
    }
    out.meshes = Arc::from(loader.meshes);
    Ok(out)
}

fn visual_parts(
    scene: &Scene,
    link: &LinkDescription,
    id: LinkId,
    loader: &mut MeshLoader,
    out: &mut RobotParts,
) -> Result<(), RenderError> {
    for visual in &link.visuals {
        let colour = visual.rgba.as_ref().map_or(DEFAULT_VISUAL, linear_colour);
        let Shape::Mesh { filename, scale } = &visual.shape else {
            shape_parts(id, &visual.origin, &visual.shape, colour, &mut out.parts);
            continue;
        };
        match loader.load(filename, scale) {
            Ok(mesh) => out.parts.push(Part {
                link: id,
                local: visual.origin,
                solid: Solid::Mesh { mesh },
                colour,
            }),
            Err(why) => {
                let message = loader.located(&link.name, filename, &why);
                if scene.video.missing_mesh == MissingMesh::Error {
                    return Err(RenderError::File {
                        path: loader.urdf.display().to_string(),
                        message: format!(
                            "{message} (video.missing_mesh = \"collision\" draws the \
                             link's collision shapes instead)"
                        ),
                    });
                }
                out.warnings.push(format!(
                    "{}: {message}; its collision shapes are drawn instead",
                    loader.urdf.display()
                ));
                collision_parts(link, id, &mut out.parts);
            }
        }
    }
    Ok(())
}

fn collision_parts(link: &LinkDescription, id: LinkId, parts: &mut Vec<Part>) {
    for (origin, shape) in &link.collisions {
        shape_parts(id, origin, shape, COLLISION, parts);
    }
}

/// A primitive shape as solids (a capsule is three); a mesh adds nothing here.
fn shape_parts(
    link: LinkId,
    local: &Isometry3<f64>,
    shape: &Shape,
    colour: Rgba,
    parts: &mut Vec<Part>,
) {
    let mut push = |local: Isometry3<f64>, solid: Solid| {
        parts.push(Part {
            link,
            local,
            solid,
            colour,
        })
    };
    match *shape {
        Shape::Box { size } => push(*local, Solid::Box { size }),
        Shape::Cylinder { radius, length } => push(*local, Solid::Cylinder { radius, length }),
        Shape::Sphere { radius } => push(*local, Solid::Sphere { radius }),
        Shape::Capsule { radius, length } => {
            push(*local, Solid::Cylinder { radius, length });
            for end in [-0.5, 0.5] {
                let cap = local * Translation3::new(0.0, 0.0, end * length);
                push(cap, Solid::Sphere { radius });
            }
        }
        Shape::Mesh { .. } => {}
    }
}

/// A URDF colour (sRGB-encoded) in linear light.
fn linear_colour(rgba: &[f64; 4]) -> Rgba {
    [
        srgb_to_linear(rgba[0]) as f32,
        srgb_to_linear(rgba[1]) as f32,
        srgb_to_linear(rgba[2]) as f32,
        rgba[3] as f32,
    ]
}
