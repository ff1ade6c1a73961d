//! The velocity box of docs/SNS.md §1 against its closed forms, and the property it exists
//! for: a joint driven at the edge of its box every period never passes its limits.

use pivot_sns::{joint_velocity_bounds, velocity_box, JointLimits, VelocityBoxConfig};
use pivot_testkit::Rng;

const T: f64 = 1e-3;

fn limits(qmin: f64, qmax: f64, v: f64, a: f64) -> JointLimits {
    JointLimits {
        position_min: qmin,
        position_max: qmax,
        velocity_max: v,
        acceleration_max: a,
    }
}

fn cfg(braking: bool, acceleration_aware: bool) -> VelocityBoxConfig {
    VelocityBoxConfig {
        period_s: T,
        braking,
        acceleration_aware,
    }
}

#[test]
fn closed_forms_of_the_plain_and_braking_box() {
    let l = limits(-2.0, 2.0, 1.0, 5.0);
    // Mid-range: the speed limit.
    let b = joint_velocity_bounds(&l, 0.0, 0.0, &cfg(true, false));
    assert_eq!((b.min, b.max, b.crossed), (-1.0, 1.0, false));
    // 0.4 mm below the upper limit: plain form gives (Qmax − q)/T = 0.4 rad/s ...
    let q = 2.0 - 4e-4;
    let plain = joint_velocity_bounds(&l, q, 0.0, &cfg(false, false));
    assert!(
        (plain.max - 0.4).abs() < 1e-9 && plain.min == -1.0,
        "{plain:?}"
    );
    // ... and the braking term, the discrete form of √(2·5·4e-4) = 0.0632 rad/s, is tighter.
    let braking = joint_velocity_bounds(&l, q, 0.0, &cfg(true, false));
    // u = A T = 5e-3; K = 12 full braking steps fit in 0.4 mm (T u K(K+1)/2 = 3.9e-4).
    let want = 4e-4 / (T * 13.0) + 5e-3 * 12.0 / 2.0;
    assert!((braking.max - want).abs() < 1e-12, "{braking:?} vs {want}");
    let continuous = (2.0f64 * 5.0 * 4e-4).sqrt();
    assert!(
        want < continuous && want > continuous - 5e-3,
        "{want} vs {continuous}"
    );
    // Mirror image at the lower limit.
    let low = joint_velocity_bounds(&l, -q, 0.0, &cfg(true, false));
    assert!((low.min + braking.max).abs() < 1e-12 && low.max == 1.0);
    // Continuous joint: no position terms at all.
    let c = limits(f64::NEG_INFINITY, f64::INFINITY, 1.2, 10.0);
    let b = joint_velocity_bounds(&c, 1e6, 0.0, &cfg(true, false));
    assert_eq!((b.min, b.max), (-1.2, 1.2));
    // Acceleration-aware: the window around the previous command.
    let b = joint_velocity_bounds(&l, 0.0, 0.5, &cfg(true, true));
    assert!((b.min - (0.5 - 5.0 * T)).abs() < 1e-15 && (b.max - (0.5 + 5.0 * T)).abs() < 1e-15);
}

/// Braking from the discrete braking speed at A_max, one period at a time, ends exactly
/// at the limit: the bound is tight, not merely safe.
#[test]
fn braking_speed_stops_exactly_at_the_limit() {
    use pivot_sns::braking_speed;
    let mut rng = Rng::seeded(37);
    for _ in 0..1000 {
        let a = rng.uniform(0.5, 20.0);
        let d = rng.uniform(1e-3, 1.0);
        let mut v = braking_speed(d, a, T);
        let mut travelled = 0.0;
        while v > 0.0 {
            travelled += v * T;
            v -= a * T;
        }
        assert!(
            (travelled - d).abs() <= 1e-12,
            "braking from the bound covers {travelled}, not {d}"
        );
    }
}

#[test]
fn crossed_bounds_pick_the_value_that_moves_back() {
    let l = limits(-1.0, 1.0, 0.8, 5.0);
    // Starts 0.1 rad beyond the upper limit: move back at full speed.
    let b = joint_velocity_bounds(&l, 1.1, 0.0, &cfg(true, false));
    assert!(b.crossed && b.min == b.max && b.min == -0.8, "{b:?}");
    let b = joint_velocity_bounds(&l, -1.1, 0.0, &cfg(false, false));
    assert!(b.crossed && b.min == 0.8, "{b:?}");
    // Commanded faster than the limit last period: decelerate as hard as allowed.
    let b = joint_velocity_bounds(&l, 0.0, 2.0, &cfg(true, true));
    assert!(
        b.crossed && b.min == b.max && (b.max - 0.8).abs() < 1e-15,
        "{b:?}"
    );
}

