//! The pinhole camera: world (base frame, z up) to clip space with wgpu's conventions
//! (right-handed view, depth 0 at the near plane, 1 at the far plane).
//!
//! ```
//! use nalgebra::{Point3, Vector3, Vector4};
//! use pivot_render::camera::Camera;
//! use pivot_twin::scene::CameraSettings;
//!
//! let settings = CameraSettings {
//!     eye: Point3::new(1.6, -1.4, 0.9),
//!     target: Point3::new(0.2, 0.0, 0.3),
//!     up: Vector3::z(),
//!     fov_y_rad: 0.8,
//! };
//! let camera = Camera::new(&settings, 1280, 720);
//! // The point looked at lands in the middle of the picture, between the clip planes.
//! let t = settings.target;
//! let clip: Vector4<f64> = camera.view_projection() * Vector4::new(t.x, t.y, t.z, 1.0);
//! let (x, y, depth) = (clip.x / clip.w, clip.y / clip.w, clip.z / clip.w);
//! assert!(x.abs() < 1e-12 && y.abs() < 1e-12 && depth > 0.0 && depth < 1.0);
//! ```

use nalgebra::{Matrix4, Point3, Vector3};
use pivot_twin::scene::CameraSettings;

/// A camera for one picture size.
#[derive(Clone, Debug)]
pub struct Camera {
    pub eye: Point3<f64>,
    pub target: Point3<f64>,
    pub up: Vector3<f64>,
    pub fov_y_rad: f64,
    /// Width / height.
    pub aspect: f64,
    /// Clip planes (m).
    pub near: f64,
    pub far: f64,
}

impl Camera {
    pub fn new(settings: &CameraSettings, width: u32, height: u32) -> Camera {
        let distance = (settings.target - settings.eye).norm();
        Camera {
            eye: settings.eye,
            target: settings.target,
            up: settings.up,
            fov_y_rad: settings.fov_y_rad,
            aspect: width as f64 / height as f64,
            near: (distance * 1e-3).max(1e-3),
            far: distance * 20.0 + 10.0,
        }
    }

    /// World → view (camera looks along −z, y up).
    pub fn view(&self) -> Matrix4<f64> {
        Matrix4::look_at_rh(&self.eye, &self.target, &self.up)
    }

    /// View → clip, depth mapped to [0, 1].
    pub fn projection(&self) -> Matrix4<f64> {
        let f = 1.0 / (self.fov_y_rad / 2.0).tan();
        let (n, far) = (self.near, self.far);
        let mut p = Matrix4::zeros();
        p[(0, 0)] = f / self.aspect;
        p[(1, 1)] = f;
        p[(2, 2)] = far / (n - far);
        p[(2, 3)] = n * far / (n - far);
        p[(3, 2)] = -1.0;
        p
    }

    pub fn view_projection(&self) -> Matrix4<f64> {
        self.projection() * self.view()
    }

    /// Where the key light comes from (unit, world): above and to the left of the camera,
    /// so that faces turned to the viewer are lit but not flat.
    pub fn light_direction(&self) -> Vector3<f64> {
        let back = (self.eye - self.target).normalize();
        let right = self.up.cross(&back).normalize();
        let up = back.cross(&right);
        (back * 1.0 + up * 0.6 - right * 0.4).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clip transform agrees with a plain pinhole model: pixel = centre ± f·(x, y)/depth.
    #[test]
    fn projection_matches_a_pinhole_camera() {
        let settings = CameraSettings {
            eye: Point3::new(1.2, -0.8, 0.9),
            target: Point3::new(0.1, 0.2, 0.3),
            up: Vector3::z(),
            fov_y_rad: 0.7,
        };
        let (w, h) = (1280.0, 720.0);
        let cam = Camera::new(&settings, 1280, 720);
        let vp = cam.view_projection();
        let forward = (settings.target - settings.eye).normalize();
        let right = forward.cross(&Vector3::z()).normalize();
        let up = right.cross(&forward);
        let f = (h / 2.0) / (0.35f64).tan();
        for p in [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.3, 0.1, 0.8),
            Point3::new(-0.2, 0.5, 0.1),
        ] {
            let d = p - settings.eye;
            let depth = d.dot(&forward);
            let (px, py) = (
                w / 2.0 + f * d.dot(&right) / depth,
                h / 2.0 - f * d.dot(&up) / depth,
            );
            let clip = vp * p.to_homogeneous();
            let ndc = clip.xyz() / clip.w;
            let (qx, qy) = ((ndc.x + 1.0) / 2.0 * w, (1.0 - ndc.y) / 2.0 * h);
            assert!((px - qx).abs() < 1e-9 && (py - qy).abs() < 1e-9);
            assert!(ndc.z > 0.0 && ndc.z < 1.0);
        }
    }
}
