//! The synchronized stop's bounds (docs/STOPPING.md, rules 1–2) against a simulated
//! stop and against the property the horizon is chosen for.

use pivot_sns::synchronized;
use pivot_sns::JointLimits;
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
        let v = synchronized::stop_bound(d, tau, t);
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

/// A previous command at a random state that could stop together within its limits.
struct Stoppable {
    t: f64,
    l: Vec<JointLimits>,
    q: Vec<f64>,
    dq: Vec<f64>,
}

fn stoppable(rng: &mut Rng) -> Stoppable {
    let n = 2 + rng.below(6);
    let t = rng.uniform(5e-4, 4e-3);
    let l: Vec<JointLimits> = (0..n).map(|_| limits(rng)).collect();
    let q: Vec<f64> = l
        .iter()
        .map(|l| rng.uniform(l.position_min, l.position_max))
        .collect();
    let mut dq: Vec<f64> = l
        .iter()
        .map(|l| rng.uniform(-l.velocity_max, l.velocity_max))
        .collect();
    // Scale it down until every joint's share of its own synchronized stop (from before
    // its last period) ends inside its range.
    loop {
        let tau = synchronized::stop_time(&l, &dq);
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
            return Stoppable { t, l, q, dq };
        }
        dq.iter_mut().for_each(|v| *v *= 0.9);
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
        let Stoppable { t, l, q, dq } = stoppable(&mut rng);
        let n = l.len();
        let tau_prev = synchronized::stop_time(&l, &dq);
        let tau = synchronized::horizon(&l, &q, &dq, t);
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
            let (down, up) = synchronized::speeds(&l[i], q[i], tau, t);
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

/// A cap on the stop time is met as fast as the acceleration window allows and no faster:
/// the capped horizon is the uncapped one when the cap is looser, the cap when it is one
/// period's shrink away or less, else one period shorter than the previous stop; and the
/// previous command slowed to it stays inside the window. Applied period after period to
/// the slowed command, it reaches any cap within ⌈(τ_prev − cap)/T⌉ + 1 periods.
#[test]
fn a_capped_horizon_meets_its_cap_as_fast_as_the_window_allows() {
    let mut rng = Rng::seeded(1318);
    let (mut capped, mut gradual) = (0, 0);
    for case in 0..4000 {
        let Stoppable { t, l, q, mut dq } = stoppable(&mut rng);
        let tau_prev = synchronized::stop_time(&l, &dq);
        let free = synchronized::horizon(&l, &q, &dq, t);
        let cap = rng.uniform(0.0, 2.0) * tau_prev + rng.uniform(0.0, 2.0) * t;
        let tau = synchronized::capped_horizon(&l, &q, &dq, t, cap);
        let expected = if cap >= free {
            free
        } else {
            free.min(cap.max(tau_prev - t))
        };
        assert_eq!(tau, expected, "case {case}");
        assert!(tau <= free && tau >= free.min(tau_prev - t) - 1e-15);
        capped += usize::from(tau < free);
        gradual += usize::from(tau > cap);
        assert_eq!(
            synchronized::capped_horizon(&l, &q, &dq, t, f64::INFINITY),
            free
        );
        if tau_prev <= 0.0 {
            continue;
        }
        let sigma = (tau / tau_prev).min(1.0);
        for i in 0..l.len() {
            assert!(
                (sigma * dq[i] - dq[i]).abs() <= l[i].acceleration_max * t * (1.0 + 1e-9),
                "case {case} joint {i}: σ = {sigma} leaves the window"
            );
        }
        // Period after period (the state held, the command slowed to the horizon).
        let periods = ((tau_prev - cap) / t).ceil().max(0.0) as usize + 1;
        for _ in 0..periods {
            let before = synchronized::stop_time(&l, &dq);
            let h = synchronized::capped_horizon(&l, &q, &dq, t, cap);
            if before > 0.0 {
                let s = (h / before).min(1.0);
                dq.iter_mut().for_each(|v| *v *= s);
            }
        }
        assert!(
            synchronized::stop_time(&l, &dq) <= cap.max(0.0) * (1.0 + 1e-9) + 1e-15,
            "case {case}: the stop time {} never met the cap {cap}",
            synchronized::stop_time(&l, &dq)
        );
    }
    assert!(
        capped > 500 && gradual > 200,
        "{capped} capped, {gradual} gradual"
    );
}
