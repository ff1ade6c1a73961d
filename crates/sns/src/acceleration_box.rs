//! Acceleration-level box constraints (docs/SNS.md §4): the original form of the paper's
//! eqs. (5)–(6) and the extended form of its Algorithm 1, which switches to "brake to rest,
//! never harder than A_max" once a joint passes its deceleration trigger point (DTP).

use crate::limits::JointLimits;

/// Which acceleration box to form (`"original"`, `"extended"` in a scene file).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(rename_all = "kebab-case")
)]
pub enum AccelerationBoxKind {
    /// Eqs. (5)–(6) (with the velocity term's sign as in Algorithm 1, line 14).
    Original,
    /// Algorithm 1: the original box, then the DTP rule, and never beyond ±A_max.
    Extended,
}

/// How the acceleration box is formed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationBoxConfig {
    /// Control period T (s).
    pub period_s: f64,
    pub kind: AccelerationBoxKind,
}

/// The allowed joint-acceleration interval for one period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationBounds {
    pub min: f64,
    pub max: f64,
    /// The bounds crossed (min > max before resolution); then min == max. The extended box
    /// lets the side of the position limit being approached win within ±A_max; the
    /// original box takes its upper bound (the position term near an upper limit), which
    /// can be beyond A_max.
    pub crossed: bool,
}

/// A joint's deceleration trigger points (rad): past `upper` (or below `lower`) it must
/// brake at A_max to stop inside its limit. Infinite for a side without a position limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriggerPoints {
    pub lower: f64,
    pub upper: f64,
    /// The speed (rad/s) the points are placed for, and the joint's speed limit in the
    /// box: V_max, or less for a range too short to reach V_max (see [`TriggerPoints::new`]).
    pub speed: f64,
}

/// The distance before a limit at which a joint at full speed must start braking: the
/// paper's backward run from rest at the limit (u ← u + A T, then Δq = u T + ½ A T²) until
/// u ≥ V_max, plus one period at V_max so the trigger is never late.
pub fn trigger_distance(v_max: f64, a_max: f64, period_s: f64) -> f64 {
    if !(a_max.is_finite() && a_max > 0.0) {
        return v_max * period_s;
    }
    let (mut u, mut d) = (0.0f64, 0.0f64);
    // At most ⌈V/(A T)⌉ periods; the cap only guards absurd inputs.
    let steps = (v_max / (a_max * period_s)).ceil().min(1e7) as usize;
    for _ in 0..steps {
        if u >= v_max {
            break;
        }
        u += a_max * period_s;
        d += u * period_s + 0.5 * a_max * period_s * period_s;
    }
    d + v_max * period_s
}

impl TriggerPoints {
    /// Set-up time: a loop of V/(A T) periods per joint, not for the control cycle.
    ///
    /// In a range shorter than two braking runs from V_max the paper's points overlap and
    /// a joint between them is held at rest for good (both sides say "brake"); points that
    /// nearly meet trap it near the middle. A joint whose braking run from V_max takes more
    /// than a quarter of its range gets the points of the highest speed v* whose run takes
    /// a quarter (bisection on the monotone trigger distance), and v* as its speed limit:
    /// the free middle half is long enough to reach v* from rest at either point
    /// (v*² ≈ 2A · range/4). Ranges of four runs or more keep the paper's points.
    pub fn new(limits: &JointLimits, period_s: f64) -> Self {
        let a = limits.acceleration_max;
        let range = limits.position_max - limits.position_min;
        let fits = |v: f64| 4.0 * trigger_distance(v, a, period_s) <= range;
        let mut speed = limits.velocity_max;
        if range.is_finite() && !fits(speed) {
            let (mut lo, mut hi) = (0.0, speed);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if fits(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            speed = lo;
        }
        let d = trigger_distance(speed, a, period_s);
        Self {
            lower: limits.position_min + d,
            upper: limits.position_max - d,
            speed,
        }
    }
}

/// Acceleration bounds of one joint at (q, q̇).
pub fn joint_acceleration_bounds(
    limits: &JointLimits,
    trigger: &TriggerPoints,
    q: f64,
    dq: f64,
    cfg: &AccelerationBoxConfig,
) -> AccelerationBounds {
    let (t, kind) = (cfg.period_s, cfg.kind);
    // The extended box holds a joint to the speed its trigger points are placed for.
    let v = match kind {
        AccelerationBoxKind::Original => limits.velocity_max,
        AccelerationBoxKind::Extended => limits.velocity_max.min(trigger.speed),
    };
    let a = limits.acceleration_max;
    let mut lo = (-(v + dq) / t).max(-a);
    let mut hi = ((v - dq) / t).min(a);
    if limits.position_min.is_finite() {
        lo = lo.max(2.0 * (limits.position_min - q - dq * t) / (t * t));
    }
    if limits.position_max.is_finite() {
        hi = hi.min(2.0 * (limits.position_max - q - dq * t) / (t * t));
    }
    if kind == AccelerationBoxKind::Original {
        // Crossed bounds: the position term wins, even beyond A_max (the paper's first
        // case in Sec. III-A, −15 rad/s² with A_max = 10).
        let crossed = lo > hi;
        if crossed {
            lo = hi;
        }
        return AccelerationBounds {
            min: lo,
            max: hi,
            crossed,
        };
    }
    // Past a trigger point: brake to rest, never harder than A_max (Algorithm 1; both of
    // its branches on the sign of the commanded q̈ give the same value).
    let mut near_upper = false;
    let mut near_lower = false;
    if q >= trigger.upper {
        hi = if dq >= 0.0 {
            (-dq / t).max(-a)
        } else {
            (-dq / t).min(a)
        };
        near_upper = true;
    }
    if q <= trigger.lower {
        lo = if dq <= 0.0 {
            (-dq / t).min(a)
        } else {
            (-dq / t).max(-a)
        };
        near_lower = true;
    }
    lo = lo.clamp(-a, a);
    hi = hi.clamp(-a, a);
    let crossed = lo > hi;
    if crossed {
        // The position limit being approached wins.
        let moving_up = dq > 0.0 || (dq == 0.0 && q > 0.5 * (trigger.lower + trigger.upper));
        let keep = match (near_upper, near_lower) {
            (true, false) => hi,
            (false, true) => lo,
            _ if moving_up => hi,
            _ => lo,
        };
        lo = keep;
        hi = keep;
    }
    AccelerationBounds {
        min: lo,
        max: hi,
        crossed,
    }
}

/// Fills `lo` and `hi` with every joint's acceleration bounds; returns how many crossed.
pub fn acceleration_box(
    limits: &[JointLimits],
    triggers: &[TriggerPoints],
    q: &[f64],
    dq: &[f64],
    cfg: &AccelerationBoxConfig,
    lo: &mut [f64],
    hi: &mut [f64],
) -> usize {
    let mut crossed = 0;
    for i in 0..limits.len() {
        let b = joint_acceleration_bounds(&limits[i], &triggers[i], q[i], dq[i], cfg);
        lo[i] = b.min;
        hi[i] = b.max;
        crossed += usize::from(b.crossed);
    }
    crossed
}
