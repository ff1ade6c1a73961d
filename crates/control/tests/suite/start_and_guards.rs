//! Where the command starts, and what a controller refuses: readings past a bound start
//! the command on it (both levels), non-finite readings are errors naming the value, and
//! unusable settings are refused at construction.

use crate::common::{acceleration_config, chain, config, urdf_limits, Q0};
use nalgebra::{Point3, Vector6};
use pivot_control::{Controller, ControllerError, InsertionRange};
use pivot_sns::AccelerationBoxKind;

fn trocar() -> Point3<f64> {
    // Anywhere near the shaft will do for these checks.
    Point3::new(0.5, 0.0, 0.3)
}

#[test]
fn a_reading_past_a_bound_starts_the_command_on_the_bound() {
    let mut limits = urdf_limits(&chain());
    limits[0].position_min = 0.0;
    let mut q = Q0;
    q[0] = -4.5e-6; // an encoder's noise beyond the bound
    let dq = [0.0; 9];
    let still = Vector6::zeros();

    let mut v = Controller::new(chain(), limits.clone(), config(0.0)).unwrap();
    let r = v.step(&q, &dq, &trocar(), &still).unwrap();
    assert!(
        r.q_command[0] >= 0.0,
        "velocity level starts at {}",
        r.q_command[0]
    );
    assert_eq!(r.crossed, 0);

    let cfg = acceleration_config(AccelerationBoxKind::Extended, 0);
    let mut a = Controller::new(chain(), limits, cfg).unwrap();
    let r = a.step(&q, &dq, &trocar(), &still).unwrap();
    assert!(
        r.q_command[0] >= 0.0,
        "acceleration level starts at {}",
        r.q_command[0]
    );
    assert_eq!(r.crossed, 0);
}

#[test]
fn non_finite_readings_and_inputs_are_errors_naming_them() {
    let limits = urdf_limits(&chain());
    let mut v = Controller::new(chain(), limits, config(0.0)).unwrap();
    let mut q = Q0;
    q[3] = f64::NAN;
    let err = v
        .step(&q, &[0.0; 9], &trocar(), &Vector6::zeros())
        .unwrap_err();
    assert!(err.is_non_finite());
    assert_eq!(err.to_string(), "q_measured[3] is not finite (NaN)");
    let mut input = Vector6::zeros();
    input[1] = f64::INFINITY;
    let err = v.step(&Q0, &[0.0; 9], &trocar(), &input).unwrap_err();
    assert!(err.is_non_finite(), "{err}");
}

#[test]
fn unusable_settings_are_refused_at_construction() {
    let limits = urdf_limits(&chain());
    for period in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let cfg = pivot_control::ControllerConfig {
            period_s: period,
            ..config(0.0)
        };
        let err = Controller::new(chain(), limits.clone(), cfg).unwrap_err();
        assert!(matches!(err, ControllerError::Config(_)), "{period}: {err}");
    }
    let bad = InsertionRange {
        min_m: 0.3,
        max_m: 0.1,
        deceleration_m_s2: 0.2,
    };
    let cfg = pivot_control::ControllerConfig {
        insertion: Some(bad),
        ..config(0.0)
    };
    assert!(Controller::new(chain(), limits, cfg).is_err());
}
