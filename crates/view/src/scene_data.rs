//! What a page needs of the scene, once: the meshes (the renderer's unit primitives, then
//! the URDF's mesh files as read for the video), the solids that never move, each robot
//! part's mesh and colour, the camera of the scene's `[video]`, the joints and their
//! limits, the insertion range.

use pivot_render::content::{FrameContent, Instance, MeshKind};
use pivot_render::mesh::Mesh;
use pivot_render::RobotView;
use pivot_twin::Scene;
use serde_json::{json, Value};

use crate::encode::{array, finite};

/// The scene part of a page's data.
pub fn scene_data(scene: &Scene, view: &RobotView) -> Value {
    let mut content = FrameContent::default();
    content.set_meshes(view.meshes());
    view.fill_surroundings(&mut content);
    let mut fixed = Vec::new();
    for kind in (0..content.mesh_count()).map(MeshKind::from_index) {
        for i in content.opaque(kind) {
            fixed.push(solid(kind, i));
        }
    }
    fixed.extend(content.translucent().iter().map(|(k, i)| solid(*k, i)));
    let mut parts = Vec::new();
    view.each_part_on_its_link(|link, local, s, colour| {
        let (kind, scale) = s.kind_and_scale();
        let model = Instance::new(local, &scale, colour).model;
        let local: Vec<f32> = model.iter().flat_map(|c| c[..3].to_vec()).collect();
        parts.push(json!({"mesh": kind.index(), "colour": colour, "link": link, "local": local}));
    });
    let (_, cannula, cannula_colour) = view.cannula(None);
    let primitives = Mesh::primitives();
    let meshes: Vec<Value> = primitives
        .iter()
        .chain(view.meshes().iter())
        .map(mesh)
        .collect();
    let camera = &scene.video.camera;
    let limits = &scene.limits;
    json!({
        "name": scene.name,
        "level": format!("{:?}", scene.controller.level).to_lowercase(),
        "plant": if scene.physics.is_some() { "physics" } else { "ideal" },
        "period_s": scene.period_s(),
        "duration_s": scene.steps as f64 * scene.period_s(),
        "joints": scene.joint_names(),
        "position_min": limits.iter().map(|l| finite(l.position_min)).collect::<Vec<_>>(),
        "position_max": limits.iter().map(|l| finite(l.position_max)).collect::<Vec<_>>(),
        "insertion_range_m": scene.controller.insertion.map(|r| [r.min_m, r.max_m]),
        "rcm_point": [view.rcm().x, view.rcm().y, view.rcm().z],
        "camera": {
            "eye": [camera.eye.x, camera.eye.y, camera.eye.z],
            "target": [camera.target.x, camera.target.y, camera.target.z],
            "up": [camera.up.x, camera.up.y, camera.up.z],
            "fov_y_rad": camera.fov_y_rad,
            "width": scene.video.width,
            "height": scene.video.height,
        },
        "background_srgb": pivot_render::robot_view::BACKGROUND_SRGB,
        "shading": pivot_render::renderer::SHADING,
        "tip_path_colour": pivot_render::robot_view::TIP_PATH,
        "meshes": meshes,
        "fixed": fixed,
        "parts": parts,
        "cannula": {"mesh": cannula.kind_and_scale().0.index(), "colour": cannula_colour},
        "chain": chain(view),
    })
}

/// The chain's segments, for the page's own forward kinematics between display frames.
fn chain(view: &RobotView) -> Vec<Value> {
    view.chain()
        .segment_frames()
        .iter()
        .map(|f| {
            let m = f.origin.to_homogeneous();
            let origin: Vec<f64> = (0..4)
                .flat_map(|c| (0..3).map(move |r| m[(r, c)]))
                .collect();
            let joint = f.joint.map(|(dof, axis, slides)| {
                json!({"dof": dof, "axis": [axis.x, axis.y, axis.z], "slides": slides})
            });
            json!({"origin": origin, "joint": joint})
        })
        .collect()
}

fn solid(kind: MeshKind, instance: &Instance) -> Value {
    let model: Vec<f32> = instance
        .model
        .iter()
        .flat_map(|c| c[..3].to_vec())
        .collect();
    json!({"mesh": kind.index(), "model": model, "colour": instance.colour})
}

fn mesh(m: &Mesh) -> Value {
    let positions: Vec<f32> = m.vertices.iter().flat_map(|v| v.position).collect();
    let normals: Vec<f32> = m.vertices.iter().flat_map(|v| v.normal).collect();
    json!({
        "positions": array(&positions),
        "normals": array(&normals),
        "indices": array(&m.indices),
    })
}
