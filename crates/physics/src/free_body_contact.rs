//! Pivot's own contact between the joint-space arm's links and the free bodies of the world
//! (the cannula), in place of Rapier's step: Parry finds the contacts, a small projected
//! Gauss–Seidel loop solves them on the free bodies alone (the links are kinematic, they
//! move as the arm's dynamics say), and the free bodies are integrated here with the forces
//! the scene put on them (the body wall). Why: with the arm's dynamics already outside
//! Rapier, its step is almost all that a period costs, and nearly all of that is spent on
//! one body and a dozen contacts.
//!
//! The contact model: speculative contacts within Rapier's prediction distance (a gap
//! may close, never beyond the surface), an overlap resisted as a soft spring with
//! Rapier's `contact_softness` (pushed out at its rate, capped at its largest corrective
//! speed), Coulomb friction with the colliders' coefficients combined by their rules, one
//! point per pair of shapes. The solve runs to convergence (see [`CONVERGED`]).

use rapier3d_f64::glamx::{DQuat, DVec3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::*;

use touch::{touch, Surface};

/// Gauss–Seidel sweeps over the contacts per step, at most: they stop once a sweep changes
/// no impulse by more than [`CONVERGED`] of the largest normal one, and each step starts
/// from the last one's impulses. The two rings of a cannula that tilts almost freely, with
/// friction holding it to the shaft, couple their contacts strongly and the sweeps converge
/// slowly; a fixed 12 or 24 sweeps left the port's figures tens of per cent from the
/// converged ones (scenes/README.md, "The contact model").
const MAX_SWEEPS: usize = 200;

/// A sweep whose largest impulse change is at most this share of the largest normal
/// impulse ends the solve: the port's figures then lie within 3 % of the converged ones
/// on the velocity scenes, at about 15 sweeps a step (both measured with throwaway
/// changes: 96 sweeps for the converged figures, a counter for the sweeps).
const CONVERGED: f64 = 1e-5;

/// A dynamic body that only pivot's contact moves.
struct FreeBody {
    handle: RigidBodyHandle,
    surfaces: Vec<Surface>,
    /// Radius about the body's origin that holds every surface (m).
    reach_m: f64,
}

/// Which shapes touch: the link surface, the free body and its surface (indices).
type Pair = (usize, usize, usize);

/// One contact between a link and a free body, for one step.
#[derive(Clone, Copy, Default)]
struct Row {
    /// Which shapes: the free body is `pair.1`.
    pair: Pair,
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

impl Row {
    /// The row's accumulated impulse on the link as a world vector (N s).
    fn impulse_world(&self) -> DVec3 {
        self.normal * self.impulse[0]
            + self.tangents[0] * self.impulse[1]
            + self.tangents[1] * self.impulse[2]
    }
}

/// A friction impulse (two tangent components, N s) held within its cone of radius
/// `limit`.
fn within_cone(t: [f64; 2], limit: f64) -> [f64; 2] {
    let size = (t[0] * t[0] + t[1] * t[1]).sqrt();
    if size > limit {
        let s = if size > 0.0 { limit / size } else { 0.0 };
        [t[0] * s, t[1] * s]
    } else {
        t
    }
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
    /// The last step's impulses on the link (normal and friction, world, N s) by pair, to
    /// start the next step's solve from: contacts at the port persist for many steps.
    warm: Vec<(Pair, DVec3)>,
    motions: Vec<Motion>,
    /// Magnitude of the summed contact force (normal and friction) on the free bodies in
    /// the last step (N). The whole force, because its split is not unique: with more
    /// contacts than the body has freedoms, different normal and friction impulses give
    /// the same motion. (Rapier's contact pairs report their normal impulses only.)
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
            warm: Vec::new(),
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
            for (l, (link, b)) in self.links.iter().enumerate() {
                let start = *world.bodies[bodies[*b]].position() * link.in_body;
                let sphere = link.shape.compute_local_bounding_sphere();
                let centre = start.transform_point(sphere.center);
                if (centre - pose.translation).length() > free.reach_m + sphere.radius + prediction
                {
                    continue;
                }
                for (k, surface) in free.surfaces.iter().enumerate() {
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
                        pair: (l, f, k),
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
        // Warm start: each persisting pair's last impulse, on its new normal and tangents
        // (a normal impulse never pulls; friction within its cone).
        for row in self.rows.iter_mut() {
            let Some(&(_, last)) = self.warm.iter().find(|(p, _)| *p == row.pair) else {
                continue;
            };
            let n = last.dot(row.normal).max(0.0);
            let t = within_cone(
                [last.dot(row.tangents[0]), last.dot(row.tangents[1])],
                row.mu * n,
            );
            row.impulse = [n, t[0], t[1]];
            self.motions[row.pair.1].push(row.arm, -row.impulse_world());
        }
        for _ in 0..MAX_SWEEPS {
            let (mut change, mut size) = (0.0f64, 0.0f64);
            for row in self.rows.iter_mut() {
                change = change.max(solve_row(row, &mut self.motions[row.pair.1]));
                size = size.max(row.impulse[0]);
            }
            if change <= CONVERGED * size {
                break;
            }
        }
        let mut total = DVec3::ZERO;
        self.warm.clear();
        for row in &self.rows {
            let on = row.impulse_world();
            self.warm.push((row.pair, on));
            total += on;
            on_link(row.link_body, row.on_link, on / h);
        }
        self.force_n = total.length() / h;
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
/// opposite. Returns the largest change of the row's impulses (N s).
fn solve_row(row: &mut Row, body: &mut Motion) -> f64 {
    let separating = (row.link_velocity - body.velocity_at(row.arm)).dot(row.normal);
    let step = row.soft.mass * (row.target - separating) / row.inv_mass[0]
        - row.soft.impulse * row.impulse[0];
    let new = (row.impulse[0] + step).max(0.0);
    let delta = new - row.impulse[0];
    row.impulse[0] = new;
    body.push(row.arm, -row.normal * delta);

    let slip = row.link_velocity - body.velocity_at(row.arm);
    let wanted = within_cone(
        [
            row.impulse[1] - slip.dot(row.tangents[0]) / row.inv_mass[1],
            row.impulse[2] - slip.dot(row.tangents[1]) / row.inv_mass[2],
        ],
        row.mu * row.impulse[0],
    );
    let (d1, d2) = (wanted[0] - row.impulse[1], wanted[1] - row.impulse[2]);
    row.impulse[1] = wanted[0];
    row.impulse[2] = wanted[1];
    body.push(row.arm, -(row.tangents[0] * d1 + row.tangents[1] * d2));
    delta.abs().max(d1.abs()).max(d2.abs())
}

mod touch;

#[cfg(test)]
mod tests;
