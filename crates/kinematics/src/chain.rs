use nalgebra::{
    IsometryMatrix3, Matrix3, Matrix6xX, Point3, Rotation3, Translation3, Unit, Vector3, Vector6,
};

use crate::KinematicsError;

/// How a moving joint moves its child link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis, unlimited in position.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

/// A moving joint of the chain, with the limits its URDF declares.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    pub name: String,
    pub kind: JointKind,
    /// Unit axis in the joint frame (the child link's frame at q = 0).
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit (rad or m); −∞ for continuous joints.
    pub lower: f64,
    /// Upper position limit (rad or m); +∞ for continuous joints.
    pub upper: f64,
    /// Speed limit (rad/s or m/s).
    pub velocity: f64,
    /// Effort limit (N·m or N).
    pub effort: f64,
}

/// Index of a link of the chain (0 = base link).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LinkId(pub usize);

#[derive(Clone, Copy, Debug)]
pub(crate) enum Motion {
    Fixed,
    Revolute { axis: Axis, dof: usize },
    Prismatic { axis: Axis, dof: usize },
}

/// A joint axis, kept in the form that makes composing with it cheapest.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Axis {
    /// ± a coordinate axis of the joint frame: index 0, 1, 2 and sign.
    Coordinate(usize, f64),
    General(Vector3<f64>),
}

impl Axis {
    pub fn new(axis: &Vector3<f64>) -> Axis {
        for k in 0..3 {
            if (axis[k].abs() - 1.0).abs() < 1e-12
                && (0..3).all(|j| j == k || axis[j].abs() < 1e-12)
            {
                return Axis::Coordinate(k, axis[k].signum());
            }
        }
        Axis::General(*axis)
    }
}

/// A fixed rotation stored so that composing with it is cheap: URDF origins are mostly
/// signed permutations (rotations by multiples of π/2), which move columns and multiply
/// nothing.
#[derive(Clone, Copy, Debug)]
pub(crate) enum FixedRotation {
    /// Column j of R·P is sign[j] × column perm[j] of R.
    SignedPermutation {
        perm: [usize; 3],
        sign: [f64; 3],
    },
    General(Matrix3<f64>),
}

impl FixedRotation {
    pub fn new(m: &Matrix3<f64>) -> FixedRotation {
        let mut perm = [0; 3];
        let mut sign = [0.0; 3];
        for j in 0..3 {
            let col = m.column(j);
            match (0..3).find(|&i| (col[i].abs() - 1.0).abs() < 1e-12) {
                Some(i) if (0..3).all(|k| k == i || col[k].abs() < 1e-12) => {
                    perm[j] = i;
                    sign[j] = col[i].signum();
                }
                _ => return FixedRotation::General(*m),
            }
        }
        FixedRotation::SignedPermutation { perm, sign }
    }
}

/// One URDF joint of the chain: its fixed origin in the parent link (translation, then
/// rotation), then its motion.
#[derive(Clone, Debug)]
pub(crate) struct Segment {
    pub translation: Vector3<f64>,
    /// Which entries of `translation` are nonzero (most origins move along one axis).
    pub translation_axes: [bool; 3],
    pub rotation: FixedRotation,
    pub motion: Motion,
}

/// The constant model of a serial chain from a base link to a tip link.
///
/// Links are numbered in chain order: link 0 is the base, link i+1 is the child of
/// segment i. Fixed joints are kept as segments so every named frame stays reachable.
#[derive(Clone, Debug)]
pub struct Chain {
    pub(crate) source: String,
    pub(crate) link_names: Vec<String>,
    pub(crate) segments: Vec<Segment>,
    pub(crate) joints: Vec<JointSpec>,
    /// For each link, how many moving joints lie between the base and it.
    pub(crate) dofs_before_link: Vec<usize>,
}

/// Per-call workspace of a [`Chain`]: link poses and joint axes in the base frame.
#[derive(Clone, Debug)]
pub struct ChainData {
    link_poses: Vec<IsometryMatrix3<f64>>,
    /// Joint axis of each moving joint, base frame.
    axes: Vec<Vector3<f64>>,
    /// A point on each moving joint's axis (the joint frame's origin), base frame.
    anchors: Vec<Vector3<f64>>,
    /// (sin, cos) of each joint angle, computed before the chain walk.
    trig: Vec<(f64, f64)>,
}

