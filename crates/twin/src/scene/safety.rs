//! The scene's safety settings: the insertion range at the port and the RCM alarm.

use pivot_control::InsertionRange;

use super::locate::Locator;
use pivot_control::Level;

use super::schema::SceneFile;
use super::SceneError;
use crate::run::rcm_watch::{Convergence, RcmWatch, MAX_START_ALARMS};

/// How far from each end of the shaft the port is kept by default (m).
pub const DEFAULT_INSERTION_MARGIN_M: f64 = 0.02;
/// Default deceleration of the insertion motion at a bound of the range (m/s²).
pub const DEFAULT_INSERTION_DECELERATION_M_S2: f64 = 0.2;

/// The insertion range for a shaft `shaft_m` long whose port starts at depth `start_m`.
/// Without `trocar.insertion_range_m` it is 20 mm from each end, widened to the start; a
/// range given that does not hold the start is refused.
pub(super) fn insertion_range(
    file: &SceneFile,
    shaft_m: f64,
    start_m: f64,
    at: &Locator,
) -> Result<InsertionRange, SceneError> {
    let t = &file.trocar;
    let deceleration_m_s2 = t
        .insertion_deceleration_m_s2
        .unwrap_or(DEFAULT_INSERTION_DECELERATION_M_S2);
    let key = "trocar.insertion_range_m";
    let range = match t.insertion_range_m {
        Some([min_m, max_m]) => {
            let range = InsertionRange {
                min_m,
                max_m,
                deceleration_m_s2,
            };
            range
                .check()
                .map_err(|e| super::controller::located(&e, at))?;
            if !super::checks::within_length(max_m, shaft_m) {
                return Err(at.error(
                    key,
                    format!("max {max_m} m is beyond the shaft's length ({shaft_m:.4} m)"),
                ));
            }
            if !(min_m..=max_m).contains(&start_m) {
                return Err(at.error(
                    key,
                    format!("the port starts at depth {start_m:.4} m, outside [{min_m}, {max_m}]"),
                ));
            }
            range
        }
        None => InsertionRange {
            min_m: DEFAULT_INSERTION_MARGIN_M.min(start_m),
            max_m: (shaft_m - DEFAULT_INSERTION_MARGIN_M).max(start_m),
            deceleration_m_s2,
        },
    };
    Ok(range)
}

/// `controller.rcm_alarm_m`, `rcm_settling_s`, `on_rcm_lost`, and the start's
/// convergence from the model RCM error `initial_error_m` (m) at the start pose. A start
/// more than [`MAX_START_ALARMS`] alarms off the registered point is refused, with the
/// time its gain would need.
pub(super) fn rcm_watch(
    file: &SceneFile,
    initial_error_m: f64,
    at: &Locator,
) -> Result<RcmWatch, SceneError> {
    let (c, w) = (&file.controller.config, &file.controller.watch);
    at.positive(&[("controller.rcm_alarm_m", w.rcm_alarm_m)])?;
    at.non_negative(&[("controller.rcm_settling_s", w.rcm_settling_s)])?;
    let start = match c.level {
        Level::Velocity => Convergence::velocity(initial_error_m, c.rcm_kp),
        Level::Acceleration => {
            Convergence::acceleration(initial_error_m, c.rcm_accel_kp, c.rcm_accel_kd)
        }
    };
    let watch = RcmWatch {
        alarm_m: w.rcm_alarm_m,
        settling_s: w.rcm_settling_s,
        on_lost: w.on_rcm_lost,
        start,
    };
    if initial_error_m > MAX_START_ALARMS * w.rcm_alarm_m {
        return Err(at.error(
            "robot.initial_q",
            format!(
                "the shaft starts {:.3} mm from the registered RCM point, more than {MAX_START_ALARMS} × \
                 the alarm ({:.3} mm): converging would drag the port that far through the body wall \
                 (the RCM gain would need until t = {:.2} s). Start the shaft at the port, or register \
                 the point where it is (trocar.position_m or trocar.insertion_depth_m)",
                initial_error_m * 1e3,
                w.rcm_alarm_m * 1e3,
                watch.converged_by_s()
            ),
        ));
    }
    Ok(watch)
}

/// `[teleop]`: a positive timeout and speed, addresses that parse, a sane datagram size.
pub(super) fn teleop(
    file: &SceneFile,
    at: &Locator,
) -> Result<crate::teleop::TeleopConfig, SceneError> {
    let t = &file.teleop;
    at.positive(&[
        ("teleop.timeout_ms", t.timeout_ms),
        ("teleop.max_speed_m_s", t.max_speed_m_s),
    ])?;
    let mut allow_from = Vec::with_capacity(t.allow_from.len());
    for (i, a) in t.allow_from.iter().enumerate() {
        let ip = a.trim().parse().map_err(|_| {
            at.error(
                &format!("teleop.allow_from[{i}]"),
                format!("{:?} is not an IP address", crate::text::truncated(a, 60)),
            )
        })?;
        allow_from.push(ip);
    }
    if !(64..=65_507).contains(&t.max_datagram_bytes) {
        return Err(at.error(
            "teleop.max_datagram_bytes",
            format!(
                "{} must be between 64 and 65507 bytes",
                t.max_datagram_bytes
            ),
        ));
    }
    Ok(crate::teleop::TeleopConfig {
        timeout_s: t.timeout_ms * 1e-3,
        max_speed_m_s: t.max_speed_m_s,
        allow_from,
        max_datagram_bytes: t.max_datagram_bytes,
    })
}
