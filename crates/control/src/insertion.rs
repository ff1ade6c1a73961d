//! The insertion range: the port must stay on the shaft. The insertion depth (shaft end
//! to port, along the shaft) is treated like a joint position with limits: approaching a
//! bound, the insertion component of the commanded tip velocity is held to a braking
//! envelope, so it slows and stops within `deceleration_m_s2`; lateral motion stays free.

use nalgebra::{Vector3, Vector6};
use pivot_sns::synchronized;
use pivot_sns::{braking_speed, JointLimits};

/// Limits on the insertion depth (m) and the deceleration (m/s²) used to stop at them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InsertionRange {
    pub min_m: f64,
    pub max_m: f64,
    pub deceleration_m_s2: f64,
}

/// The share of the joints' insertion authority the range's envelope may ask for.
const AUTHORITY_SHARE: f64 = 0.5;

/// Past a bound, the depth is brought back at this rate (1/s), as the RCM gain does.
const RETURN_RATE_PER_S: f64 = 10.0;

impl InsertionRange {
    /// The range braked no harder than the joints can brake together along their motion.
    /// A synchronized stop from joint velocities `dq` (every joint slowed at the same
    /// fraction, at rest after T_s = maxᵢ |q̇ᵢ| / Aᵢ) slows the insertion rate ḋ at
    /// |ḋ| / T_s, a property of the motion's direction alone. An envelope steeper than
    /// that asks acceleration-limited joints for more than they have near the bound, and
    /// the tip leaves its command (30 mm sideways on a helix withdrawing fast). At rest
    /// (no direction yet) the range's own deceleration stands.
    pub fn within_joint_braking(
        &self,
        insertion_rate_m_s: f64,
        dq: &[f64],
        limits: &[JointLimits],
    ) -> Self {
        let stop_s = synchronized::stop_time(limits, dq);
        let joints_m_s2 = insertion_rate_m_s.abs() / stop_s;
        if stop_s > 0.0 && joints_m_s2 > 0.0 && joints_m_s2 < self.deceleration_m_s2 {
            Self {
                deceleration_m_s2: joints_m_s2,
                ..*self
            }
        } else {
            *self
        }
    }

    /// The range braked no harder than `AUTHORITY_SHARE` of `authority_m_s2`, the
    /// insertion acceleration the joints give with each at its acceleration limit in the
    /// sense that helps (Σᵢ |gᵢ| Aᵢ, g the insertion row). An envelope steeper than the
    /// joints can follow is no bound: the depth runs past it while they brake (the
    /// `insertion-overshoot` regression, two joints at 0.35 and 0.53 rad/s²: 12.5 mm).
    /// The other half stays for the RCM and the joints' own braking.
    pub fn within_joint_authority(&self, authority_m_s2: f64) -> Self {
        let cap = AUTHORITY_SHARE * authority_m_s2;
        if cap > 0.0 && cap < self.deceleration_m_s2 {
            Self {
                deceleration_m_s2: cap,
                ..*self
            }
        } else {
            *self
        }
    }

    /// The allowed insertion rate ḋ (m/s) at depth `depth_m`: the braking envelope of
    /// each bound, and a return towards the range from outside it.
    pub fn rate_bounds(&self, depth_m: f64, period_s: f64) -> (f64, f64) {
        let a = self.deceleration_m_s2;
        let side = |room: f64| {
            if room >= 0.0 {
                braking_speed(room, a, period_s)
            } else {
                room * RETURN_RATE_PER_S
            }
        };
        let hi = side(self.max_m - depth_m);
        let lo = -side(depth_m - self.min_m);
        (lo, hi.max(lo))
    }

    /// The insertion speed of `twist` (m/s, along `axis`) and the speed the range allows
    /// at `depth_m`; `None` when they agree (nothing to limit).
    fn insertion_speeds(
        &self,
        depth_m: f64,
        axis: &Vector3<f64>,
        period_s: f64,
        twist: &Vector6<f64>,
    ) -> Option<(f64, f64)> {
        let (lo, hi) = self.rate_bounds(depth_m, period_s);
        let along = twist.fixed_rows::<3>(0).dot(axis);
        let allowed = along.clamp(lo, hi);
        (allowed != along).then_some((along, allowed))
    }

    /// Limits the insertion component of the tip twist `twist` (base frame; the linear
    /// part in m/s) at depth `depth_m` along the unit shaft axis `axis` (start → end, the
    /// direction of deeper insertion). Returns whether it was limited.
    pub fn shape(
        &self,
        depth_m: f64,
        axis: &Vector3<f64>,
        period_s: f64,
        twist: &mut Vector6<f64>,
    ) -> bool {
        let Some((along, allowed)) = self.insertion_speeds(depth_m, axis, period_s, twist) else {
            return false;
        };
        let mut v = twist.fixed_rows_mut::<3>(0);
        v += axis * (allowed - along);
        true
    }