impl Chain {
    /// Number of moving joints (the length of q).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints in chain order.
    pub fn joints(&self) -> &[JointSpec] {
        &self.joints
    }

    /// Link names in chain order, base first.
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// Where the model came from (the URDF path), for messages.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The link with this name, if it lies on the chain.
    pub fn link(&self, name: &str) -> Option<LinkId> {
        self.link_names.iter().position(|n| n == name).map(LinkId)
    }

    /// The tip link (the last link of the chain).
    pub fn tip(&self) -> LinkId {
        LinkId(self.link_names.len() - 1)
    }

    /// A workspace sized for this chain; the only allocation a user of the chain needs.
    pub fn new_data(&self) -> ChainData {
        let n = self.dof();
        ChainData {
            link_poses: vec![IsometryMatrix3::identity(); self.link_names.len()],
            axes: vec![Vector3::zeros(); n],
            anchors: vec![Vector3::zeros(); n],
            trig: vec![(0.0, 1.0); n],
        }
    }

    fn check_q(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::DofMismatch {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some((index, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(KinematicsError::NonFinite { index, value });
        }
        Ok(())
    }

    /// Poses of every link in the base frame for joint positions `q`.
    pub fn forward_kinematics(
        &self,
        q: &[f64],
        data: &mut ChainData,
    ) -> Result<(), KinematicsError> {
        self.check_q(q)?;
        // Independent of the chain walk: evaluated together, the polynomials pipeline.
        for (i, spec) in self.joints.iter().enumerate() {
            if spec.kind != JointKind::Prismatic {
                data.trig[i] = crate::trig::sin_cos(q[i]);
            }
        }
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        data.link_poses[0] = IsometryMatrix3::identity();
        for (i, seg) in self.segments.iter().enumerate() {
            for k in 0..3 {
                if seg.translation_axes[k] {
                    p += r.column(k) * seg.translation[k];
                }
            }
            r = match seg.rotation {
                FixedRotation::SignedPermutation { perm, sign } => Matrix3::from_columns(&[
                    r.column(perm[0]) * sign[0],
                    r.column(perm[1]) * sign[1],
                    r.column(perm[2]) * sign[2],
                ]),
                FixedRotation::General(m) => r * m,
            };
            match seg.motion {
                Motion::Fixed => {}
                Motion::Revolute { axis, dof } => {
                    data.anchors[dof] = p;
                    match axis {
                        Axis::Coordinate(k, sign) => {
                            data.axes[dof] = r.column(k) * sign;
                            let (sn, cs) = data.trig[dof];
                            rotate_about_coordinate(&mut r, k, sign * sn, cs);
                        }
                        Axis::General(a) => {
                            data.axes[dof] = r * a;
                            let (sn, cs) = data.trig[dof];
                            r *= axis_rotation(&a, sn, cs);
                        }
                    }
                }
                Motion::Prismatic { axis, dof } => {
                    data.anchors[dof] = p;
                    let world = match axis {
                        Axis::Coordinate(k, sign) => r.column(k) * sign,
                        Axis::General(a) => r * a,
                    };
                    data.axes[dof] = world;
                    p += world * q[dof];
                }
            }
            data.link_poses[i + 1] = IsometryMatrix3::from_parts(
                Translation3::from(p),
                Rotation3::from_matrix_unchecked(r),
            );
        }
        Ok(())
    }

    /// Number of moving joints that move `link` (its Jacobian's nonzero columns).
    pub fn dofs_moving(&self, link: LinkId) -> usize {
        self.dofs_before_link[link.0]
    }

    /// Geometric Jacobian (6×n, linear rows first, base frame) of the point `point`
    /// (coordinates in `link`'s frame). Needs [`Chain::forward_kinematics`] first.
    pub fn point_jacobian(
        &self,
        data: &ChainData,
        link: LinkId,
        point: &Point3<f64>,
        out: &mut Matrix6xX<f64>,
    ) {
        let p = (data.link_poses[link.0] * point).coords;
        let moving = self.dofs_before_link[link.0];
        // Column-major storage: column j is entries 6j..6j+6.
        let cols = out.as_mut_slice();
        for dof in 0..moving {
            let z = data.axes[dof];
            let col = &mut cols[6 * dof..6 * dof + 6];
            match self.joints[dof].kind {
                JointKind::Prismatic => {
                    col[..3].copy_from_slice(z.as_slice());
                    col[3..].fill(0.0);
                }
                _ => {
                    let v = z.cross(&(p - data.anchors[dof]));
                    col[..3].copy_from_slice(v.as_slice());
                    col[3..].copy_from_slice(z.as_slice());
                }
            }
        }
        cols[6 * moving..].fill(0.0);
    }

    /// The bias acceleration J̇(q, q̇)·q̇ of the point (`[a; α]`, base frame): the point's
    /// acceleration when q̈ = 0. Needs [`Chain::forward_kinematics`] at the same q first.
    ///
    /// One pass from the base carries the angular velocity ω and acceleration α of the
    /// current link and the acceleration of a reference point on it (the last joint
    /// anchor): moving the reference point by d on a rigid link adds α × d + ω × (ω × d);
    /// a revolute joint adds α += ω × z q̇ (its axis turns with the parent) and ω += z q̇;
    /// a prismatic one adds the Coriolis term 2 ω × z q̇ to the point's acceleration.
    pub fn point_bias_acceleration(
        &self,
        data: &ChainData,
        link: LinkId,
        point: &Point3<f64>,
        dq: &[f64],
    ) -> Result<Vector6<f64>, KinematicsError> {
        self.check_q(dq)?;
        let p = (data.link_poses[link.0] * point).coords;
        let moving = self.dofs_before_link[link.0];
        let mut omega = Vector3::zeros();
        let mut alpha = Vector3::zeros();
        // Reference point on the current link, and its acceleration.
        let mut x = Vector3::zeros();
        let mut a = Vector3::zeros();
        for dof in 0..moving {
            let z = data.axes[dof];
            let o = data.anchors[dof];
            // Move the reference point to this joint's anchor on the parent link.
            let d = o - x;
            a += alpha.cross(&d) + omega.cross(&omega.cross(&d));
            x = o;
            let w = z * dq[dof];
            match self.joints[dof].kind {
                // The child's point at the anchor slides along the turning axis: Coriolis.
                JointKind::Prismatic => a += omega.cross(&w) * 2.0,
                _ => {
                    alpha += omega.cross(&w);
                    omega += w;
                }
            }
        }
        let d = p - x;
        let lin = a + alpha.cross(&d) + omega.cross(&omega.cross(&d));
        Ok(Vector6::new(lin.x, lin.y, lin.z, alpha.x, alpha.y, alpha.z))
    }
}

impl ChainData {
    /// Pose of a link in the base frame (after [`Chain::forward_kinematics`]).
    pub fn link_pose(&self, link: LinkId) -> &IsometryMatrix3<f64> {
        &self.link_poses[link.0]
    }

    /// Position in the base frame of a point given in `link`'s frame.
    pub fn point_position(&self, link: LinkId, point: &Point3<f64>) -> Point3<f64> {
        self.link_poses[link.0] * point
    }
}

/// r ← r · R_k(θ) for sin θ = `s`, cos θ = `c`, R_k the rotation about coordinate axis
/// k: two columns mix.
#[inline]
fn rotate_about_coordinate(r: &mut Matrix3<f64>, k: usize, s: f64, c: f64) {
    // R_z mixes columns (0, 1), R_x (1, 2), R_y (2, 0), each as (a, b) → (c a + s b, c b − s a).
    let (a, b) = match k {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    for i in 0..3 {
        let (x, y) = (r[(i, a)], r[(i, b)]);
        r[(i, a)] = c * x + s * y;
        r[(i, b)] = c * y - s * x;
    }
}

/// Rotation about the unit `axis` by the angle with sine `s` and cosine `c` (Rodrigues).
fn axis_rotation(axis: &Vector3<f64>, s: f64, c: f64) -> Rotation3<f64> {
    let k = axis.cross_matrix();
    Rotation3::from_matrix_unchecked(
        Matrix3::identity() * c + k * s + axis * axis.transpose() * (1.0 - c),
    )
}
