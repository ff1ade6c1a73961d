//! Joint limits and the velocity-level box constraints of SNS (design SNS.md §1).

/// The limits of one joint. Positions in rad (or m), speeds per second, accelerations per
/// second squared. A continuous joint has infinite position limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub position_min: f64,
    pub position_max: f64,
    pub velocity_max: f64,
    pub acceleration_max: f64,
}

impl JointLimits {
    /// Checks that the limits describe a usable joint; the message names the fault.
    pub fn validate(&self) -> Result<(), String> {
        let JointLimits {
            position_min: lo,
            position_max: hi,
            velocity_max: v,
            acceleration_max: a,
        } = *self;
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Err(format!("position limits [{lo}, {hi}] are not an interval"));
        }
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!(
                "velocity limit {v} must be finite and non-negative"
            ));
        }
        if a.is_nan() || a <= 0.0 {
            return Err(format!("acceleration limit {a} must be positive"));
        }
        Ok(())
    }
}

/// How the velocity box is formed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityBoxConfig {
    /// Control period T (s).
    pub period_s: f64,
    /// Add the braking terms: the joint can always stop before its position limit at
    /// A_max. On by default; off gives the paper's plain form. See [`braking_speed`].
    pub braking: bool,
    /// Also intersect with [q̇_prev − A_max T, q̇_prev + A_max T] (needs the previous
    /// command), for acceleration-aware velocity control.
    pub acceleration_aware: bool,
}

impl Default for VelocityBoxConfig {
    fn default() -> Self {
        Self {
            period_s: 1e-3,
            braking: true,
            acceleration_aware: false,
        }
    }
}

/// The allowed joint-velocity interval for one period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityBounds {
    pub min: f64,
    pub max: f64,
    /// The limits could not all be met (e.g. the joint starts beyond a position limit);
    /// `min == max` is then the value that moves the joint back toward its feasible range.
    pub crossed: bool,
}

/// The highest speed from which a joint `distance` short of its limit can still stop in
/// time when its speed may drop by at most u = `accel`·`period` each period.
///
/// Braking as hard as allowed from v runs v, v − u, …, v − K u (K = ⌊v/u⌋), covering
/// S(v) = T Σₖ (v − k u). The bound is S⁻¹(d): with K the largest integer such that
/// T u K (K + 1)/2 ≤ d, v = d / (T (K + 1)) + u K / 2. Along it each period's bound is
/// exactly the previous one minus u (S(v − u) = S(v) − v T), so an acceleration-limited
/// joint never finds its bounds crossed, which the continuous √(2 A d) of SNS.md §1 does
/// not guarantee in the last periods before the limit. It is below √(2 A d) by about u/2
/// (2.5 mrad/s at 5 rad/s² and 1 ms) and includes the one-period term d/T.
pub fn braking_speed(distance: f64, accel: f64, period: f64) -> f64 {
    let d = distance.max(0.0);
    if !accel.is_finite() {
        return d / period;
    }
    let u = accel * period;
    let tu = period * u;
    let mut k = ((-1.0 + (1.0 + 8.0 * d / tu).sqrt()) / 2.0)
        .floor()
        .max(0.0);
    // Guard the floor against rounding on either side.
    if tu * k * (k + 1.0) / 2.0 > d {
        k = (k - 1.0).max(0.0);
    } else if tu * (k + 1.0) * (k + 2.0) / 2.0 <= d {
        k += 1.0;
    }
    d / (period * (k + 1.0)) + u * k / 2.0
}

/// Velocity bounds of one joint at position `q` (rad) with previous command `dq_prev`.
pub fn joint_velocity_bounds(
    limits: &JointLimits,
    q: f64,
    dq_prev: f64,
    cfg: &VelocityBoxConfig,
) -> VelocityBounds {
    let t = cfg.period_s;
    let v = limits.velocity_max;
    let a = limits.acceleration_max;
    let mut lo = -v;
    let mut hi = v;
    if limits.position_min.is_finite() {
        lo = lo.max((limits.position_min - q) / t);
        if cfg.braking {
            lo = lo.max(-braking_speed(q - limits.position_min, a, t));
        }
    }
    if limits.position_max.is_finite() {
        hi = hi.min((limits.position_max - q) / t);
        if cfg.braking {
            hi = hi.min(braking_speed(limits.position_max - q, a, t));
        }
    }
    let mut crossed = false;
    if lo > hi {
        // Beyond a position limit: the bound nearer zero moves back at the most the
        // velocity limit allows.
        let back = if lo.abs() < hi.abs() { lo } else { hi };
        lo = back;
        hi = back;
        crossed = true;
    }
    if cfg.acceleration_aware && a.is_finite() {
        // Along a maximal braking run the window's edge equals the braking bound exactly,
        // so a rounding-size gap between them is not a crossing.
        let (wlo, whi) = (dq_prev - a * t, dq_prev + a * t);
        let eps = 1e-12 * v.max(1.0);
        if whi < lo {
            crossed |= whi < lo - eps;
            hi = lo;
        } else if wlo > hi {
            crossed |= wlo > hi + eps;
            lo = hi;
        } else {
            lo = lo.max(wlo);
            hi = hi.min(whi);
        }
    }
    VelocityBounds {
        min: lo,
        max: hi,
        crossed,
    }
}

/// Fills `lo` and `hi` with every joint's velocity bounds; returns how many joints had
/// crossed bounds. `dq_prev` is only read when the box is acceleration-aware.
pub fn velocity_box(
    limits: &[JointLimits],
    q: &[f64],
    dq_prev: &[f64],
    cfg: &VelocityBoxConfig,
    lo: &mut [f64],
    hi: &mut [f64],
) -> usize {
    let mut crossed = 0;
    for i in 0..limits.len() {
        let prev = dq_prev.get(i).copied().unwrap_or(0.0);
        let b = joint_velocity_bounds(&limits[i], q[i], prev, cfg);
        lo[i] = b.min;
        hi[i] = b.max;
        crossed += usize::from(b.crossed);
    }
    crossed
}
