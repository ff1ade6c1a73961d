//! Pivot's own contact between the joint-space arm's links and the free bodies of the world
//! (the cannula), in place of Rapier's step: Parry finds the contacts, a small projected
//! Gauss–Seidel loop solves them on the free bodies alone (the links are kinematic, they
//! move as the arm's dynamics say), and the free bodies are integrated here with the forces
//! the scene put on them (the body wall). Why: with the arm's dynamics already outside
//! Rapier, its step is almost all that a period costs, and nearly all of that is spent on
//! one body and a dozen contacts.
//!
//! The contact model: speculative contacts within Rapier's prediction distance (a gap
//! may close, never beyond the surface), a penetration pushed out at Rapier's soft-contact
//! rate (`contact_softness`, capped at its largest corrective speed), Coulomb friction with
//! the colliders' coefficients combined by their rules, one point per pair of shapes.

use rapier3d_f64::glamx::{DQuat, DVec3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::parry::query;
use rapier3d_f64::prelude::*;

/// Gauss–Seidel sweeps over the contacts per step: one body and a few contacts converge in
/// far fewer; the sweeps cost nanoseconds each.
const SWEEPS: usize = 12;

/// A collider's surface: its shape, its pose in its body and its friction.
#[derive(Clone)]
struct Surface {
    shape: SharedShape,
    /// A capsule's or a ball's core segment (shape frame; a ball's is a point) and
    /// radius: their contacts are closed forms. Other shapes go to Parry's general query.
    core: Option<(DVec3, DVec3, f64)>,
    in_body: Pose,
    friction: f64,
    rule: CoefficientCombineRule,
}

impl Surface {
    fn of(collider: &Collider) -> Self {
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
struct Touch {
    /// On the first shape's surface, on the second's.
    point1: DVec3,
    point2: DVec3,
    /// Unit, from the second shape towards the first.
    normal: DVec3,
    /// Signed distance between the surfaces (m; negative: overlapping).
    gap: f64,
}

/// The contact of `a` at `pose_a` with `b` at `pose_b` within `prediction` (m): closed
/// form for two rounded segments, Parry's query otherwise.
fn touch(a: &Surface, pose_a: &Pose, b: &Surface, pose_b: &Pose, prediction: f64) -> Option<Touch> {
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
fn closest_on_segments(p0: DVec3, p1: DVec3, q0: DVec3, q1: DVec3) -> (DVec3, DVec3) {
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

/// A dynamic body that only pivot's contact moves.
struct FreeBody {
    handle: RigidBodyHandle,
    surfaces: Vec<Surface>,
    /// Radius about the body's origin that holds every surface (m).
    reach_m: f64,
}

/// One contact between a link and a free body, for one step.
#[derive(Clone, Copy, Default)]
struct Row {
    free: usize,
    /// The link's body (index among the arm's bodies) and the contact point in its frame
    /// at the step's start.
    link_body: usize,
    on_link: DVec3,
    /// From the free body's centre of mass to the contact point (world, m).
    arm: DVec3,
    /// Unit normal from the free body towards the link, and two tangents.
    normal: DVec3,
    tangents: [DVec3; 2],
    /// The link's velocity at the point over the step (m/s).
    link_velocity: DVec3,
    /// The separating speed the normal impulse must reach (m/s).
    target: f64,
    /// How hard the normal row is: the share of its correction applied and the share of
    /// its impulse given back each sweep (1 and 0: rigid, a speculative contact; soft for
    /// an overlap, see [`Softness`]).
    soft: Softness,
    mu: f64,
    /// Inverse effective masses of the free body along the normal and the tangents.
    inv_mass: [f64; 3],
    /// Accumulated impulses on the link: normal, tangents (N s).
    impulse: [f64; 3],
}

/// A soft constraint row's two factors, from a spring of natural frequency f and damping
/// ratio ζ over the step h (ω = 2πf): mass share hω(2ζ + hω) / (1 + hω(2ζ + hω)), impulse
/// share 1 / (1 + hω(2ζ + hω)). An overlap then settles like a spring-damper of those
/// figures on the row's mass, as Rapier's `contact_softness` makes its contacts do.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Softness {
    mass: f64,
    impulse: f64,
}

impl Softness {
    const RIGID: Softness = Softness {
        mass: 1.0,
        impulse: 0.0,
    };

    fn of(natural_frequency_hz: f64, damping_ratio: f64, h: f64) -> Self {
        let hw = h * natural_frequency_hz * std::f64::consts::TAU;
        let k = hw * (2.0 * damping_ratio + hw);
        Softness {
            mass: k / (1.0 + k),
            impulse: 1.0 / (1.0 + k),
        }
    }
}

impl Default for Softness {
    fn default() -> Self {
        Self::RIGID
    }
}

/// A free body's state during the solve.
#[derive(Clone, Copy, Default)]
struct Motion {
    com: DVec3,
    linvel: DVec3,
    angvel: DVec3,
    inv_mass: f64,
    inv_inertia: rapier3d_f64::parry::utils::SdpMatrix3<f64>,
}

impl Motion {
    fn velocity_at(&self, arm: DVec3) -> DVec3 {
        self.linvel + self.angvel.cross(arm)
    }

    fn inv_mass_along(&self, arm: DVec3, dir: DVec3) -> f64 {
        let r = arm.cross(dir);
        self.inv_mass + r.dot(self.inv_inertia * r)
    }

    /// Applies `impulse` (N s) at `arm` from the centre of mass.
    fn push(&mut self, arm: DVec3, impulse: DVec3) {
        self.linvel += impulse * self.inv_mass;
        self.angvel += self.inv_inertia * arm.cross(impulse);
    }
}

/// The contacts of the arm's links with the world's free bodies, and what they did in the
/// last step.
pub(crate) struct FreeBodyContacts {
    /// The arm's surfaces with the index of their body.
    links: Vec<(Surface, usize)>,
    free: Vec<FreeBody>,
    /// `world.bodies.len()` when the free bodies were gathered.
    gathered: usize,
    rows: Vec<Row>,
    motions: Vec<Motion>,
    /// Magnitude of the summed normal contact force on the free bodies in the last step
    /// (N): friction left out, as in what Rapier's contact pairs report
    /// (`ContactPair::total_impulse`), so both contact models log the same quantity.
    pub force_n: f64,
}

impl FreeBodyContacts {
    pub fn new(world: &PhysicsWorld, colliders: &[(ColliderHandle, usize)]) -> Self {
        FreeBodyContacts {
            links: colliders
                .iter()
                .map(|&(c, b)| (Surface::of(&world.colliders[c]), b))
                .collect(),
            free: Vec::new(),
            gathered: usize::MAX,
            rows: Vec::new(),
            motions: Vec::new(),
            force_n: 0.0,
        }
    }

    /// Every dynamic body of the world, gathered again when a body was added (set-up).
    /// Their mass properties are brought up to date here: Rapier does it in its step,
    /// which no longer runs.
    fn gather(&mut self, world: &mut PhysicsWorld) {
        if self.gathered == world.bodies.len() {
            return;
        }
        self.free.clear();
        for (_, body) in world.bodies.iter_mut() {
            if body.is_dynamic() {
                body.recompute_mass_properties_from_colliders(&world.colliders);
            }
        }
        for (handle, body) in world.bodies.iter() {
            if !body.is_dynamic() {
                continue;
            }
            let surfaces: Vec<Surface> = body
                .colliders()
                .iter()
                .map(|&c| Surface::of(&world.colliders[c]))
                .collect();
            let reach_m = surfaces
                .iter()
                .map(|s| {
                    let sphere = s.shape.compute_local_bounding_sphere();
                    s.in_body.transform_point(sphere.center).length() + sphere.radius
                })
                .fold(0.0, f64::max);
            self.free.push(FreeBody {
                handle,
                surfaces,
                reach_m,
            });
        }
        self.motions = vec![Motion::default(); self.free.len()];
        self.gathered = world.bodies.len();
    }

    /// One step of length `h` (s): the links move from their bodies' poses in `world` to
    /// `link_poses` (one per arm body, base frame); the free bodies meet them and move
    /// with their forces. Leaves the free bodies at their new poses and velocities in
    /// `world` (the links are not moved here), and returns each contact's force on its
    /// link (N, world) with the link's body and the point in that body's frame, through
    /// `on_link`.
    pub fn step(
        &mut self,
        world: &mut PhysicsWorld,
        bodies: &[RigidBodyHandle],
        link_poses: &[Pose],
        h: f64,
        mut on_link: impl FnMut(usize, DVec3, DVec3),
    ) {
        self.gather(world);
        let params = &world.integration_parameters;
        let prediction = params.prediction_distance();
        let push_out_rate = params.contact_softness.erp_inv_dt(h);
        let push_out_max = params.max_corrective_velocity();
        let overlap = Softness::of(
            params.contact_softness.natural_frequency,
            params.contact_softness.damping_ratio,
            h,
        );
        self.rows.clear();
        for (f, free) in self.free.iter().enumerate() {
            let rb = &world.bodies[free.handle];
            let pose = *rb.position();
            let mp = &rb.mass_properties().local_mprops;
            let inv_inertia = mp.world_inv_inertia(&pose.rotation);
            let motion = Motion {
                com: mp.world_com(&pose),
                linvel: rb.linvel() + rb.user_force() * (mp.inv_mass * h),
                angvel: rb.angvel() + inv_inertia * rb.user_torque() * h,
                inv_mass: mp.inv_mass,
                inv_inertia,
            };
            self.motions[f] = motion;
            for (link, b) in &self.links {
                let start = *world.bodies[bodies[*b]].position() * link.in_body;
                let sphere = link.shape.compute_local_bounding_sphere();
                let centre = start.transform_point(sphere.center);
                if (centre - pose.translation).length() > free.reach_m + sphere.radius + prediction
                {
                    continue;
                }
                for surface in &free.surfaces {
                    let at = pose * surface.in_body;
                    let Some(c) = touch(link, &start, surface, &at, prediction) else {
                        continue;
                    };
                    let normal = c.normal;
                    let on_link = world.bodies[bodies[*b]]
                        .position()
                        .inverse_transform_point(c.point1);
                    let body_end = link_poses[*b].transform_point(on_link);
                    let link_velocity = (body_end - c.point1) / h;
                    let (target, soft) = if c.gap > 0.0 {
                        (-c.gap / h, Softness::RIGID)
                    } else {
                        ((-c.gap * push_out_rate).min(push_out_max), overlap)
                    };
                    let arm = c.point2 - motion.com;
                    let (t1, t2) = normal.any_orthonormal_pair();
                    self.rows.push(Row {
                        free: f,
                        link_body: *b,
                        on_link,
                        arm,
                        normal,
                        tangents: [t1, t2],
                        link_velocity,
                        target,
                        soft,
                        mu: CoefficientCombineRule::combine(
                            link.friction,
                            surface.friction,
                            link.rule,
                            surface.rule,
                        ),
                        inv_mass: [
                            motion.inv_mass_along(arm, normal),
                            motion.inv_mass_along(arm, t1),
                            motion.inv_mass_along(arm, t2),
                        ],
                        impulse: [0.0; 3],
                    });
                }
            }
        }
        for _ in 0..SWEEPS {
            for row in self.rows.iter_mut() {
                solve_row(row, &mut self.motions[row.free]);
            }
        }
        let mut normal = DVec3::ZERO;
        for row in &self.rows {
            let on = row.normal * row.impulse[0]
                + row.tangents[0] * row.impulse[1]
                + row.tangents[1] * row.impulse[2];
            normal += row.normal * row.impulse[0];
            on_link(row.link_body, row.on_link, on / h);
        }
        self.force_n = normal.length() / h;
        for (free, m) in self.free.iter().zip(&self.motions) {
            let rb = &mut world.bodies[free.handle];
            let pose = *rb.position();
            let local_com = pose.inverse_transform_point(m.com);
            let rotation = (DQuat::from_scaled_axis(m.angvel * h) * pose.rotation).normalize();
            let com = m.com + m.linvel * h;
            let moved = Pose::from_parts(com - rotation * local_com, rotation);
            rb.set_position(moved, false);
            rb.set_linvel(m.linvel, false);
            rb.set_angvel(m.angvel, false);
        }
    }
}

/// One Gauss–Seidel update of a contact: the normal impulse (never pulling), then the
/// friction impulse within its cone. Impulses act on the link; the free body takes their
/// opposite.
fn solve_row(row: &mut Row, body: &mut Motion) {
    let separating = (row.link_velocity - body.velocity_at(row.arm)).dot(row.normal);
    let new = (row.impulse[0] * (1.0 - row.soft.impulse)
        + row.soft.mass * (row.target - separating) / row.inv_mass[0])
        .max(0.0);
    let delta = new - row.impulse[0];
    row.impulse[0] = new;
    body.push(row.arm, -row.normal * delta);

    let slip = row.link_velocity - body.velocity_at(row.arm);
    let limit = row.mu * row.impulse[0];
    let mut wanted = [
        row.impulse[1] - slip.dot(row.tangents[0]) / row.inv_mass[1],
        row.impulse[2] - slip.dot(row.tangents[1]) / row.inv_mass[2],
    ];
    let size = (wanted[0] * wanted[0] + wanted[1] * wanted[1]).sqrt();
    if size > limit {
        let s = if size > 0.0 { limit / size } else { 0.0 };
        wanted = [wanted[0] * s, wanted[1] * s];
    }
    let change = row.tangents[0] * (wanted[0] - row.impulse[1])
        + row.tangents[1] * (wanted[1] - row.impulse[2]);
    row.impulse[1] = wanted[0];
    row.impulse[2] = wanted[1];
    body.push(row.arm, -change);
}

#[cfg(test)]
mod tests;
