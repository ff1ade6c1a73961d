//! The synchronized stop (docs/STOPPING.md, rules 1–2): bounds that keep the whole
//! motion stoppable with every joint decelerating together along its current joint-space
//! direction, before any position limit, so that no joint meets its limit alone and the
//! tip task is scaled down early instead.

use crate::limits::JointLimits;

/// How far joint `limits` at `q` is from the position limit it moves toward with speed
/// `v` (the upper one for v ≥ 0); infinite on a side without a limit, negative past it.
pub fn room(limits: &JointLimits, q: f64, v: f64) -> f64 {
    if v >= 0.0 {
        limits.position_max - q
    } else {
        q - limits.position_min
    }
}

/// A joint this many periods from rest at its own acceleration limit stops alone.
const SOLO_STOP_PERIODS: f64 = 2.0;

/// The time (s) a synchronized stop of the motion `dq` takes when every joint decelerates
/// together along `dq`'s direction, the slowest to stop at its own limit: τ = maxᵢ |q̇ᵢ|/Aᵢ
/// (0 at rest; joints with unbounded acceleration do not count).
pub fn stop_time(limits: &[JointLimits], dq: &[f64]) -> f64 {
    limits.iter().zip(dq).fold(0.0f64, |tau, (l, &v)| {
        if l.acceleration_max.is_finite() && l.acceleration_max > 0.0 {
            tau.max(v.abs() / l.acceleration_max)
        } else {
            tau
        }
    })
}

/// The synchronized stop time τ̂ (s) the box allows this period.
///
/// Any τ̂ gives a safe box: every joint at most Aⱼ τ̂ (so the stop takes at most τ̂) and
/// each joint slow enough to end before its limits in a stop of τ̂
/// ([`stop_bound`]). A long τ̂ lets the joints run fast but must keep away
/// from limits; a short one the reverse. τ̂ is the balance at which the previous command,
/// scaled down by one common factor σ = τ̂/τ_prev, meets both: τ̂ (T + τ̂/2) = τ_prev ρ with
/// ρ = minᵢ dᵢ/|q̇ᵢ| over the joints moving toward a limit (and more than two periods from
/// rest at their own limit), capped at τ_prev + T (all the
/// acceleration window allows). If the previous command was stoppable, τ̂ ≥ τ_prev − T,
/// so σ q̇_prev is inside the acceleration window: the box always holds the previous
/// motion slowed down along its own direction, and the tip task keeps a scale.
pub fn horizon(limits: &[JointLimits], q: &[f64], dq_prev: &[f64], period_s: f64) -> f64 {
    let tau_prev = stop_time(limits, dq_prev);
    let mut rho = f64::INFINITY;
    for ((l, &qi), &v) in limits.iter().zip(q).zip(dq_prev) {
        // A joint that can stop on its own within two periods needs no common stop: its
        // own braking bound holds it, and its share of the motion is too small to turn
        // the tip. Counting it would let a joint creeping at its limit halt every joint.
        if v.abs() <= SOLO_STOP_PERIODS * l.acceleration_max * period_s {
            continue;
        }
        if v == 0.0 {
            continue;
        }
        rho = rho.min(room(l, qi, v).max(0.0) / v.abs());
    }
    let grown = tau_prev + period_s;
    if !rho.is_finite() || tau_prev <= 0.0 {
        return grown;
    }
    let t = period_s;
    let balance = (t * t + 2.0 * tau_prev * rho).sqrt() - t;
    balance.min(grown)
}

/// [`horizon`] no longer than `max_stop_time_s` (s; infinite: no cap), as
/// far as one period allows: the stop time can shrink by at most T a period (the slowest
/// joint braking at its own limit), so the cap is met gradually and the previous motion
/// slowed along its own direction stays in the box. A caller caps the stop time to bound
/// how far something the joints carry (the tool tip) travels before it is at rest.
pub fn capped_horizon(
    limits: &[JointLimits],
    q: &[f64],
    dq_prev: &[f64],
    period_s: f64,
    max_stop_time_s: f64,
) -> f64 {
    let tau = horizon(limits, q, dq_prev, period_s);
    if max_stop_time_s >= tau {
        return tau;
    }
    let reachable = stop_time(limits, dq_prev) - period_s;
    tau.min(max_stop_time_s.max(reachable))
}

