//! nalgebra (our APIs) ↔ glam (Rapier 0.36 and Parry 0.31), at the plant boundary only.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::glamx::{DQuat, DVec3};
use rapier3d_f64::math::Pose;

pub fn vec(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

pub fn point(p: &Point3<f64>) -> DVec3 {
    DVec3::new(p.x, p.y, p.z)
}

pub fn quat(q: &UnitQuaternion<f64>) -> DQuat {
    DQuat::from_xyzw(q.i, q.j, q.k, q.w)
}

pub fn pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(vec(&iso.translation.vector), quat(&iso.rotation))
}

pub fn to_isometry(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

pub fn to_vector(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub fn to_point(v: DVec3) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}
