//! The chain's segments as plain numbers, for a caller that walks the chain itself (the
//! browser view's kinematics): each URDF joint's fixed origin and, for a moving one, its
//! index in q, its axis and whether it slides.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

use crate::chain::{Axis, Chain, FixedRotation, Motion};

/// One segment: link i+1's pose is link i's · `origin` · the joint's motion at q.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentFrame {
    /// The joint's origin in its parent link (translation, then rotation).
    pub origin: IsometryMatrix3<f64>,
    /// A moving joint: its index in q, its unit axis in the joint frame, and `true` when
    /// it slides along the axis (prismatic) rather than turning about it.
    pub joint: Option<(usize, Vector3<f64>, bool)>,
}

impl Chain {
    /// Every segment in chain order (one per link after the base).
    pub fn segment_frames(&self) -> Vec<SegmentFrame> {
        self.segments
            .iter()
            .map(|seg| {
                let rotation = match seg.rotation {
                    FixedRotation::SignedPermutation { perm, sign } => {
                        Matrix3::from_fn(|i, j| if perm[j] == i { sign[j] } else { 0.0 })
                    }
                    FixedRotation::General(m) => m,
                };
                let axis = |a: Axis| match a {
                    Axis::Coordinate(k, sign) => Vector3::ith(k, sign),
                    Axis::General(v) => v,
                };
                SegmentFrame {
                    origin: IsometryMatrix3::from_parts(
                        Translation3::from(seg.translation),
                        Rotation3::from_matrix_unchecked(rotation),
                    ),
                    joint: match seg.motion {
                        Motion::Fixed => None,
                        Motion::Revolute { axis: a, dof } => Some((dof, axis(a), false)),
                        Motion::Prismatic { axis: a, dof } => Some((dof, axis(a), true)),
                    },
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Rotation3, Translation3, Unit};

    use crate::{Chain, LinkId};

    /// Walking the segments by hand (origin, then the joint's rotation or slide) gives
    /// every link's pose that forward kinematics gives, on a Gen3 and seeded q.
    #[test]
    fn walking_the_segments_is_forward_kinematics() {
        let urdf = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/robots/gen3_7dof_instrument.urdf"
        );
        let chain = Chain::from_urdf_file(urdf, "base_link", "tool_tip_link").unwrap();
        let frames = chain.segment_frames();
        assert_eq!(frames.len() + 1, chain.link_names().len());
        let mut data = chain.new_data();
        for seed in 0..20u64 {
            let q: Vec<f64> = (0..chain.dof())
                .map(|i| ((seed * 7 + i as u64 * 13) % 17) as f64 / 17.0 * 2.0 - 1.0)
                .collect();
            chain.forward_kinematics(&q, &mut data).unwrap();
            let mut pose = nalgebra::IsometryMatrix3::identity();
            for (i, f) in frames.iter().enumerate() {
                pose *= f.origin;
                if let Some((dof, axis, slides)) = f.joint {
                    pose *= match slides {
                        true => nalgebra::IsometryMatrix3::from_parts(
                            Translation3::from(axis * q[dof]),
                            Rotation3::identity(),
                        ),
                        false => nalgebra::IsometryMatrix3::from_parts(
                            Translation3::identity(),
                            Rotation3::from_axis_angle(&Unit::new_normalize(axis), q[dof]),
                        ),
                    };
                }
                let want = data.link_pose(LinkId(i + 1));
                let d = (pose.to_homogeneous() - want.to_homogeneous()).abs().max();
                assert!(d < 1e-12, "link {} at seed {seed}: {d}", i + 1);
            }
        }
    }
}
