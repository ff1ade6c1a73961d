//! What a 3D panel needs to draw the scene with no set-up: the body wall, the registered
//! RCM point and the cannula at rest, as markers in the base frame.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use pivot_twin::Scene;

use crate::messages::Marker;

/// The body wall (a thin slab), the RCM point (a sphere) and the cannula (a cylinder).
pub fn scene_markers(scene: &Scene) -> Vec<Marker<'static>> {
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &scene.port_axis)
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let (centre, radius, length) = match &scene.physics {
        Some(p) => {
            let t = &p.trocar;
            let r = t.shaft_radius_m + t.clearance_m + 2.0 * t.capsule_radius_m;
            (t.centre, r, t.length_m)
        }
        None => (scene.trocar, 0.0085, 0.04),
    };
    let at = |p: nalgebra::Point3<f64>, r: UnitQuaternion<f64>| {
        Isometry3::from_parts(Translation3::from(p.coords), r)
    };
    vec![
        Marker {
            ns: "body_wall",
            id: 0,
            kind: 1,
            pose: at(scene.trocar, UnitQuaternion::identity()),
            scale: Vector3::new(0.16, 0.16, 0.006),
            rgba: [0.8, 0.42, 0.33, 0.35],
            points: &[],
        },
        Marker {
            ns: "rcm_point",
            id: 1,
            kind: 2,
            pose: at(scene.trocar, UnitQuaternion::identity()),
            scale: Vector3::repeat(0.008),
            rgba: [0.85, 0.05, 0.05, 1.0],
            points: &[],
        },
        Marker {
            ns: "cannula",
            id: 2,
            kind: 3,
            pose: at(centre, rotation),
            scale: Vector3::new(2.0 * radius, 2.0 * radius, length),
            rgba: [0.25, 0.27, 0.3, 0.55],
            points: &[],
        },
    ]
}
