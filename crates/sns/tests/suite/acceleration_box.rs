//! Acceleration-level boxes: the paper's cases pinned (Sec. III-A/B, Algorithm 1), and
//! seeded braking sequences that never pass a limit under the extended box.

use pivot_sns::{
    braking_speed, joint_acceleration_bounds, AccelerationBoxConfig, AccelerationBoxKind,
    JointLimits, TriggerPoints,
};
use pivot_testkit::Rng;

const T: f64 = 1e-3;

fn joint(v: f64, a: f64) -> JointLimits {
    JointLimits {
        position_min: -1.0,
        position_max: 1.0,
        velocity_max: v,
        acceleration_max: a,
    }
}

fn cfg(kind: AccelerationBoxKind, period_s: f64) -> AccelerationBoxConfig {
    AccelerationBoxConfig { period_s, kind }
}

/// Exact integration of one period at constant acceleration.
fn advance(q: &mut f64, dq: &mut f64, ddq: f64, t: f64) {
    *q += *dq * t + 0.5 * ddq * t * t;
    *dq += ddq * t;
}

/// Sec. III-A, first case: near the upper limit at T = 1 ms the original box's position
/// term asks for −15 rad/s² although A_max = 10; the extended box never goes beyond A_max.
#[test]
fn original_box_asks_beyond_amax_near_a_limit_the_extended_one_never_does() {
    let l = joint(1.0, 10.0);
    let tp = TriggerPoints::new(&l, T);
    // 2 (Q_max − q − q̇ T)/T² = −15: q + q̇ T = Q_max + 7.5e-6.
    let dq = 0.1;
    let q = 1.0 + 7.5e-6 - dq * T;
    let original =
        joint_acceleration_bounds(&l, &tp, q, dq, &cfg(AccelerationBoxKind::Original, T));
    assert!((original.max + 15.0).abs() < 1e-6, "{original:?}");
    assert!(original.max < -l.acceleration_max);
    // Sec. III-A, second case, the same state: Q̈max = −15 < Q̈min = −10, crossed.
    assert!(original.crossed && original.min == original.max);
    let extended =
        joint_acceleration_bounds(&l, &tp, q, dq, &cfg(AccelerationBoxKind::Extended, T));
    assert!(
        extended.min >= -10.0 && extended.max >= -10.0,
        "{extended:?}"
    );
    assert_eq!(
        extended.max, -10.0,
        "past the trigger point it brakes at A_max"
    );
}

/// Sec. III-A, second case: the original bounds cross (Q̈max = −15 < Q̈min = −10), so the
/// saturated command brakes more gently than the limit needs. A joint driven at full speed
/// towards its limit meets that state under the original box and passes the limit; under
/// the extended box its bounds never cross and it stops inside.
#[test]
fn a_full_speed_approach_crosses_the_original_bounds_and_not_the_extended_ones() {
    let l = joint(1.0, 10.0);
    let tp = TriggerPoints::new(&l, T);
    for (kind, expect_trouble) in [
        (AccelerationBoxKind::Original, true),
        (AccelerationBoxKind::Extended, false),
    ] {
        let (mut q, mut dq) = (0.0, 1.0);
        let (mut crossed, mut beyond_amax, mut q_max) = (false, false, f64::MIN);
        for _ in 0..3000 {
            let b = joint_acceleration_bounds(&l, &tp, q, dq, &cfg(kind, T));
            crossed |= b.crossed;
            // Push towards the limit as hard as allowed.
            let ddq = b.max;
            beyond_amax |= ddq.abs() > l.acceleration_max + 1e-9;
            advance(&mut q, &mut dq, ddq, T);
            q_max = q_max.max(q);
        }
        if expect_trouble {
            assert!(
                crossed || beyond_amax,
                "{kind:?}: the original box should fail here"
            );
        } else {
            assert!(
                !crossed && !beyond_amax,
                "{kind:?}: crossed {crossed} beyond {beyond_amax}"
            );
            assert!(q_max <= l.position_max + 1e-12, "{kind:?}: reached {q_max}");
        }
    }
}

/// Sec. III-B: from its trigger point at full speed, a joint brakes at A_max and stops
/// inside its limit.
#[test]
fn from_the_trigger_point_at_full_speed_it_stops_inside_at_max_deceleration() {
    for (v, a, t) in [(1.0, 10.0, 1e-3), (1.3963, 5.0, 1e-3), (3.0, 20.0, 4e-3)] {
        let l = joint(v, a);
        let tp = TriggerPoints::new(&l, t);
        let (mut q, mut dq) = (tp.upper, v);
        let mut decelerations = Vec::new();
        while dq > 0.0 {
            let b =
                joint_acceleration_bounds(&l, &tp, q, dq, &cfg(AccelerationBoxKind::Extended, t));
            decelerations.push(b.max);
            advance(&mut q, &mut dq, b.max, t);
            assert!(q <= l.position_max, "v {v} a {a}: {q}");
        }
        let full = decelerations.iter().filter(|&&d| d == -a).count();
        assert!(
            full + 1 >= decelerations.len(),
            "v {v} a {a}: {decelerations:?}"
        );
        assert!(
            dq.abs() < 1e-12 && l.position_max - q < 0.05,
            "stopped at {q}, {dq}"
        );
    }
}

