//! Frames placed by one axis: the rotation taking z onto a direction, as URDF shapes,
//! meshes drawn along z and the port's frame need.

use nalgebra::{UnitQuaternion, Vector3};

/// The rotation taking the z axis onto `direction` (a half-turn about x when it points
/// along −z, where the shortest rotation is not unique).
///
/// ```
/// use nalgebra::Vector3;
/// let r = pivot_kinematics::z_onto(&Vector3::new(0.0, 0.0, -2.0));
/// assert!((r * Vector3::z() + Vector3::z()).norm() < 1e-12);
/// ```
pub fn z_onto(direction: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), direction).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}
