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
    /// Control period T [s].
    pub period_s: f64,
    /// Add the braking terms ±√(2 A_max (distance to the limit)): the joint can always
    /// stop before its position limit. On by default; off gives the paper's plain form.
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

/// Velocity bounds of one joint at position `q` [rad] with previous command `dq_prev`.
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
            lo = lo.max(-(2.0 * a * (q - limits.position_min).max(0.0)).sqrt());
        }
    }
    if limits.position_max.is_finite() {
        hi = hi.min((limits.position_max - q) / t);
        if cfg.braking {
            hi = hi.min((2.0 * a * (limits.position_max - q).max(0.0)).sqrt());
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
        let (wlo, whi) = (dq_prev - a * t, dq_prev + a * t);
        if whi < lo {
            hi = lo;
            crossed = true;
        } else if wlo > hi {
            lo = hi;
            crossed = true;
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