/// ≥ 10,000 seeded states, each followed for 1,500 periods of commands drawn from the
/// extended box (mostly its edge towards the nearer limit): |q̈| ≤ A_max, |q̇| ≤ V_max and
/// q within its limits in every period.
#[test]
fn random_braking_sequences_never_pass_a_limit_under_the_extended_box() {
    let mut rng = Rng::seeded(20261214);
    let mut pushes = 0usize;
    for case in 0..10_000 {
        let t = [1e-3, 2e-3, 4e-3][rng.below(3)];
        let lo_q = rng.uniform(-3.0, 0.0);
        let l = JointLimits {
            position_min: lo_q,
            position_max: lo_q + rng.uniform(0.05, 3.0),
            velocity_max: rng.uniform(0.2, 3.0),
            acceleration_max: rng.uniform(1.0, 30.0),
        };
        let tp = TriggerPoints::new(&l, t);
        let c = cfg(AccelerationBoxKind::Extended, t);
        // Start anywhere the joint can still stop in time.
        let mut q = rng.uniform(l.position_min, l.position_max);
        let up = braking_speed(l.position_max - q, l.acceleration_max, t);
        let down = braking_speed(q - l.position_min, l.acceleration_max, t);
        let mut dq = rng.uniform(-down.min(l.velocity_max), up.min(l.velocity_max));
        let tol = 1e-9;
        for step in 0..1500 {
            let b = joint_acceleration_bounds(&l, &tp, q, dq, &c);
            let ddq = match rng.below(10) {
                0..=5 => {
                    pushes += 1;
                    if q > 0.5 * (l.position_min + l.position_max) {
                        b.max
                    } else {
                        b.min
                    }
                }
                6 | 7 => {
                    if dq >= 0.0 {
                        b.max
                    } else {
                        b.min
                    }
                }
                _ => rng.uniform(b.min, b.max),
            };
            assert!(
                ddq.abs() <= l.acceleration_max + tol,
                "case {case} step {step}: ddq {ddq} beyond {}",
                l.acceleration_max
            );
            advance(&mut q, &mut dq, ddq, t);
            assert!(
                dq.abs() <= l.velocity_max + tol,
                "case {case} step {step}: dq {dq} beyond {}",
                l.velocity_max
            );
            assert!(
                q >= l.position_min - tol && q <= l.position_max + tol,
                "case {case} step {step}: q {q} outside [{}, {}] ({l:?}, T {t})",
                l.position_min,
                l.position_max
            );
        }
    }
    assert!(pushes > 5_000_000);
}

#[test]
fn trigger_distance_covers_braking_from_full_speed() {
    for (v, a, t) in [(1.0, 10.0, 1e-3), (1.3963, 5.0, 1e-3), (0.2, 30.0, 4e-3)] {
        let d = trigger_distance_checked(v, a, t);
        // Braking exactly from v at a: v²/(2a) in continuous time; the trigger adds a
        // period at full speed and the paper's conservative per-step term.
        assert!(d >= v * v / (2.0 * a) + v * t, "{v} {a} {t}: {d}");
        assert!(
            d <= v * v / (2.0 * a) + 3.0 * v * t + 2.0 * a * t * t,
            "{v} {a} {t}: {d}"
        );
    }
}

fn trigger_distance_checked(v: f64, a: f64, t: f64) -> f64 {
    let d = pivot_sns::trigger_distance(v, a, t);
    let tp = TriggerPoints::new(&joint(v, a), t);
    assert!((tp.upper - (1.0 - d)).abs() < 1e-15 && (tp.lower - (-1.0 + d)).abs() < 1e-15);
    d
}

/// Issue 12, case 375 of the large family: joint 1 of a Gen3 with 0.069 rad/s² in a
/// 0.71 rad range needs 2 × 14 rad to brake from V_max on both sides, so the paper's
/// trigger points overlapped and held it at rest for good ([0, 0] every period); the RCM
/// was lost at once. Such a range now gets the points of the highest speed v* it can stop
/// from on either side: they do not overlap, a joint at rest between them can start, and
/// from either point at v* it stops inside its limit.
#[test]
fn a_range_shorter_than_two_braking_runs_is_not_locked_at_rest() {
    let mut rng = Rng::seeded(375);
    for case in 0..500 {
        let t = [5e-4, 1e-3, 1.5e-3, 4e-3][rng.below(4)];
        let lo_q = rng.uniform(-1.0, 0.0);
        let l = JointLimits {
            position_min: lo_q,
            position_max: lo_q + rng.uniform(0.01, 1.0),
            velocity_max: rng.uniform(0.5, 3.0),
            acceleration_max: rng.uniform(0.05, 3.0),
        };
        let tp = TriggerPoints::new(&l, t);
        assert!(tp.lower <= tp.upper, "case {case}: {tp:?} for {l:?}");
        assert!(
            tp.speed > 0.0 && tp.speed <= l.velocity_max,
            "case {case}: {tp:?}"
        );
        let extended = cfg(AccelerationBoxKind::Extended, t);
        // At rest in the middle: the box lets it move both ways.
        let mid = 0.5 * (tp.lower + tp.upper);
        let b = joint_acceleration_bounds(&l, &tp, mid, 0.0, &extended);
        assert!(b.min < 0.0 && b.max > 0.0, "case {case}: locked {b:?}");
        // From the upper point at v*, braking as the box says, it stops inside.
        let (mut q, mut dq) = (tp.upper, tp.speed);
        for _ in 0..10_000_000 {
            if dq <= 0.0 {
                break;
            }
            let b = joint_acceleration_bounds(&l, &tp, q, dq, &extended);
            assert!(
                b.max.abs() <= l.acceleration_max + 1e-9,
                "case {case}: {b:?}"
            );
            advance(&mut q, &mut dq, b.max, t);
            assert!(q <= l.position_max + 1e-12, "case {case}: {q} past {l:?}");
        }
        // The speed limit in the box is v*.
        let b = joint_acceleration_bounds(&l, &tp, mid, tp.speed, &extended);
        assert!(b.max <= 1e-9, "case {case}: may speed past v*: {b:?}");
    }
}