/// The highest speed toward a limit `distance` away (rad) from which a joint still ends
/// before it when, after this period at that speed, the whole motion stops together in
/// `stop_time_s` (τ): it travels v T this period and v τ / 2 during the stop, so
/// v ≤ d / (T + τ/2). τ is the synchronized stop time of this period's command; any upper
/// bound on it keeps the bound safe (a longer stop travels further).
///
/// Along a synchronized stop τ drops by T each period while the distance drops by v T,
/// so a joint held on this bound decelerates at |q̇ᵢ|/τ (its share of the common stop),
/// not at its own limit; the other joints then need change only by the same fraction.
pub fn stop_bound(distance: f64, stop_time_s: f64, period_s: f64) -> f64 {
    distance.max(0.0) / (period_s + 0.5 * stop_time_s.max(0.0))
}

/// The speeds (rad/s) joint `limits` may have this period, toward its lower and its upper
/// limit, so that a synchronized stop of at most `stop_time_s` (τ̂) ends before both:
/// at most Aᵢ τ̂ (the stop takes no longer than τ̂) and [`stop_bound`] of
/// each finite side. Infinite where nothing bounds it.
pub fn speeds(limits: &JointLimits, q: f64, stop_time_s: f64, period_s: f64) -> (f64, f64) {
    let (mut down, mut up) = (f64::INFINITY, f64::INFINITY);
    if limits.acceleration_max.is_finite() {
        up = limits.acceleration_max * stop_time_s;
        down = up;
    }
    if limits.position_max.is_finite() {
        up = up.min(stop_bound(limits.position_max - q, stop_time_s, period_s));
    }
    if limits.position_min.is_finite() {
        down = down.min(stop_bound(q - limits.position_min, stop_time_s, period_s));
    }
    (down, up)
}

/// Narrows an acceleration box (`lo`, `hi`, rad/s²) at the state (q, q̇) so that next
/// period's speed q̇ + q̈ T stays within [`speeds`] for the horizon
/// [`capped_horizon`] of q̇: the acceleration level's form of the synchronized stop.
/// Soft, as at velocity level: a bound is never moved past the other one, so the box is
/// never emptied and the hard (extended) box still decides when they disagree.
pub fn acceleration_bounds(
    limits: &[JointLimits],
    q: &[f64],
    dq: &[f64],
    period_s: f64,
    max_stop_time_s: f64,
    lo: &mut [f64],
    hi: &mut [f64],
) {
    let tau = capped_horizon(limits, q, dq, period_s, max_stop_time_s);
    for i in 0..limits.len() {
        // Distances from where this period's motion leaves the joint.
        let q_next = q[i] + dq[i] * period_s;
        let (down, up) = speeds(&limits[i], q_next, tau, period_s);
        if up.is_finite() {
            hi[i] = hi[i].min((up - dq[i]) / period_s).max(lo[i]);
        }
        if down.is_finite() {
            lo[i] = lo[i].max((-down - dq[i]) / period_s).min(hi[i]);
        }
    }
}

/// Narrows a velocity box (`lo`, `hi`, rad/s) at the commanded position `q` and previous
/// command `dq_prev` to [`speeds`] for the horizon [`capped_horizon`]:
/// the velocity level's synchronized stop, for use with the acceleration window. Soft: a
/// bound never moves past the other, and a joint pinned by its hard limits (lo = hi) is
/// left alone.
pub fn velocity_bounds(
    limits: &[JointLimits],
    q: &[f64],
    dq_prev: &[f64],
    period_s: f64,
    max_stop_time_s: f64,
    lo: &mut [f64],
    hi: &mut [f64],
) {
    let tau = capped_horizon(limits, q, dq_prev, period_s, max_stop_time_s);
    for i in 0..limits.len() {
        if lo[i] >= hi[i] {
            continue;
        }
        let (down, up) = speeds(&limits[i], q[i], tau, period_s);
        hi[i] = hi[i].min(up).max(lo[i]);
        lo[i] = lo[i].max(-down).min(hi[i]);
    }
}
