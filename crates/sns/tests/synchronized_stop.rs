//! The synchronized stop's bounds (design STOPPING.md, principles 1–2) against a simulated
//! stop and against the property the horizon is chosen for.

use pivot_sns::{
    synchronized_horizon, synchronized_speeds, synchronized_stop_bound, synchronized_stop_time,
    JointLimits,
};
use pivot_testkit::Rng;

fn limits(rng: &mut Rng) -> JointLimits {
    let lo = rng.uniform(-2.0, 0.0);
    JointLimits {
        position_min: lo,
        position_max: lo + rng.uniform(0.05, 3.0),
        velocity_max: rng.uniform(0.1, 2.0),
        acceleration_max: rng.uniform(0.3, 30.0),
    }
}

/// A joint commanded at the bound for a stop of τ, then slowed by the common factor T/τ
/// each period until rest, travels no further than the distance it was given.
#[test]
fn a_joint_on_the_bound_ends_its_share_of_the_stop_before_the_limit() {
    let mut rng = Rng::seeded(1316);
    for case in 0..2000 {
        let t = rng.uniform(5e-4, 4e-3);
        let tau = rng.uniform(0.0, 0.5);
        let d = rng.uniform(0.0, 0.5);
        let v = synchronized_stop_bound(d, tau, t);
        // This period at v, then v (1 − k T/τ) while positive.
        let mut travel = v * t;
        let mut k = 1.0;
        while tau > 0.0 && 1.0 - k * t / tau > 0.0 {
            travel += v * (1.0 - k * t / tau) * t;
            k += 1.0;
        }
        assert!(
            travel <= d * (1.0 + 1e-12),
            "case {case}: {travel} past {d}"
        );
        // And the bound is not loose by more than the continuous stop's half period.
        assert!(travel >= d - v * t, "case {case}: {travel} short of {d}");
    }
}

/// If the previous command could stop together within its limits, the horizon is at least
/// one period shorter than its stop time at worst, and the previous command slowed by the
/// common factor σ = τ̂/τ_prev is within every joint's synchronized speeds and inside the
/// acceleration window (|Δq̇ᵢ| ≤ Aᵢ T): the box never loses the motion's own direction.
#[test]
fn the_horizon_keeps_the_slowed_previous_command_in_the_box() {
    let mut rng = Rng::seeded(1317);
    let mut binding = 0;
    for case in 0..4000 {
        let n = 2 + rng.below(6);
        let t = rng.uniform(5e-4, 4e-3);
        let l: Vec<JointLimits> = (0..n).map(|_| limits(&mut rng)).collect();
        let q: Vec<f64> = l
            .iter()
            .map(|l| rng.uniform(l.position_min, l.position_max))
            .collect();
        let mut dq: Vec<f64> = l
            .iter()
            .map(|l| rng.uniform(-l.velocity_max, l.velocity_max))
            .collect();
        // Make the previous command stoppable: scale it down until every joint's share of
        // its own synchronized stop (from before its last period) ends inside its range.
        loop {
            let tau = synchronized_stop_time(&l, &dq);
            let ok = (0..n).all(|i| {
                let before = q[i] - dq[i] * t;
                let room = if dq[i] >= 0.0 {
                    l[i].position_max - before
                } else {
                    before - l[i].position_min
                };
                dq[i].abs() * (t + tau / 2.0) <= room
            });
            if ok {
                break;
            }
            dq.iter_mut().for_each(|v| *v *= 0.9);
        }
        let tau_prev = synchronized_stop_time(&l, &dq);
        let tau = synchronized_horizon(&l, &q, &dq, t);
        assert!(
            tau >= tau_prev - t - 1e-12,
            "case {case}: {tau} < {tau_prev} − T"
        );
        assert!(tau <= tau_prev + t + 1e-12, "case {case}");
        if tau_prev <= 0.0 {
            continue;
        }
        let sigma = (tau / tau_prev).min(1.0);
        binding += usize::from(sigma < 1.0);
        for i in 0..n {
            let v = sigma * dq[i];
            let (down, up) = synchronized_speeds(&l[i], q[i], tau, t);
            let slow_joint = dq[i].abs() <= 2.0 * l[i].acceleration_max * t;
            // Joints about to stop alone do not set the horizon (see its docs).
            if !slow_joint {
                assert!(
                    v <= up * (1.0 + 1e-9) + 1e-15,
                    "case {case} joint {i}: {v} > {up}"
                );
                assert!(-v <= down * (1.0 + 1e-9) + 1e-15, "case {case} joint {i}");
            }
            assert!(
                (v - dq[i]).abs() <= l[i].acceleration_max * t * (1.0 + 1e-9),
                "case {case} joint {i}: σ = {sigma} leaves the window"
            );
        }
    }
    assert!(binding > 100, "the horizon bound only {binding} times");
}
