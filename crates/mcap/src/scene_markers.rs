//! What a 3D panel needs to draw the scene with no set-up: the body wall, the registered
//! RCM point and the cannula at rest, as markers in the base frame.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use pivot_twin::Scene;

use crate::messages::Marker;

/// The body wall (a thin slab), the RCM point (a sphere) and the cannula (a cylinder).
pub fn scene_markers(scene: &Scene) -> Vec<Marker<'static>> {
    let cannula = scene.cannula();
    let at = |p: nalgebra::Point3<f64>| {
        Isometry3::from_parts(Translation3::from(p.coords), UnitQuaternion::identity())
    };
    vec![
        Marker {
            ns: "body_wall",
            id: 0,
            kind: 1,
            pose: at(scene.trocar),
            scale: Vector3::new(0.16, 0.16, 0.006),
            rgba: [0.8, 0.42, 0.33, 0.35],
            points: &[],
        },
        Marker {
            ns: "rcm_point",
            id: 1,
            kind: 2,
            pose: at(scene.trocar),
            scale: Vector3::repeat(0.008),
            rgba: [0.85, 0.05, 0.05, 1.0],
            points: &[],
        },
        Marker {
            ns: "cannula",
            id: 2,
            kind: 3,
            pose: cannula.rest,
            scale: Vector3::new(
                2.0 * cannula.radius_m,
                2.0 * cannula.radius_m,
                cannula.length_m,
            ),
            rgba: [0.25, 0.27, 0.3, 0.55],
            points: &[],
        },
    ]
}
