//! Where the links' shapes touch the free bodies' shapes: closed forms for rounded
//! segments (capsules and balls), Parry's query for the rest.

use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::math::Pose;
use rapier3d_f64::parry::query;
use rapier3d_f64::prelude::*;

/// A collider's surface: its shape, its pose in its body and its friction.
#[derive(Clone)]
pub(super) struct Surface {
    pub shape: SharedShape,
    /// A capsule's or a ball's core segment (shape frame; a ball's is a point) and
    /// radius: their contacts are closed forms. Other shapes go to Parry's general query.
    pub core: Option<(DVec3, DVec3, f64)>,
    pub in_body: Pose,
    pub friction: f64,
    pub rule: CoefficientCombineRule,
}

impl Surface {
    pub fn of(collider: &Collider) -> Self {
        let shape = collider.shared_shape().clone();
        let core = if let Some(c) = shape.as_capsule() {
            Some((c.segment.a, c.segment.b, c.radius))
        } else {
            shape
                .as_ball()
                .map(|b| (DVec3::ZERO, DVec3::ZERO, b.radius))
        };
        Surface {
            shape,
            core,
            in_body: collider.position_wrt_parent().copied().unwrap_or_default(),
            friction: collider.friction(),
            rule: collider.friction_combine_rule(),
        }
    }
}

/// Where two shapes touch or nearly do (world frame).
pub(super) struct Touch {
    /// On the first shape's surface, on the second's.
    pub point1: DVec3,
    pub point2: DVec3,
    /// Unit, from the second shape towards the first.
    pub normal: DVec3,
    /// Signed distance between the surfaces (m; negative: overlapping).
    pub gap: f64,
}

/// The contact of `a` at `pose_a` with `b` at `pose_b` within `prediction` (m): closed
/// form for two rounded segments, Parry's query otherwise.
pub(super) fn touch(
    a: &Surface,
    pose_a: &Pose,
    b: &Surface,
    pose_b: &Pose,
    prediction: f64,
) -> Option<Touch> {
    if let (Some((a0, a1, ra)), Some((b0, b1, rb))) = (a.core, b.core) {
        let (p, q) = closest_on_segments(
            pose_a.transform_point(a0),
            pose_a.transform_point(a1),
            pose_b.transform_point(b0),
            pose_b.transform_point(b1),
        );
        let between = p - q;
        let d = between.length();
        // Centre lines crossing: no direction to push along; let Parry decide.
        if d > 1e-12 {
            let gap = d - ra - rb;
            if gap > prediction {
                return None;
            }
            let normal = between / d;
            return Some(Touch {
                point1: p - normal * ra,
                point2: q + normal * rb,
                normal,
                gap,
            });
        }
    }
    let c = query::contact(pose_a, &*a.shape, pose_b, &*b.shape, prediction).ok()??;
    Some(Touch {
        point1: c.point1,
        point2: c.point2,
        normal: c.normal2,
        gap: c.dist,
    })
}

/// The closest points of segments p0–p1 and q0–q1, on each.
pub(super) fn closest_on_segments(p0: DVec3, p1: DVec3, q0: DVec3, q1: DVec3) -> (DVec3, DVec3) {
    let (u, v, w) = (p1 - p0, q1 - q0, p0 - q0);
    let (uu, vv, uv, uw, vw) = (u.dot(u), v.dot(v), u.dot(v), u.dot(w), v.dot(w));
    const POINT: f64 = 1e-24;
    // The parameter on p0–p1 for a given point, clamped to the segment.
    let on_p = |t: f64| -> f64 {
        if uu <= POINT {
            0.0
        } else {
            ((t * uv - uw) / uu).clamp(0.0, 1.0)
        }
    };
    let (s, t) = if vv <= POINT {
        (on_p(0.0), 0.0)
    } else {
        let det = uu * vv - uv * uv;
        // Unclamped minimum on the lines, s clamped first (0 for parallel lines) ...
        let s = if det > POINT * uu.max(vv).max(1.0) {
            ((uv * vw - vv * uw) / det).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // ... then t for that s; if t leaves its segment, clamp it and redo s.
        let t = (uv * s + vw) / vv;
        if t < 0.0 {
            (on_p(0.0), 0.0)
        } else if t > 1.0 {
            (on_p(1.0), 1.0)
        } else {
            (s, t)
        }
    };
    (p0 + u * s, q0 + v * t)
}
