//! The `[video]` section resolved: frame rate, size and a camera that always exists (a
//! framing of the robot and the trocar when the scene gives none).

use nalgebra::{Point3, Vector3};

use super::locate::{finite3, Locator};
use super::schema::{CameraSection, CameraView, VideoSection};
pub use super::schema::{DrawnGeometry, MissingMesh};
use super::SceneError;

/// How a run is rendered.
#[derive(Clone, Debug, PartialEq)]
pub struct VideoSettings {
    /// Frames per second of simulated time.
    pub fps: f64,
    /// Pixels; both even.
    pub width: u32,
    pub height: u32,
    /// Samples per pixel (1 or 4).
    pub msaa: u32,
    pub bitrate_bps: u32,
    /// Burn a status line into each frame.
    pub hud: bool,
    pub robot: DrawnGeometry,
    pub missing_mesh: MissingMesh,
    /// Drawn meshes are simplified to this distance from their files' surfaces (m).
    pub mesh_tolerance_m: f64,
    pub camera: CameraSettings,
}

/// A pinhole camera in the base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSettings {
    pub eye: Point3<f64>,
    pub target: Point3<f64>,
    /// Unit, not parallel to the viewing direction.
    pub up: Vector3<f64>,
    /// Vertical field of view (rad).
    pub fov_y_rad: f64,
}

/// The largest picture side we accept (pixels); GPUs guarantee 8192.
const MAX_SIDE: u32 = 8192;

/// Half the size of the port close-up (m): the cannula and the tip's reach around it.
const PORT_VIEW_RADIUS_M: f64 = 0.12;

/// Checks the section; `robot` (base frame) are the points the robot view must show.
pub(super) fn video_settings(
    v: &VideoSection,
    period_s: f64,
    robot: &[Point3<f64>],
    port: &Point3<f64>,
    at: &Locator,
) -> Result<VideoSettings, SceneError> {
    at.positive(&[("video.fps", v.fps)])?;
    // The default frame rate follows a slow control loop down; a rate the user wrote is
    // checked against it.
    let rate_hz = 1.0 / period_s;
    let fps = if at.written("video.fps") {
        v.fps
    } else {
        v.fps.min(rate_hz)
    };
    if fps > rate_hz + 1e-9 {
        return Err(at.error(
            "video.fps",
            format!(
                "{fps} frames/s is faster than the control loop ({} Hz)",
                super::checks::readable(rate_hz)
            ),
        ));
    }
    let [width, height] = v.size;
    for (i, side) in [width, height].into_iter().enumerate() {
        if !(16..=MAX_SIDE).contains(&side) || !side.is_multiple_of(2) {
            return Err(at.error(
                &format!("video.size[{i}]"),
                format!("{side} px: sides must be even and within 16..={MAX_SIDE}"),
            ));
        }
    }
    if v.msaa != 1 && v.msaa != 4 {
        return Err(at.error("video.msaa", format!("{} samples: use 1 or 4", v.msaa)));
    }
    if v.bitrate_bps < 10_000 {
        return Err(at.error(
            "video.bitrate_bps",
            format!("{} bit/s is too low for a picture", v.bitrate_bps),
        ));
    }
    let aspect = f64::from(width) / f64::from(height);
    let camera = camera(&v.camera, aspect, robot, port, at)?;
    let mesh_tolerance_m = match v.mesh_tolerance_m {
        Some(t) if t.is_finite() && (0.0..=0.05).contains(&t) => t,
        Some(t) => {
            return Err(at.error(
                "video.mesh_tolerance_m",
                format!("{t} m: use 0 (as drawn in the file) up to 0.05 m"),
            ))
        }
        None => half_pixel_at_target(&camera, height),
    };
    Ok(VideoSettings {
        fps,
        width,
        height,
        msaa: v.msaa,
        bitrate_bps: v.bitrate_bps,
        hud: v.hud,
        robot: v.robot,
        missing_mesh: v.missing_mesh,
        mesh_tolerance_m,
        camera,
    })
}

/// Half the side of a pixel at the camera's target (m), within 0.1–2 mm: the simplified
/// meshes differ from their files by less than a pixel where the picture looks.
fn half_pixel_at_target(camera: &CameraSettings, height: u32) -> f64 {
    let distance = (camera.target - camera.eye).norm();
    let pixel = 2.0 * distance * (camera.fov_y_rad / 2.0).tan() / f64::from(height);
    (pixel / 2.0).clamp(1e-4, 2e-3)
}

/// The camera: as the scene places it, or framing what its view names at `aspect`
/// (width / height).
fn camera(
    c: &CameraSection,
    aspect: f64,
    robot: &[Point3<f64>],
    port: &Point3<f64>,
    at: &Locator,
) -> Result<CameraSettings, SceneError> {
    let fov = c.fov_deg;
    if !(fov.is_finite() && fov > 1.0 && fov < 170.0) {
        return Err(at.error(
            "video.camera.fov_deg",
            format!("{fov}° must lie between 1° and 170°"),
        ));
    }
    let fov_y_rad = fov.to_radians();
    let up = finite3("video.camera.up", c.up, at)?;
    if up.norm() < 1e-9 {
        return Err(at.error("video.camera.up", "must not be zero"));
    }
    let up = up.normalize();
    let framing = match c.view {
        CameraView::Robot => Framing::of(robot),
        CameraView::Port => Framing {
            centre: *port,
            radius: PORT_VIEW_RADIUS_M,
        },
    };
    let target = match c.target_m {
        Some(t) => Point3::from(finite3("video.camera.target_m", t, at)?),
        None => framing.centre,
    };
    let eye = match c.eye_m {
        Some(e) => Point3::from(finite3("video.camera.eye_m", e, at)?),
        None => framing.eye(&target, &up, fov_y_rad, aspect),
    };
    let view = target - eye;
    if view.norm() < 1e-6 {
        return Err(at.error("video.camera.eye_m", "the eye sits on the target"));
    }
    if view.normalize().cross(&up).norm() < 1e-6 {
        return Err(at.error(
            "video.camera.up",
            "is parallel to the viewing direction (eye → target)",
        ));
    }
    Ok(CameraSettings {
        eye,
        target,
        up,
        fov_y_rad,
    })
}

/// A bounding sphere of the points of interest.
struct Framing {
    centre: Point3<f64>,
    radius: f64,
}

impl Framing {
    fn of(points: &[Point3<f64>]) -> Framing {
        let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for p in points {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        if points.is_empty() {
            (lo, hi) = (Vector3::zeros(), Vector3::zeros());
        }
        Framing {
            centre: Point3::from((lo + hi) / 2.0),
            radius: ((hi - lo).norm() / 2.0).max(0.1),
        }
    }

    /// From the front right, a little above, far enough that the sphere fits the picture.
    fn eye(&self, target: &Point3<f64>, up: &Vector3<f64>, fov_y: f64, aspect: f64) -> Point3<f64> {
        let fov_x = 2.0 * ((fov_y / 2.0).tan() * aspect).atan();
        let half = fov_y.min(fov_x) / 2.0;
        let distance = 1.15 * self.radius / half.sin();
        // Any horizontal direction with a view from above; fixed so videos compare.
        let side = if up.cross(&Vector3::x()).norm() > 0.1 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let across = up.cross(&side).normalize();
        let direction = (side * 0.8 - across * 1.0 + up * 0.45).normalize();
        target + direction * distance
    }
}
