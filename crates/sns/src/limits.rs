//! Joint limits and the velocity-level box constraints of SNS (docs/SNS.md §1).

use crate::numbers::readable;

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
    /// Checks that the limits describe a usable joint. One rule set for every layer: a
    /// position interval (infinite ends for a continuous joint), a finite positive speed
    /// and a positive acceleration (infinite: no acceleration limit).
    pub fn validate(&self) -> Result<(), LimitError> {
        let JointLimits {
            position_min: min,
            position_max: max,
            velocity_max: v,
            acceleration_max: a,
        } = *self;
        if min.is_nan() || max.is_nan() || min > max {
            return Err(LimitError::NotAnInterval { min, max });
        }
        if !(v.is_finite() && v > 0.0) {
            return Err(LimitError::Speed(v));
        }
        if a.is_nan() || a <= 0.0 {
            return Err(LimitError::Acceleration(a));
        }
        Ok(())
    }
}

/// Why a joint's limits are unusable; prints the values readably.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LimitError {
    NotAnInterval { min: f64, max: f64 },
    Speed(f64),
    Acceleration(f64),
}

impl std::fmt::Display for LimitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            LimitError::NotAnInterval { min, max } => write!(
                f,
                "position limits [{}, {}] are not an interval (min ≤ max)",
                readable(min),
                readable(max)
            ),
            LimitError::Speed(v) => write!(
                f,
                "velocity limit {} must be finite and positive",
                readable(v)
            ),
            LimitError::Acceleration(a) => {
                write!(f, "acceleration limit {} must be positive", readable(a))
            }
        }
    }
}

impl std::error::Error for LimitError {}

/// How the velocity box is formed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityBoxConfig {
    /// Control period T (s).
    pub period_s: f64,
    /// Add the braking terms: the joint can always stop before its position limit at
    /// A_max. On by default; off gives the paper's plain form. See [`braking_speed`].
    pub braking: bool,
    /// Also intersect with [q̇_prev − A_max T, q̇_prev + A_max T] (needs the previous
    /// command), for acceleration-aware velocity control. On by default, as in scenes
    /// (`controller.acceleration_window`).
    pub acceleration_aware: bool,
}

impl Default for VelocityBoxConfig {
    fn default() -> Self {
        Self {
            period_s: 1e-3,
            braking: true,
            acceleration_aware: true,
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
/// joint never finds its bounds crossed, which the continuous √(2 A d) of docs/SNS.md §1 does
/// not guarantee in the last periods before the limit. It is below √(2 A d) by about u/2
/// (2.5 mrad/s at 5 rad/s² and 1 ms) and includes the one-period term d/T.
pub fn braking_speed(distance: f64, accel: f64, period: f64) -> f64 {
    let d = distance.max(0.0);
    if !accel.is_finite() {
        return d / period;
    }
    let u = accel * period;
    let tu = period * u;
    if !(d / tu).is_finite() {
        // A deceleration so small that T²A underflows: the continuous envelope √(2dA),
        // which it approaches (0 for a subnormal A), capped by one period's travel.
        return (2.0 * d * accel).sqrt().min(d / period);
    }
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
