//! The ROS 2 messages of a recording, written into a [`Cdr`] buffer field by field in
//! their definitions' order ([`crate::schemas`]).

use nalgebra::{Isometry3, Point3, Vector3};

use crate::cdr::Cdr;
use crate::row::PeriodRow;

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

/// `geometry_msgs/WrenchStamped`: force (N) and torque (N m) in `frame`.
pub fn wrench_stamped(c: &mut Cdr, t_s: f64, frame: &str, force: &[f64; 3], torque: &[f64; 3]) {
    c.begin();
    header(c, t_s, frame);
    for &v in force.iter().chain(torque) {
        c.f64(v);
    }
}

/// `pivot_msgs/Event`: a safety event's `phase` ("start" or "end").
pub fn event(c: &mut Cdr, t_s: f64, name: &str, phase: &str) {
    c.begin();
    header(c, t_s, "");
    c.string(name).string(phase);
}

/// `pivot_msgs/Period`: the period's controller record, as log.csv has it.
pub fn period(c: &mut Cdr, row: &PeriodRow) {
    c.begin();
    header(c, row.t_s, "");
    c.f64(row.t_s);
    for t in 0..2 {
        c.f64(row.scale[t]).string(row.status[t].name());
    }
    let joints = row.q_cmd.len();
    let saturated = |j: &usize| (row.saturated >> j) & 1 == 1;
    c.count((0..joints).filter(saturated).count());
    for j in (0..joints).filter(saturated) {
        c.u32(j as u32);
    }
    c.f64(row.rcm_error_m)
        .f64(row.insertion_depth_m)
        .f64(row.deviation_rad);
    c.bool(row.estop)
        .bool(row.held)
        .bool(row.rcm_lost)
        .bool(row.insertion_limited);
    c.f64s(&row.box_lo).f64s(&row.box_hi);
    let port = row.port.map_or([f64::NAN; 4], |p| {
        [
            p.lateral_offset_m,
            p.insertion_depth_m,
            p.contact_force_n,
            p.trocar_displacement_m,
        ]
    });
    for v in port {
        c.f64(v);
    }
}
