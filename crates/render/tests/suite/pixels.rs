//! Headless pictures checked pixel by pixel against what the scene must look like: the
//! background where nothing is, and the instrument's own shaded colour where its tip
//! projects (an independent pinhole projection and the lighting model worked by hand).

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use pivot_render::renderer::SHADING;
use pivot_render::robot_view::{linear_to_srgb, srgb_to_linear, BACKGROUND_SRGB};
use pivot_render::{Camera, FrameContent, Gpu, RenderSize, Renderer, RobotView};
use pivot_twin::scene::CameraSettings;
use pivot_twin::Scene;

/// The instrument's material in the URDF (sRGB).
const INSTRUMENT_SRGB: [f64; 3] = [0.15, 0.35, 0.85];

fn scene() -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    Scene::load(&path, &["plant=\"ideal\"".to_string()]).expect("bundled scene loads")
}

struct Picture {
    width: u32,
    rgba: Vec<u8>,
}

impl Picture {
    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2]]
    }
}

fn render(scene: &Scene, camera: &CameraSettings, width: u32, height: u32) -> (Camera, Picture) {
    let gpu = Gpu::headless().expect("a Vulkan or GL adapter (CI installs lavapipe)");
    let size = RenderSize {
        width,
        height,
        msaa: 4,
    };
    let mut renderer = Renderer::new(gpu, size, BACKGROUND_SRGB).unwrap();
    let mut view = RobotView::new(scene).unwrap();
    let mut content = FrameContent::default();
    view.set_pose(&scene.initial_q).unwrap();
    view.fill(&mut content, None, &[]);
    let camera = Camera::new(camera, width, height);
    let mut rgba = Vec::new();
    renderer.render(&camera, &mut content, &mut rgba).unwrap();
    assert_eq!(rgba.len(), (width * height * 4) as usize);
    (camera, Picture { width, rgba })
}

/// Pixel coordinates (x right, y down, pixel centres at +0.5) of a world point.
fn pinhole(c: &CameraSettings, width: u32, height: u32, p: &Point3<f64>) -> (f64, f64) {
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(&c.up).normalize();
    let up = right.cross(&forward);
    let f = (height as f64 / 2.0) / (c.fov_y_rad / 2.0).tan();
    let d = p - c.eye;
    let depth = d.dot(&forward);
    (
        width as f64 / 2.0 + f * d.dot(&right) / depth,
        height as f64 / 2.0 - f * d.dot(&up) / depth,
    )
}

fn assert_close(got: [u8; 3], want: [f64; 3], tolerance: f64, what: &str) {
    for k in 0..3 {
        assert!(
            (got[k] as f64 - want[k]).abs() <= tolerance,
            "{what}: pixel {got:?}, expected {want:?} (±{tolerance})"
        );
    }
}

#[test]
fn the_instrument_tip_shows_its_own_shaded_colour_and_the_rest_is_background() {
    let scene = scene();
    let mut view = RobotView::new(&scene).unwrap();
    view.set_pose(&scene.initial_q).unwrap();
    let tip_pose = view.tip();
    let tip = Point3::from(tip_pose.translation.vector);
    // The tip is the centre of the last link's end cap, whose normal is the tool axis.
    let axis = tip_pose.rotation * Vector3::z();
    let side = axis.cross(&Vector3::x()).normalize();
    let across = axis.cross(&side);
    // In front of the cap, 50° off its axis, 6 cm away; the tip off the picture's centre.
    let (s, c) = 50f64.to_radians().sin_cos();
    let camera = CameraSettings {
        eye: tip + (axis * c + side * s) * 0.06,
        target: tip + across * 0.008,
        up: across,
        fov_y_rad: 40f64.to_radians(),
    };
    let (width, height) = (640, 480);
    let (cam, picture) = render(&scene, &camera, width, height);
    let (px, py) = pinhole(&camera, width, height, &tip);
    let off_centre = (px - width as f64 / 2.0).hypot(py - height as f64 / 2.0);
    assert!(
        off_centre > 40.0,
        "the tip must sit off-centre ({off_centre} px)"
    );
    let (x, y) = (px.floor() as u32, py.floor() as u32);

    // Blinn-Phong at the cap by hand, in linear light, then sRGB-encoded.
    let n = axis;
    let l = cam.light_direction();
    let v = (camera.eye - tip).normalize();
    let h = (l + v).normalize();
    let [ambient, diffuse, specular, shininess] = SHADING.map(f64::from);
    let lambert = n.dot(&l).max(0.0);
    assert!(lambert > 0.2, "the cap must face the light in this set-up");
    let highlight = specular * n.dot(&h).max(0.0).powf(shininess);
    let want = INSTRUMENT_SRGB.map(|c| {
        255.0 * linear_to_srgb(srgb_to_linear(c) * (ambient + diffuse * lambert) + highlight)
    });
    assert_close(picture.pixel(x, y), want, 3.0, "instrument tip");
    // The pixel is the instrument's blue, not the arm's grey or the background.
    let [r, _, b] = picture.pixel(x, y);
    assert!(b as f64 > 1.5 * r as f64);

    // The scene's own camera: its upper corners show the background exactly.
    let background = BACKGROUND_SRGB.map(|c| 255.0 * c);
    let (_, wide) = render(&scene, &scene.video.camera, 320, 180);
    assert_close(wide.pixel(1, 1), background, 1.0, "background (top left)");
    assert_close(
        wide.pixel(318, 1),
        background,
        1.0,
        "background (top right)",
    );
}
