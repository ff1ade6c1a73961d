//! A robot whose URDF names mesh files, as the robot view loads it: the bundled Gen3's
//! meshes read once each; a missing, empty, non-STL or huge mesh refused at the URDF line
//! that names it (the huge one before it is read), or with `video.missing_mesh =
//! "collision"` a warning and the link's collision capsule drawn; and the collision
//! geometry drawn on request. No GPU is needed: this is the view, not the renderer.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use pivot_render::RobotView;
use pivot_twin::Scene;

fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pivot-urdf-mesh-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn scene(urdf: &Path, extra: &[&str]) -> Scene {
    let path = repository().join("scenes/paper-velocity.toml");
    let mut set = vec![
        "plant=\"ideal\"".to_string(),
        format!("robot.urdf=\"{}\"", urdf.display()),
    ];
    set.extend(extra.iter().map(|s| s.to_string()));
    Scene::load(&path, &set).unwrap()
}

/// The bundled instrument robot with its meshes named by absolute `file://` paths, the
/// shoulder's replaced by `shoulder` (a file name in `dir`); and the line that names it.
fn robot_with_shoulder(dir: &Path, shoulder: &str) -> (PathBuf, usize) {
    let robots = repository().join("assets/robots");
    let text = std::fs::read_to_string(robots.join("gen3_7dof_instrument.urdf")).unwrap();
    let absolute = format!(
        "filename=\"file://{}/kinova-gen3/",
        robots.canonicalize().unwrap().display()
    );
    let mut text = text.replace("filename=\"kinova-gen3/", &absolute);
    let old = format!("{absolute}7dof/meshes/shoulder_link.STL\"");
    assert!(text.contains(&old));
    text = text.replace(&old, &format!("filename=\"{shoulder}\""));
    let line = text
        .lines()
        .position(|l| l.contains(&format!("\"{shoulder}\"")))
        .unwrap()
        + 1;
    let urdf = dir.join("robot.urdf");
    std::fs::write(&urdf, text).unwrap();
    (urdf, line)
}

#[test]
fn the_bundled_gen3_draws_kinovas_meshes_read_once_each() {
    let urdf = repository().join("assets/robots/gen3_7dof_instrument.urdf");
    let view = RobotView::new(&scene(&urdf, &[])).unwrap();
    assert!(view.warnings().is_empty());
    // Base and seven links, each its own file; the instrument is primitives.
    assert_eq!(view.mesh_count(), 8);
    let exact = RobotView::new(&scene(&urdf, &["video.mesh_tolerance_m=0"])).unwrap();
    assert_eq!(
        exact.triangle_count(),
        90_354,
        "Kinova's triangles, as in the files"
    );
    eprintln!(
        "drawn: {} triangles of {} (half a pixel at the target)",
        view.triangle_count(),
        exact.triangle_count()
    );
    assert!(view.triangle_count() < exact.triangle_count() / 2);
}

#[test]
fn an_unreadable_mesh_is_refused_at_the_urdf_line_that_names_it() {
    let dir = scratch("refused");
    // Kinova ships an end_effector_link.STL of 80 bytes and nothing else (no link of
    // theirs draws it).
    let empty = repository().join("assets/robots/kinova-gen3/7dof/meshes/end_effector_link.STL");
    let empty = empty.canonicalize().unwrap().display().to_string();
    std::fs::write(dir.join("empty.STL"), b"").unwrap();
    std::fs::write(dir.join("notes.STL"), b"these are not triangles").unwrap();
    // A binary STL header that promises 10^7 triangles (500 MB) and holds none.
    let mut huge = vec![0u8; 80];
    huge.extend_from_slice(&10_000_000u32.to_le_bytes());
    std::fs::write(dir.join("huge.STL"), huge).unwrap();
    for (file, why) in [
        ("missing.STL", "no file"),
        ("empty.STL", "the file is empty"),
        (empty.as_str(), "no triangles"),
        ("notes.STL", "not an STL"),
        ("huge.STL", "10000000 triangles"),
    ] {
        let (urdf, line) = robot_with_shoulder(&dir, file);
        let started = Instant::now();
        let err = RobotView::new(&scene(&urdf, &[]))
            .err()
            .unwrap()
            .to_string();
        assert!(started.elapsed() < Duration::from_secs(20), "{file}: slow");
        for needle in [
            urdf.display().to_string(),
            format!("line {line}: link shoulder_link: mesh {file}"),
            why.to_string(),
            "video.missing_mesh".to_string(),
        ] {
            assert!(err.contains(&needle), "{file}: «{needle}» not in: {err}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scene_may_draw_the_collision_shape_of_an_unreadable_mesh() {
    let dir = scratch("fallback");
    let (urdf, line) = robot_with_shoulder(&dir, "missing.STL");
    let full = RobotView::new(&scene(
        &repository().join("assets/robots/gen3_7dof_instrument.urdf"),
        &[],
    ))
    .unwrap();
    let view = RobotView::new(&scene(&urdf, &["video.missing_mesh=\"collision\""])).unwrap();
    assert_eq!(view.warnings().len(), 1, "{:?}", view.warnings());
    let warning = &view.warnings()[0];
    assert!(
        warning.contains(&format!("line {line}: link shoulder_link")),
        "{warning}"
    );
    assert!(
        warning.contains("collision shapes are drawn instead"),
        "{warning}"
    );
    // One mesh fewer; the shoulder's capsule (a cylinder and two spheres) in its place.
    assert_eq!(view.mesh_count(), full.mesh_count() - 1);
    assert_eq!(view.part_count(), full.part_count() - 1 + 3);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_collision_geometry_is_drawn_on_request() {
    let urdf = repository().join("assets/robots/gen3_7dof_instrument.urdf");
    let view = RobotView::new(&scene(&urdf, &["video.robot=\"collision\""])).unwrap();
    assert_eq!(view.mesh_count(), 0);
    // Eight arm capsules of three solids each, and the instrument's four cylinders.
    assert_eq!(view.part_count(), 8 * 3 + 4);
}

/// Unset, the drawing tolerance is half a pixel's side at the camera's target (pinhole:
/// 2 d tan(fov/2) / height per pixel); set, it is kept; out of range, refused at its key.
#[test]
fn the_mesh_tolerance_defaults_to_half_a_pixel_at_the_target() {
    let urdf = repository().join("assets/robots/gen3_7dof_instrument.urdf");
    let s = scene(&urdf, &[]);
    let c = &s.video.camera;
    let pixel = 2.0 * (c.target - c.eye).norm() * (c.fov_y_rad / 2.0).tan() / s.video.height as f64;
    assert!((s.video.mesh_tolerance_m - pixel / 2.0).abs() < 1e-15);
    assert_eq!(
        scene(&urdf, &["video.mesh_tolerance_m=0.003"])
            .video
            .mesh_tolerance_m,
        0.003
    );
    let path = repository().join("scenes/paper-velocity.toml");
    for bad in ["-0.001", "0.5", "nan"] {
        let set = [format!("video.mesh_tolerance_m={bad}")];
        let err = Scene::load(&path, &set).err().unwrap().to_string();
        assert!(err.contains("video.mesh_tolerance_m"), "{bad}: {err}");
    }
}
