//! The contact's geometry against Parry and against the optimality conditions.

use super::touch::{closest_on_segments, touch, Surface};
use super::*;
use rapier3d_f64::parry::query;

/// A small seeded generator, so the cases are the same every run.
struct Seeded(u64);

impl Seeded {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn vec(&mut self, size: f64) -> DVec3 {
        DVec3::new(self.unit() - 0.5, self.unit() - 0.5, self.unit() - 0.5) * (2.0 * size)
    }
}

/// The least centre-line distance of two surfaces' cores sampled on a grid (an upper
/// bound of the true least distance).
fn on_a_grid(a: &Surface, pose_a: &Pose, b: &Surface, pose_b: &Pose) -> f64 {
    const N: usize = 1000;
    let ends = |s: &Surface, pose: &Pose| {
        let (p0, p1, _) = s.core.unwrap();
        (pose.transform_point(p0), pose.transform_point(p1))
    };
    let ((a0, a1), (b0, b1)) = (ends(a, pose_a), ends(b, pose_b));
    let mut best = f64::MAX;
    for i in 0..=N {
        let p = a0 + (a1 - a0) * (i as f64 / N as f64);
        for j in 0..=N {
            best = best.min((p - (b0 + (b1 - b0) * (j as f64 / N as f64))).length());
        }
    }
    best
}

fn capsule(a: DVec3, b: DVec3, radius: f64) -> Surface {
    Surface::of(&ColliderBuilder::capsule_from_endpoints(a, b, radius).build())
}

/// The closed form for two capsules against Parry's general query (GJK and EPA), on
/// 2,000 seeded pairs around touching: the same contacts found, the same gap (to
/// 1e-9 m on at least 95 % of them, to GJK's tolerance on all) and normal, the points
/// on their surfaces. Deep overlaps (centre lines within a tenth of the radii) are left
/// out: there the deepest-penetration direction is ill-defined.
#[test]
fn rounded_segments_touch_as_parry_finds() {
    let mut rng = Seeded(0x9E37_79B9_7F4A_7C15);
    let (mut compared, mut agreed) = (0, 0);
    for _ in 0..2000 {
        let (ra, rb) = (0.001 + 0.004 * rng.unit(), 0.001 + 0.004 * rng.unit());
        let a = capsule(rng.vec(0.01), rng.vec(0.01), ra);
        let b = capsule(rng.vec(0.01), rng.vec(0.01), rb);
        let pose_a = Pose::from_parts(rng.vec(0.004), DQuat::from_scaled_axis(rng.vec(1.5)));
        let pose_b = Pose::from_parts(rng.vec(0.004), DQuat::from_scaled_axis(rng.vec(1.5)));
        let prediction = 0.002;
        let ours = touch(&a, &pose_a, &b, &pose_b, prediction);
        let parry = query::contact(&pose_a, &*a.shape, &pose_b, &*b.shape, prediction).unwrap();
        match (ours, parry) {
            (None, None) => {}
            (Some(t), Some(c)) => {
                if t.gap < -0.9 * (ra + rb) {
                    continue;
                }
                compared += 1;
                // Parry's GJK (EPA, for overlaps) stops at a tolerance of its own: where
                // it disagrees, the closed form's gap must be the smaller (it is the
                // distance of two points on the segments, so never below the minimum)
                // and no larger than a 1,001² grid over both segments finds.
                if (t.gap - c.dist).abs() < 1e-9 {
                    agreed += 1;
                    assert!((t.normal - c.normal2).length() < 1e-3, "normal");
                } else {
                    assert!(t.gap < c.dist, "gap {} above Parry's {}", t.gap, c.dist);
                    let grid = on_a_grid(&a, &pose_a, &b, &pose_b);
                    assert!(
                        t.gap <= grid - ra - rb + 1e-15,
                        "gap {} above the grid's",
                        t.gap
                    );
                }
                // The points on their own: each on its surface, a gap apart along
                // the normal.
                let surface = |s: &Surface, pose: &Pose, p: DVec3| {
                    let (p0, p1, _) = s.core.unwrap();
                    let segment = rapier3d_f64::parry::shape::Segment::new(
                        pose.transform_point(p0),
                        pose.transform_point(p1),
                    );
                    use rapier3d_f64::parry::query::PointQuery;
                    (segment.project_local_point(p, true).point - p).length()
                };
                assert!((surface(&a, &pose_a, t.point1) - ra).abs() < 1e-12);
                assert!((surface(&b, &pose_b, t.point2) - rb).abs() < 1e-12);
                assert!((t.point2 + t.normal * t.gap - t.point1).length() < 1e-12);
            }
            (ours, parry) => panic!(
                "one found a contact, the other not: {:?} against {:?}",
                ours.map(|t| t.gap),
                parry.map(|c| c.dist)
            ),
        }
    }
    assert!(compared > 300, "only {compared} pairs in contact range");
    assert!(
        agreed * 100 >= compared * 95,
        "the gap agreed to 1e-9 m on {agreed} of {compared} pairs"
    );
}

