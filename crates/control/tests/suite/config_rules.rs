//! One rule set for the controllers' settings: seeded random valid configs pass, and a
//! config with one setting broken is refused — by `validate` and by the controller's
//! constructor — naming exactly that setting, whichever other settings are valid.

use crate::common::{acceleration_config, chain, config, urdf_limits, T};
use pivot_control::{
    Controller, ControllerConfig, ControllerError, InsertionRange, MAX_LOOK_AHEAD,
};
use pivot_sns::AccelerationBoxKind;
use pivot_testkit::Rng;

/// A valid velocity-level config: every gain inside its rule, with a random period.
fn valid_velocity(rng: &mut Rng) -> ControllerConfig {
    let t = 10f64.powf(rng.uniform(-4.0, -2.0));
    let mut c = config(rng.uniform(0.0, 100.0));
    c.period_s = t;
    c.rcm_kp = rng.uniform(0.0, 1.0) / t;
    // The filter inside its overdamped rule τ·K_p ≤ 1/4.
    c.rcm_error_filter_s = Some((rng.uniform(0.0, 0.25) / c.rcm_kp).min(1.0));
    c.tip_gain = rng.uniform(0.0, 1000.0);
    c.tip_angular_weight_m = 10f64.powf(rng.uniform(-4.0, 1.0));
    c.damping_max = rng.uniform(0.0, 1.0);
    c.damping_threshold = rng.uniform(0.0, 1.0);
    c.null_space_damping_per_s = rng.uniform(0.0, 100.0);
    c.insertion = Some(InsertionRange {
        min_m: rng.uniform(0.0, 0.1),
        max_m: rng.uniform(0.2, 0.4),
        deceleration_m_s2: rng.uniform(0.01, 10.0),
    });
    c
}

fn valid_acceleration(rng: &mut Rng) -> ControllerConfig {
    let t = 10f64.powf(rng.uniform(-4.0, -2.0));
    let mut c = acceleration_config(AccelerationBoxKind::Extended, rng.below(MAX_LOOK_AHEAD + 1));
    c.period_s = t;
    c.rcm_accel_kp = rng.uniform(0.0, 1.0) / (t * t);
    c.rcm_accel_kd = rng.uniform(0.0, 1.0) / t;
    c.tip_accel_gain = Some(rng.uniform(0.0, 1.0) / t);
    c.tip_gain = rng.uniform(0.0, 1000.0);
    c.tip_angular_weight_m = 10f64.powf(rng.uniform(-4.0, 1.0));
    c.null_space_damping_per_s = rng.uniform(0.0, 1.0) / t;
    c
}

/// A tip angular weight that breaks its rule: not positive, not finite, or beyond 10 m.
fn breaking_weight(rng: &mut Rng) -> f64 {
    match rng.below(3) {
        0 => [0.0, -rng.uniform(1e-9, 1.0)][rng.below(2)],
        1 => [f64::NAN, f64::INFINITY][rng.below(2)],
        _ => pivot_control::MAX_ANGULAR_WEIGHT_M * rng.uniform(1.0001, 1e3),
    }
}

/// The same error (a NaN value is not equal to itself).
fn same(a: &pivot_control::ConfigError, b: &pivot_control::ConfigError) -> bool {
    (a.setting, a.rule, a.value.to_bits()) == (b.setting, b.rule, b.value.to_bits())
}

/// Values that break every rule a setting can have (sign, finiteness, a bound).
fn breaking(rng: &mut Rng, upper: f64) -> f64 {
    match rng.below(4) {
        0 => -rng.uniform(1e-9, 10.0),
        1 => f64::NAN,
        2 => f64::INFINITY,
        _ => upper * rng.uniform(1.0001, 1e6),
    }
}

