//! The bundled Gen3s collide as one capsule per arm link fitted to the link's mesh: every
//! vertex of the mesh inside its capsule, and the capsule no larger than it must be (a
//! vertex on its side and one on each end cap, within 10 µm). The meshes are read here
//! by a reader of our own, not the renderer's.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use pivot_kinematics::{RobotDescription, Shape};

/// The vertices of a binary STL file (m): 84 header bytes, then 50 per triangle.
fn stl_vertices(path: &Path) -> Vec<Point3<f64>> {
    let bytes = std::fs::read(path).unwrap();
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * count, "{}", path.display());
    let float = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as f64;
    let mut out = Vec::with_capacity(3 * count);
    for t in 0..count {
        for v in 0..3 {
            let at = 84 + 50 * t + 12 + 12 * v;
            out.push(Point3::new(float(at), float(at + 4), float(at + 8)));
        }
    }
    out
}

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/robots")
}

#[test]
fn every_arm_link_mesh_lies_inside_its_tight_capsule() {
    let mut checked = 0;
    for urdf in [
        "gen3_7dof.urdf",
        "gen3_6dof.urdf",
        "gen3_7dof_instrument.urdf",
        "gen3_6dof_rod.urdf",
    ] {
        let robot =
            RobotDescription::from_urdf_file(robots().join(urdf), "base_link", "end_effector_link")
                .unwrap();
        for link in &robot.links {
            let Some(Shape::Mesh { filename, .. }) = link.visuals.first().map(|v| &v.shape) else {
                continue;
            };
            let [(frame, Shape::Capsule { radius, length })] = link.collisions.as_slice() else {
                panic!("{urdf}: link {} has not one capsule", link.name);
            };
            let vertices = stl_vertices(&robots().join(filename));
            // Into the capsule's frame: its axis along z, its centre at the origin.
            let local: Vec<Point3<f64>> = vertices.iter().map(|v| frame.inverse() * v).collect();
            let half = length / 2.0;
            let to_axis = |p: &Point3<f64>| {
                let t = p.z.clamp(-half, half);
                (p - Point3::new(0.0, 0.0, t)).norm()
            };
            let outside = local.iter().map(to_axis).fold(0.0, f64::max);
            assert!(
                outside <= *radius,
                "{urdf}: {} has a vertex {outside} m from its axis, radius {radius}",
                link.name
            );
            // The vertex that sets the radius lies at most 0.3 mm past the segment (the
            // 1 µm margin's reach into the cap).
            let side = local
                .iter()
                .filter(|p| p.z.abs() <= half + 1e-3)
                .map(|p| Vector3::new(p.x, p.y, 0.0).norm())
                .fold(0.0, f64::max);
            assert!(radius - side < 1e-5, "{urdf}: {} side is loose", link.name);
            for end in [-1.0, 1.0] {
                let cap = local
                    .iter()
                    .filter(|p| end * p.z >= half)
                    .map(to_axis)
                    .fold(0.0, f64::max);
                assert!(
                    radius - cap < 1e-5,
                    "{urdf}: {} cap {end} is {} m loose",
                    link.name,
                    radius - cap
                );
            }
            checked += 1;
        }
    }
    // Base and 7 links, base and 6 links, in two URDFs each.
    assert_eq!(checked, 2 * 8 + 2 * 7, "arm links with meshes");
}
