//! Mesh files as a URDF names them: found through `package://`, `file://` and relative
//! paths; STL read in both encodings into smooth-normal meshes checked against closed
//! forms; and every kind of bad file refused with a message, the huge one before it is
//! read.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pivot_render::mesh_file::{read_stl, simplified, MeshSearch, MAX_TRIANGLES};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pivot-mesh-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The regular octahedron of "radius" 1, outward-wound: 8 triangles over 6 vertices.
fn octahedron() -> Vec<[[f32; 3]; 3]> {
    let mut tris = Vec::new();
    for sx in [1.0f32, -1.0] {
        for sy in [1.0f32, -1.0] {
            for sz in [1.0f32, -1.0] {
                let (x, y, z) = ([sx, 0.0, 0.0], [0.0, sy, 0.0], [0.0, 0.0, sz]);
                // Counter-clockwise seen from outside: an odd number of flips reverses it.
                if sx * sy * sz > 0.0 {
                    tris.push([x, y, z]);
                } else {
                    tris.push([x, z, y]);
                }
            }
        }
    }
    tris
}

fn binary_stl(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]); // the file's normal: not trusted, left zero
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

fn ascii_stl(tris: &[[[f32; 3]; 3]]) -> String {
    let mut s = String::from("solid octahedron\n");
    for t in tris {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for v in t {
            s.push_str(&format!("      vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid octahedron\n");
    s
}

/// Every vertex's smooth normal points away from the centre along the vertex (a regular
/// polyhedron's closed form), and each triangle is wound outward.
fn assert_octahedron(mesh: &pivot_render::mesh::Mesh, scale: [f32; 3]) {
    assert_eq!(mesh.vertices.len(), 6, "shared vertices merged");
    assert_eq!(mesh.indices.len(), 24);
    for v in &mesh.vertices {
        let p = Vector3::from(v.position);
        let unscaled = p.component_div(&Vector3::from(scale));
        assert!((unscaled.norm() - 1.0).abs() < 1e-6, "{p}");
        let n = Vector3::from(v.normal);
        assert!((n.norm() - 1.0).abs() < 1e-6);
        assert!((n - p.normalize()).norm() < 1e-6, "normal {n} at {p}");
    }
    for t in mesh.indices.chunks(3) {
        let p = |i: u32| Vector3::from(mesh.vertices[i as usize].position);
        let face = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
        let centre = (p(t[0]) + p(t[1]) + p(t[2])) / 3.0;
        assert!(face.dot(&centre) > 0.0, "triangle {t:?} wound inward");
    }
}

#[test]
fn binary_and_ascii_stl_give_the_same_smooth_mesh() {
    let dir = scratch("encodings");
    let tris = octahedron();
    let (bin, text) = (dir.join("o.stl"), dir.join("o_ascii.stl"));
    std::fs::write(&bin, binary_stl(&tris)).unwrap();
    std::fs::write(&text, ascii_stl(&tris)).unwrap();
    let one = Vector3::repeat(1.0);
    assert_octahedron(&read_stl(&bin, &one).unwrap(), [1.0; 3]);
    assert_octahedron(&read_stl(&text, &one).unwrap(), [1.0; 3]);
    // A URDF scale stretches the vertices; a mirroring one keeps the triangles outward.
    let stretched = read_stl(&bin, &Vector3::new(2.0, 1.0, 1.0)).unwrap();
    let xs: Vec<f32> = stretched
        .vertices
        .iter()
        .map(|v| v.position[0].abs())
        .collect();
    assert_eq!(xs.iter().filter(|&&x| x == 2.0).count(), 2, "{xs:?}");
    assert_eq!(xs.iter().filter(|&&x| x == 0.0).count(), 4, "{xs:?}");
    let mirrored = read_stl(&bin, &Vector3::new(-1.0, 1.0, 1.0)).unwrap();
    assert_octahedron(&mirrored, [-1.0, 1.0, 1.0]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_mesh_files_are_refused_with_a_reason() {
    let dir = scratch("bad");
    let one = Vector3::repeat(1.0);
    let refused = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        read_stl(&path, &one).unwrap_err()
    };
    assert!(refused("empty.stl", b"").contains("empty"));
    assert!(refused("text.stl", b"this is not a mesh at all, just some words").contains("STL"));
    // A header claiming ten million triangles is refused from its first 84 bytes.
    let mut huge = vec![0u8; 80];
    huge.extend_from_slice(&10_000_000u32.to_le_bytes());
    let e = refused("huge.stl", &huge);
    assert!(e.contains(&MAX_TRIANGLES.to_string()), "{e}");
    let mut short = binary_stl(&octahedron());
    short.truncate(short.len() - 20);
    assert!(refused("short.stl", &short).contains("cut short"));
    let no_faces = binary_stl(&[]);
    assert!(refused("none.stl", &no_faces).contains("no triangles"));
    // A binary header may begin "solid" (CAD exporters write the part's name there): the
    // huge one is still refused from its count, and a true one still reads.
    huge[..10].copy_from_slice(b"solid part");
    let e = refused("solid-huge.stl", &huge);
    assert!(e.contains(&MAX_TRIANGLES.to_string()), "{e}");
    let mut named = binary_stl(&octahedron());
    named[..10].copy_from_slice(b"solid part");
    std::fs::write(dir.join("named.stl"), &named).unwrap();
    assert_octahedron(&read_stl(&dir.join("named.stl"), &one).unwrap(), [1.0; 3]);
    let e = read_stl(&dir.join("missing.stl"), &one).unwrap_err();
    assert!(e.contains("cannot read"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mesh_filenames_resolve_as_urdf_tools_resolve_them() {
    let dir = scratch("resolve");
    let package = dir.join("share/kortex_description");
    std::fs::create_dir_all(package.join("meshes")).unwrap();
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    let mesh = package.join("meshes/base_link.stl");
    std::fs::write(&mesh, binary_stl(&octahedron())).unwrap();
    std::fs::write(dir.join("robots/local.stl"), binary_stl(&octahedron())).unwrap();
    let search = MeshSearch {
        urdf_dir: dir.join("robots"),
        package_paths: vec![dir.join("share")],
    };
    let named = "package://kortex_description/meshes/base_link.stl";
    assert_eq!(search.resolve(named).unwrap(), mesh);
    // The package's own folder on the search path works too.
    let own = MeshSearch {
        package_paths: vec![package.clone()],
        ..search.clone()
    };
    assert_eq!(own.resolve(named).unwrap(), mesh);
    assert_eq!(
        search.resolve("local.stl").unwrap(),
        dir.join("robots/local.stl")
    );
    let absolute = format!("file://{}", mesh.display());
    assert_eq!(search.resolve(&absolute).unwrap(), mesh);
    let e = search.resolve("package://other_pkg/x.stl").unwrap_err();
    assert!(
        e.contains("other_pkg") && e.contains("package_paths"),
        "{e}"
    );
    let e = search.resolve("nowhere.stl").unwrap_err();
    assert!(
        e.contains(
            &Path::new("robots")
                .join("nowhere.stl")
                .display()
                .to_string()
        ),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Distance from `p` to the triangle (a, b, c): the closest point by the triangle's
/// regions (its face, an edge, a corner).
fn point_triangle_distance(
    p: Vector3<f64>,
    a: Vector3<f64>,
    b: Vector3<f64>,
    c: Vector3<f64>,
) -> f64 {
    let n = (b - a).cross(&(c - a));
    if n.norm() < 1e-18 {
        return [(a, b), (b, c), (c, a)]
            .iter()
            .map(|&(u, v)| point_segment_distance(p, u, v))
            .fold(f64::INFINITY, f64::min);
    }
    let n = n.normalize();
    let q = p - n * (p - a).dot(&n);
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(u, v)| (v - u).cross(&(q - u)).dot(&n) >= 0.0);
    if inside {
        return (p - q).norm();
    }
    [(a, b), (b, c), (c, a)]
        .iter()
        .map(|&(u, v)| point_segment_distance(p, u, v))
        .fold(f64::INFINITY, f64::min)
}

fn point_segment_distance(p: Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(&d) / d.norm_squared().max(1e-30)).clamp(0.0, 1.0);
    (p - (a + d * t)).norm()
}

/// Simplified for drawing, Kinova's shoulder keeps its surface: 300 of its vertices lie
/// within twice the tolerance of the simplified triangles, which are far fewer.
#[test]
fn simplified_meshes_stay_within_their_tolerance_of_the_file() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/robots/kinova-gen3/7dof/meshes/shoulder_link.STL");
    let full = read_stl(&file, &Vector3::repeat(1.0)).unwrap();
    let tolerance = 1e-3;
    let coarse = simplified(&full, tolerance);
    let (n_full, n_coarse) = (full.indices.len() / 3, coarse.indices.len() / 3);
    assert!(n_coarse * 4 < n_full, "{n_coarse} of {n_full} triangles");
    let v = |m: &pivot_render::mesh::Mesh, i: u32| {
        Vector3::from(m.vertices[i as usize].position).cast::<f64>()
    };
    let mut worst = 0.0f64;
    let step = full.vertices.len() / 300;
    for k in (0..full.vertices.len()).step_by(step.max(1)) {
        let p = v(&full, k as u32);
        let d = coarse
            .indices
            .chunks_exact(3)
            .map(|t| {
                point_triangle_distance(p, v(&coarse, t[0]), v(&coarse, t[1]), v(&coarse, t[2]))
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d);
    }
    eprintln!("shoulder: {n_coarse} of {n_full} triangles, worst sampled vertex {worst:.2e} m off");
    assert!(
        worst <= 2.0 * tolerance,
        "a vertex {worst} m from the simplified surface"
    );
    // Every normal stays a unit vector; tolerance 0 is the file as it is.
    assert!(coarse
        .vertices
        .iter()
        .all(|x| (Vector3::from(x.normal).norm() - 1.0).abs() < 1e-5));
    assert_eq!(simplified(&full, 0.0).indices, full.indices);
}
