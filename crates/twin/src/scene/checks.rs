//! Sizes and shapes a scene may have: how many periods a run, how long a look-ahead, how
//! many capsules and joints, how long a name; gains and physical magnitudes a run can
//! take; where an array of the wrong length is; and numbers printed as a person writes them.

use super::locate::Locator;
use super::SceneError;

/// Keys whose values are fixed-size arrays, and their sizes.
const FIXED_ARRAYS: [(&str, usize); 11] = [
    ("position", 2),
    ("insertion_range_m", 2),
    ("size", 2),
    ("gravity_m_s2", 3),
    ("offset_m", 3),
    ("push_n", 3),
    ("position_m", 3),
    ("normal", 3),
    ("angular_rad_s", 3),
    ("eye_m", 3),
    ("target_m", 3),
];

/// Lengths computed from the chain's poses are trusted to this fraction (at least 1 m ×
/// it): a value written as a computed length is not refused for the rounding in between.
const LENGTH_ROUNDING: f64 = 1e-12;

/// Whether `value_m` lies in [0, `length_m`] up to the rounding of a computed length.
pub(super) fn within_length(value_m: f64, length_m: f64) -> bool {
    let rounding = LENGTH_ROUNDING * length_m.max(1.0);
    value_m >= -rounding && value_m <= length_m + rounding
}

/// For serde's "invalid length N" (no span): the path of the first array of that length
/// under a key that takes a fixed-size array of another length.
pub(super) fn wrong_length_array(table: &toml::Table, message: &str) -> Option<String> {
    let n: usize = message
        .strip_prefix("invalid length ")?
        .split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()?;
    let mut stack: Vec<(String, &toml::Table)> = vec![(String::new(), table)];
    while let Some((prefix, t)) = stack.pop() {
        for (k, v) in t {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(sub) => stack.push((path, sub)),
                toml::Value::Array(a)
                    if a.len() == n
                        && FIXED_ARRAYS
                            .iter()
                            .any(|(key, size)| key == k && *size != n) =>
                {
                    return Some(path);
                }
                _ => {}
            }
        }
    }
    None
}

/// The most control periods one run may have: its trace is kept in memory (about 1 kB a
/// period for the 9-joint robot on the physics plant), so 10 million periods (2.8 h at
/// 1 ms) is about 10 GB.
pub const MAX_PERIODS: usize = 10_000_000;
/// Rapier solver iterations per physics step.
pub const MAX_SOLVER_ITERATIONS: usize = 100;
/// Capsules per cannula ring (each is a collider the physics step tests).
pub const MAX_CAPSULES: usize = 256;
/// A scene's name becomes a directory name.
pub const MAX_NAME_BYTES: usize = 100;
/// Encoder noise (standard deviation) and quantum (rad): beyond this a reading says nothing.
pub const MAX_ENCODER_ERROR_RAD: f64 = 0.1;
/// The finest encoder quantum (rad): finer than any encoder, and q / quantum stays finite.
pub const MIN_QUANTUM_RAD: f64 = 1e-12;
/// The trocar body's sizes (m): larger than any body wall.
pub const MAX_TROCAR_SIZE_M: f64 = 1.0;
/// A path input's radius, pitch per lap (m): larger than any robot's workspace.
pub const MAX_PATH_SIZE_M: f64 = 10.0;
/// A path input's angular velocity (rad/s): no instrument wrist turns faster.
pub const MAX_ANGULAR_RAD_S: f64 = 100.0;
/// A lap spans at least this many control periods (a shorter one is sampled as noise).
pub const MIN_PERIODS_PER_LAP: f64 = 10.0;
/// Joints of a chain: saturation is recorded as a 64-bit mask per period.
pub const MAX_JOINTS: usize = 64;

pub use pivot_sns::numbers::readable;

/// The number of control periods in `duration_s`: at least one, at most [`MAX_PERIODS`].
pub(super) fn periods(duration_s: f64, period_s: f64, at: &Locator) -> Result<usize, SceneError> {
    let n = (duration_s / period_s).round();
    // Blame the value no controller has: a period below 10 µs or above 1 s.
    let odd_period = !(1e-5..=1.0).contains(&period_s);
    let key = if odd_period {
        "controller.period_s"
    } else {
        "duration_s"
    };
    if n < 1.0 {
        return Err(at.error(
            key,
            format!(
                "{} s is shorter than one control period ({} s)",
                readable(duration_s),
                readable(period_s)
            ),
        ));
    }
    if n > MAX_PERIODS as f64 {
        return Err(at.error(
            key,
            format!(
                "{} s at a period of {} s is {:.3e} periods; a run may have at most {MAX_PERIODS}",
                readable(duration_s),
                readable(period_s),
                n
            ),
        ));
    }
    Ok(n as usize)
}

/// The RCM (2 rows) and the tip task (3 or 6) need that many joints; fewer is refused
/// unless `controller.allow_task_conflict`: the tip task would be in conflict every period.
pub(super) fn task_rows(
    c: &super::schema::ControllerSection,
    n: usize,
    at: &Locator,
) -> Result<(), SceneError> {
    let rows = 2 + if c.config.translation_only { 3 } else { 6 };
    if rows > n && !c.watch.allow_task_conflict {
        return Err(at.error(
            "controller.translation_only",
            format!(
                "the RCM (2 rows) and the tip task ({} rows) need {rows} degrees of freedom; \
                 the chain has {n} joints, so the tip task would be in conflict the whole run. \
                 Track translation only (`controller.translation_only = true`), or accept the \
                 conflict with `controller.allow_task_conflict = true`",
                rows - 2
            ),
        ));
    }
    Ok(())
}

/// Each value must be at most `max` (in the key's unit); `what` says what the bound
/// keeps out (a value that would overflow the first period, or no robot's).
pub(super) fn at_most(
    values: &[(&str, f64)],
    max: f64,
    what: &str,
    at: &Locator,
) -> Result<(), SceneError> {
    match values.iter().find(|(_, v)| v.abs() > max) {
        Some((key, v)) => Err(at.error(
            key,
            format!(
                "{} is too large: at most {} {what}",
                readable(*v),
                readable(max)
            ),
        )),
        None => Ok(()),
    }
}
