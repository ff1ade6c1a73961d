//! Sizes and shapes a scene may have: how many periods a run, how long a look-ahead, how
//! many capsules and joints, how long a name; where an array of the wrong length is; and
//! numbers printed as a person writes them.

use super::resolve::Locator;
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
/// The look-ahead simulates this many periods per period at most.
pub const MAX_LOOK_AHEAD: usize = 1_000;
/// Rapier solver iterations per physics step.
pub const MAX_SOLVER_ITERATIONS: usize = 100;
/// Capsules per cannula ring (each is a collider the physics step tests).
pub const MAX_CAPSULES: usize = 256;
/// A scene's name becomes a directory name.
pub const MAX_NAME_BYTES: usize = 100;
/// Joints of a chain: saturation is recorded as a 64-bit mask per period.
pub const MAX_JOINTS: usize = 64;

/// A number as a person writes it: at most 6 significant digits (0.4, not
/// 0.39999999999999997), in scientific form when very large or small.
pub fn readable(v: f64) -> String {
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    let a = rounded.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{rounded:e}")
    } else {
        format!("{rounded}")
    }
}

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
    let rows = 2 + if c.translation_only { 3 } else { 6 };
    if rows > n && !c.allow_task_conflict {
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