    /// As [`shape`](Self::shape), but keeping the twist's direction: while the commanded
    /// insertion only has to be slowed (same sign, smaller), the whole twist is scaled by
    /// the same factor, so the tip slows down or stops along its command instead of
    /// sliding sideways. Past a bound (the correction points back) the twist is the way back
    /// alone.
    pub fn shape_along(
        &self,
        depth_m: f64,
        axis: &Vector3<f64>,
        period_s: f64,
        twist: &mut Vector6<f64>,
    ) -> bool {
        let Some((along, allowed)) = self.insertion_speeds(depth_m, axis, period_s, twist) else {
            return false;
        };
        if allowed * along >= 0.0 && along != 0.0 {
            *twist *= allowed / along;
            return true;
        }
        // Past a bound: only the way back, so that a scaled-down tip task (a lateral part
        // held by joint limits) does not scale the return down with it.
        *twist = Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(&(axis * allowed));
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RANGE: InsertionRange = InsertionRange {
        min_m: 0.02,
        max_m: 0.28,
        deceleration_m_s2: 0.2,
    };

    #[test]
    fn along_the_command_the_whole_twist_slows_with_its_insertion_part() {
        let axis = Vector3::new(0.0, 0.6, 0.8);
        let lateral = Vector3::new(1.0, 0.0, 0.0) * 0.05;
        let v0 = lateral + axis * 0.05;
        let mut twist = Vector6::new(v0.x, v0.y, v0.z, 0.1, 0.0, 0.0);
        let mut shaped = twist;
        // Near the deep bound, moving in: the insertion part is slowed, and so is the rest.
        let depth = 0.2799;
        assert!(RANGE.shape_along(depth, &axis, 1e-3, &mut twist));
        assert!(RANGE.shape(depth, &axis, 1e-3, &mut shaped));
        let v = twist.fixed_rows::<3>(0).into_owned();
        let along = v.dot(&axis);
        assert!((along - shaped.fixed_rows::<3>(0).dot(&axis)).abs() < 1e-15);
        let f = along / 0.05;
        assert!(f > 0.0 && f < 1.0, "{f}");
        assert!((v - v0 * f).norm() < 1e-15, "the direction is kept");
        assert!((twist[3] - 0.1 * f).abs() < 1e-15);
        // Beyond the bound the correction points back out, and nothing else moves.
        let mut back = Vector6::new(v0.x, v0.y, v0.z, 0.1, 0.0, 0.0);
        assert!(RANGE.shape_along(0.2805, &axis, 1e-3, &mut back));
        let v = back.fixed_rows::<3>(0).into_owned();
        assert!(v.dot(&axis) < 0.0);
        assert!((v - axis * v.dot(&axis)).norm() < 1e-15 && back[3] == 0.0);
    }

    #[test]
    fn lateral_motion_passes_and_the_axial_part_stops_at_a_bound() {
        let axis = Vector3::new(0.0, 0.6, 0.8);
        let lateral = Vector3::new(1.0, 0.0, 0.0) * 0.05;
        let mut twist = Vector6::zeros();
        twist
            .fixed_rows_mut::<3>(0)
            .copy_from(&(lateral + axis * 0.05));
        // At the deep bound: no further insertion, the lateral part untouched.
        assert!(RANGE.shape(0.28, &axis, 1e-3, &mut twist));
        let v = twist.fixed_rows::<3>(0).into_owned();
        assert!(v.dot(&axis).abs() < 1e-15);
        assert!((v - lateral).norm() < 1e-15);
        // Mid-range: nothing changes.
        let mut free = Vector6::zeros();
        free.fixed_rows_mut::<3>(0).copy_from(&(axis * 0.05));
        assert!(!RANGE.shape(0.15, &axis, 1e-3, &mut free));
    }

    #[test]
    fn a_withdrawal_under_the_envelope_stops_inside_the_range() {
        // Withdraw at 0.1 m/s from mid-range, always at the fastest allowed rate:
        // the depth never passes the bound and the rate never drops faster than allowed.
        let (t, mut depth, mut rate) = (1e-3, 0.15, -0.1f64);
        for _ in 0..5000 {
            let (lo, _) = RANGE.rate_bounds(depth, t);
            let next = rate.max(lo).min(0.0);
            assert!(next - rate <= RANGE.deceleration_m_s2 * t + 1e-12);
            rate = next;
            depth += rate * t;
            assert!(depth >= RANGE.min_m - 1e-12, "depth {depth}");
        }
        assert!(rate.abs() < 1e-9 && (depth - RANGE.min_m).abs() < 1e-6);
    }

    #[test]
    fn outside_the_range_it_moves_back() {
        let (lo, hi) = RANGE.rate_bounds(0.30, 1e-3);
        assert!(hi < 0.0 && lo <= hi);
        let (lo, hi) = RANGE.rate_bounds(0.0, 1e-3);
        assert!(lo > 0.0 && hi >= lo);
    }
}