/// The closest points of two segments are the minimum of a convex quadratic over the
/// unit square, so the optimality conditions prove them: along each segment the
/// separation is square to it inside, and points away from the segment's end when
/// clamped there. 20,000 seeded pairs, parallel and point-like ones included.
#[test]
fn closest_points_of_segments_meet_the_optimality_conditions() {
    let mut rng = Seeded(0x2545_F491_4F6C_DD1D);
    for case in 0..20_000 {
        let (p0, mut p1, q0, mut q1) = (rng.vec(1.0), rng.vec(1.0), rng.vec(1.0), rng.vec(1.0));
        match case % 5 {
            0 => q1 = q0 + (p1 - p0) * 0.7,
            1 => p1 = p0,
            2 => q1 = q0,
            _ => {}
        }
        let (p, q) = closest_on_segments(p0, p1, q0, q1);
        let (u, v, d) = (p1 - p0, q1 - q0, p - q);
        let scale = 1e-12 * (1.0 + u.length() + v.length()) * (1.0 + d.length());
        let check = |along: DVec3, at: f64, sign: f64, what: &str| {
            let slope = sign * d.dot(along);
            if along.length_squared() < 1e-24 {
                return;
            }
            if at < 1e-12 {
                assert!(
                    slope >= -scale,
                    "case {case}: {what} at its start, slope {slope}"
                );
            } else if at > 1.0 - 1e-12 {
                assert!(
                    slope <= scale,
                    "case {case}: {what} at its end, slope {slope}"
                );
            } else {
                assert!(
                    slope.abs() <= scale,
                    "case {case}: {what} inside, slope {slope}"
                );
            }
        };
        let s = if u.length_squared() > 0.0 {
            (p - p0).dot(u) / u.length_squared()
        } else {
            0.0
        };
        let t = if v.length_squared() > 0.0 {
            (q - q0).dot(v) / v.length_squared()
        } else {
            0.0
        };
        assert!((-1e-12..=1.0 + 1e-12).contains(&s) && (-1e-12..=1.0 + 1e-12).contains(&t));
        check(u, s, 1.0, "p");
        check(v, t, -1.0, "q");
    }
}

/// The soft factors: a rigid row keeps its whole correction; a stiffer or shorter
/// spring tends to rigid; the two shares always sum to one.
#[test]
fn softness_tends_to_rigid_as_the_spring_stiffens() {
    let soft = Softness::of(30.0, 10.0, 1e-3);
    assert!((soft.mass + soft.impulse - 1.0).abs() < 1e-15);
    assert!(soft.mass > 0.0 && soft.mass < 1.0);
    let stiff = Softness::of(3e6, 10.0, 1e-3);
    assert!((stiff.mass - 1.0).abs() < 1e-6 && stiff.impulse < 1e-6);
    assert_eq!(Softness::default(), Softness::RIGID);
}