#[test]
fn driving_at_the_box_edge_never_passes_a_limit() {
    let mut rng = Rng::seeded(31);
    for case in 0..10_000 {
        let qmax = rng.uniform(0.1, 3.0);
        let qmin = -rng.uniform(0.1, 3.0);
        let v = rng.uniform(0.1, 2.0);
        let a = rng.uniform(0.5, 20.0);
        let l = limits(qmin, qmax, v, a);
        let aware = case % 2 == 0;
        let c = cfg(true, aware);
        let mut q = rng.uniform(qmin, qmax);
        // Start from a state that can still stop: inside the box of the plain velocity level.
        let safe = joint_velocity_bounds(&l, q, 0.0, &cfg(true, false));
        let mut dq = if aware {
            rng.uniform(safe.min, safe.max)
        } else {
            0.0
        };
        let up = case % 4 < 2;
        let mut resting = 0;
        for step in 0..100_000 {
            let b = joint_velocity_bounds(&l, q, dq, &c);
            assert!(
                !b.crossed,
                "case {case} step {step}: crossed at q = {q}, dq = {dq}, {l:?}, {b:?}"
            );
            let next = if up { b.max } else { b.min };
            assert!(next.abs() <= v + 1e-12, "case {case}: speed {next}");
            if aware {
                assert!(
                    (next - dq).abs() <= a * T * (1.0 + 1e-9),
                    "case {case}: acceleration"
                );
            }
            dq = next;
            q += dq * T;
            assert!(
                q <= qmax + 1e-12 && q >= qmin - 1e-12,
                "case {case} step {step}: q = {q}"
            );
            if dq.abs() < 1e-12 {
                resting += 1;
                if resting > 10 {
                    break; // stopped at the limit and stays there
                }
            }
            assert!(step < 99_999, "case {case}: never reached its limit");
        }
        let gap = if up { qmax - q } else { q - qmin };
        assert!(gap < 1e-6, "case {case}: stopped {gap} short of the limit");
    }
}

#[test]
fn the_box_of_a_whole_arm() {
    let l = [
        limits(-1.0, 1.0, 1.0, 5.0),
        limits(f64::NEG_INFINITY, f64::INFINITY, 2.0, 5.0),
        limits(-1.0, 1.0, 1.0, 5.0),
    ];
    let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
    let crossed = velocity_box(
        &l,
        &[0.0, 5.0, 1.5],
        &[0.0; 3],
        &cfg(true, false),
        &mut lo,
        &mut hi,
    );
    assert_eq!(crossed, 1);
    assert_eq!((lo[0], hi[0]), (-1.0, 1.0));
    assert_eq!((lo[1], hi[1]), (-2.0, 2.0));
    assert_eq!((lo[2], hi[2]), (-1.0, -1.0));
}

/// Issue 14: with A = 5e-324 (T²A underflows to 0) the envelope was NaN and the insertion
/// range's `clamp` panicked. It is the continuous envelope √(2dA) now, which the discrete
/// one approaches as A shrinks: checked against it at small but representable A.
#[test]
fn braking_speed_with_a_vanishing_deceleration_is_finite_and_continuous() {
    use pivot_sns::braking_speed;
    const T: f64 = 1e-3;
    for d in [0.0, 1e-6, 0.01, 0.3] {
        let v = braking_speed(d, 5e-324, T);
        assert!(v.is_finite() && (0.0..=1e-150).contains(&v), "d {d}: {v}");
        for a in [1e-200, 1e-100, 1e-40] {
            let discrete = braking_speed(d, a, T);
            let continuous = (2.0 * d * a).sqrt();
            assert!(discrete.is_finite(), "d {d} a {a}: {discrete}");
            assert!(
                (discrete - continuous).abs() <= 1e-6 * continuous + 1e-300,
                "d {d} a {a}: {discrete} vs {continuous}"
            );
        }
    }
}
