//! The ROS 2 messages of a recording, written into a [`Cdr`] buffer field by field in
//! their definitions' order ([`crate::schemas`]).

use nalgebra::{Isometry3, Point3, Vector3};

use crate::cdr::Cdr;

/// `builtin_interfaces/Time` of `t_s` seconds (t ≥ 0).
pub fn time(c: &mut Cdr, t_s: f64) {
    let ns = nanoseconds(t_s);
    c.i32((ns / 1_000_000_000) as i32)
        .u32((ns % 1_000_000_000) as u32);
}

/// `t_s` in whole nanoseconds (the MCAP log time).
pub fn nanoseconds(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

pub fn header(c: &mut Cdr, t_s: f64, frame: &str) {
    time(c, t_s);
    c.string(frame);
}

pub fn string(c: &mut Cdr, s: &str) {
    c.begin().string(s);
}

/// `sensor_msgs/JointState` without efforts.
pub fn joint_state(c: &mut Cdr, t_s: f64, names: &[String], q: &[f64], dq: &[f64]) {
    c.begin();
    header(c, t_s, "");
    c.count(names.len());
    for n in names {
        c.string(n);
    }
    c.f64s(q).f64s(dq).count(0);
}

fn vector3(c: &mut Cdr, v: &Vector3<f64>) {
    c.f64(v.x).f64(v.y).f64(v.z);
}

fn pose(c: &mut Cdr, p: &Isometry3<f64>) {
    vector3(c, &p.translation.vector);
    let q = p.rotation.coords; // (x, y, z, w)
    c.f64(q.x).f64(q.y).f64(q.z).f64(q.w);
}

/// Starts a `tf2_msgs/TFMessage` of `count` transforms, each written by [`transform`].
pub fn tf_message(c: &mut Cdr, count: usize) {
    c.begin().count(count);
}

/// One `geometry_msgs/TransformStamped` of a TF message: `child` in `parent`'s frame.
pub fn transform(c: &mut Cdr, t_s: f64, parent: &str, child: &str, p: &Isometry3<f64>) {
    header(c, t_s, parent);
    c.string(child);
    pose(c, p);
}

/// `geometry_msgs/TwistStamped`: linear then angular, in `frame`.
pub fn twist_stamped(c: &mut Cdr, t_s: f64, frame: &str, twist: &[f64]) {
    c.begin();
    header(c, t_s, frame);
    for &v in &twist[..6] {
        c.f64(v);
    }
}

/// A `visualization_msgs/Marker` of one of the simple kinds.
pub struct Marker<'a> {
    pub ns: &'a str,
    pub id: i32,
    /// 1 cube, 2 sphere, 3 cylinder (along z), 4 line strip.
    pub kind: i32,
    pub pose: Isometry3<f64>,
    /// Full sizes along the marker's axes (m); a line strip's width in x.
    pub scale: Vector3<f64>,
    /// sRGB and opacity.
    pub rgba: [f32; 4],
    pub points: &'a [Point3<f64>],
}

/// `visualization_msgs/MarkerArray`, every marker added (action 0), forever, in `frame`.
pub fn marker_array(c: &mut Cdr, t_s: f64, frame: &str, markers: &[Marker]) {
    c.begin().count(markers.len());
    for m in markers {
        header(c, t_s, frame);
        c.string(m.ns).i32(m.id).i32(m.kind).i32(0);
        pose(c, &m.pose);
        vector3(c, &m.scale);
        for v in m.rgba {
            c.f32(v);
        }
        c.i32(0).u32(0).bool(false);
        c.count(m.points.len());
        for p in m.points {
            vector3(c, &p.coords);
        }
        c.count(0).string("").string("").bool(false);
    }
}