#[test]
fn a_velocity_config_is_refused_at_exactly_the_setting_broken() {
    let mut rng = Rng::seeded(61);
    let (chain, limits) = (chain(), urdf_limits(&chain()));
    for case in 0..400 {
        let mut c = valid_velocity(&mut rng);
        assert_eq!(c.validate(), Ok(()), "case {case}: {c:?}");
        let t = c.period_s;
        let setting = match rng.below(7) {
            0 => {
                c.rcm_kp = breaking(&mut rng, 1.0 / t);
                "rcm_kp"
            }
            1 => {
                c.rcm_kv = breaking(&mut rng, 1e3);
                "rcm_kv"
            }
            2 => {
                c.tip_gain = breaking(&mut rng, 1e3);
                "tip_gain"
            }
            3 => {
                c.damping_max = -rng.uniform(1e-9, 1.0);
                "damping_max"
            }
            4 => {
                // Not a rate: negative or not finite (any finite rate is a velocity-level
                // switch).
                c.null_space_damping_per_s = breaking(&mut rng, f64::INFINITY);
                "null_space_damping_per_s"
            }
            5 => {
                // Past the overdamped bound (with a gain), or not a time at all.
                c.rcm_error_filter_s = Some(if c.rcm_kp > 1e-6 && rng.below(2) == 0 {
                    0.25 / c.rcm_kp * rng.uniform(1.0001, 100.0)
                } else {
                    [-rng.uniform(1e-9, 1.0), f64::NAN][rng.below(2)]
                });
                "rcm_error_filter_s"
            }
            6 => {
                c.tip_angular_weight_m = breaking_weight(&mut rng);
                "tip_angular_weight_m"
            }
            _ => {
                c.period_s = [0.0, -t, f64::NAN][rng.below(3)];
                "period_s"
            }
        };
        let err = c.validate().unwrap_err();
        assert_eq!(err.setting, setting, "case {case}: {err}");
        match Controller::new(chain.clone(), limits.clone(), c) {
            Err(ControllerError::Config(e)) => assert!(same(&e, &err), "{e:?} vs {err:?}"),
            other => panic!("case {case}: {other:?}"),
        }
    }
}

#[test]
fn an_acceleration_config_is_refused_at_exactly_the_setting_broken() {
    let mut rng = Rng::seeded(67);
    let (chain, limits) = (chain(), urdf_limits(&chain()));
    for case in 0..400 {
        let mut c = valid_acceleration(&mut rng);
        assert_eq!(c.validate(), Ok(()), "case {case}: {c:?}");
        let t = c.period_s;
        let setting = match rng.below(6) {
            0 => {
                c.rcm_accel_kp = breaking(&mut rng, 1.0 / (t * t));
                "rcm_accel_kp"
            }
            1 => {
                c.rcm_accel_kd = breaking(&mut rng, 1.0 / t);
                "rcm_accel_kd"
            }
            2 => {
                c.tip_accel_gain = Some(breaking(&mut rng, 1.0 / t));
                "tip_accel_gain"
            }
            3 => {
                c.tip_gain = breaking(&mut rng, 1e3);
                "tip_gain"
            }
            4 => {
                c.null_space_damping_per_s = breaking(&mut rng, 1.0 / t);
                "null_space_damping_per_s"
            }
            5 => {
                c.tip_angular_weight_m = breaking_weight(&mut rng);
                "tip_angular_weight_m"
            }
            _ => {
                c.look_ahead = MAX_LOOK_AHEAD + 1 + rng.below(1000);
                "look_ahead"
            }
        };
        let err = c.validate().unwrap_err();
        assert_eq!(err.setting, setting, "case {case}: {err}");
        match Controller::new(chain.clone(), limits.clone(), c) {
            Err(ControllerError::Config(e)) => assert!(same(&e, &err), "{e:?} vs {err:?}"),
            other => panic!("case {case}: {other:?}"),
        }
    }
}

#[test]
fn the_rcm_filter_rule_is_at_critical_damping() {
    // τ·K_p = 1/4 (the filtered loop τ s² + s + K_p critically damped) passes; above fails.
    let mut c = config(0.0);
    c.rcm_kp = 10.0;
    c.rcm_error_filter_s = Some(0.025);
    assert_eq!(c.validate(), Ok(()));
    c.rcm_error_filter_s = Some(f64::from_bits(0.025f64.to_bits() + 4));
    let err = c.validate().unwrap_err();
    assert_eq!(err.setting, "rcm_error_filter_s");
    assert!(err.message().contains("τ·K"), "{err}");
}

#[test]
fn the_per_period_rule_is_at_one_correction_per_period() {
    // K·T = 1 exactly is allowed; the next number above is not.
    let mut c = config(0.0);
    c.period_s = T;
    c.rcm_kp = 1.0 / T;
    assert_eq!(c.validate(), Ok(()));
    c.rcm_kp = f64::from_bits((1.0 / T).to_bits() + 4);
    let err = c.validate().unwrap_err();
    assert_eq!(err.setting, "rcm_kp");
    assert!(err.message().contains("K·T"), "{err}");
}
