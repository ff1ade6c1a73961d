//! The `[video]` section resolved: a default camera sees everything it frames, the port
//! close-up sits on the registered trocar point, and bad values name their key.

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use pivot_twin::scene::CameraSettings;
use pivot_twin::Scene;

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml")
}

fn load(sets: &[&str]) -> Result<Scene, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::load(&paper(), &sets).map_err(|e| e.to_string())
}

/// Normalised picture coordinates in [-1, 1] of `p` (pinhole, independent of the renderer).
fn on_picture(c: &CameraSettings, aspect: f64, p: &Point3<f64>) -> (f64, f64) {
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(&c.up).normalize();
    let up = right.cross(&forward);
    let d = p - c.eye;
    let depth = d.dot(&forward);
    let t = (c.fov_y_rad / 2.0).tan();
    (d.dot(&right) / depth / (t * aspect), d.dot(&up) / depth / t)
}

#[test]
fn the_default_camera_shows_every_link_and_the_trocar() {
    let scene = load(&[]).unwrap();
    let v = &scene.video;
    let aspect = v.width as f64 / v.height as f64;
    let mut data = scene.chain.new_data();
    scene
        .chain
        .forward_kinematics(&scene.initial_q, &mut data)
        .unwrap();
    let mut points: Vec<Point3<f64>> = scene
        .chain
        .link_names()
        .iter()
        .map(|l| {
            Point3::from(
                data.link_pose(scene.chain.link(l).unwrap())
                    .translation
                    .vector,
            )
        })
        .collect();
    points.push(scene.trocar);
    for p in &points {
        let (x, y) = on_picture(&v.camera, aspect, p);
        assert!(
            x.abs() < 0.95 && y.abs() < 0.95,
            "{p} falls at ({x:.2}, {y:.2})"
        );
    }
}

#[test]
fn the_port_view_looks_at_the_registered_trocar_from_close_by() {
    let robot = load(&[]).unwrap();
    let port = load(&["video.camera.view=\"port\""]).unwrap();
    let c = &port.video.camera;
    assert!((c.target - port.trocar).norm() < 1e-12);
    let (near, far) = (
        (c.eye - c.target).norm(),
        (robot.video.camera.eye - robot.video.camera.target).norm(),
    );
    assert!(
        near < far / 3.0,
        "close-up at {near} m, robot view at {far} m"
    );
    // A point 0.1 m from the port, across the view, is still in the picture.
    let forward = (c.target - c.eye).normalize();
    let across = forward.cross(&c.up).normalize();
    let aspect = port.video.width as f64 / port.video.height as f64;
    let (x, y) = on_picture(c, aspect, &(port.trocar + across * 0.1));
    assert!(x.abs() < 1.0 && y.abs() < 1e-9, "({x}, {y})");
}

#[test]
fn bad_video_values_name_their_key() {
    for (set, key) in [
        ("video.camera.view=\"top\"", "video.camera.view"),
        ("video.msaa=2", "video.msaa"),
        ("video.camera.fov_deg=0.5", "video.camera.fov_deg"),
        ("video.camera.up=[0, 0, 0]", "video.camera.up"),
        ("video.bitrate_bps=100", "video.bitrate_bps"),
    ] {
        let message = load(&[set])
            .err()
            .unwrap_or_else(|| panic!("{set} accepted"));
        assert!(message.contains(key), "{set}: {message}");
    }
    // The eye given on the line it looks along: up cannot be parallel to the view.
    let message = load(&[
        "video.camera.eye_m=[0, 0, 3]",
        "video.camera.target_m=[0, 0, 0]",
    ])
    .err()
    .unwrap();
    assert!(message.contains("video.camera.up"), "{message}");
}
