//! The `[input]` section: an analytic tip path or a recorded CSV of twists.

use std::path::Path;

use nalgebra::{Rotation3, Vector3};

use super::checks::{at_most, readable, MAX_ANGULAR_RAD_S, MAX_PATH_SIZE_M, MIN_PERIODS_PER_LAP};
use super::locate::{finite3, Locator};
use super::schema::{InputKind, InputSection, SceneFile};
use super::SceneError;

use crate::run::input::{Input, PathMotion, Playback, RecordedTwists, Shape, Timing};

/// The fastest and largest a recording may be replayed: a factor beyond which no hand
/// motion stays one (and speeds would leave every robot's reach).
const MAX_PLAYBACK_FACTOR: f64 = 10.0;

/// The `[input]` playback keys of a recording, checked against it.
fn playback(
    s: &InputSection,
    recorded: &RecordedTwists,
    port_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<Playback, SceneError> {
    let offset_s = s.offset_s.unwrap_or(0.0);
    let speed = s.speed.unwrap_or(1.0);
    let scale = s.scale.unwrap_or(1.0);
    let turn_deg = s.turn_deg.unwrap_or(0.0);
    at.non_negative(&[("input.offset_s", offset_s), ("input.scale", scale)])?;
    at.positive(&[("input.speed", speed)])?;
    at_most(
        &[("input.speed", speed), ("input.scale", scale)],
        MAX_PLAYBACK_FACTOR,
        "(times the recording)",
        at,
    )?;
    if !turn_deg.is_finite() {
        return Err(at.error("input.turn_deg", "must be a finite number"));
    }
    at_most(&[("input.turn_deg", turn_deg)], 360.0, "degrees", at)?;
    let end_s = recorded.times_s[recorded.times_s.len() - 1];
    if offset_s >= end_s {
        return Err(at.error(
            "input.offset_s",
            format!(
                "{} s is not before the recording's last sample ({} s)",
                readable(offset_s),
                readable(end_s)
            ),
        ));
    }
    let axis = nalgebra::Unit::new_normalize(*port_axis);
    Ok(Playback {
        offset_s,
        speed,
        scale,
        turn: Rotation3::from_axis_angle(&axis, turn_deg.to_radians()),
    })
}

pub(super) fn input(
    file: &SceneFile,
    dir: &Path,
    shaft_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<Input, SceneError> {
    let s = &file.input;
    if s.kind == InputKind::Csv {
        return recorded(file, dir, shaft_axis, at).map(Input::Recorded);
    }
    for (key, present) in [
        ("file", s.file.is_some()),
        ("offset_s", s.offset_s.is_some()),
        ("speed", s.speed.is_some()),
        ("scale", s.scale.is_some()),
        ("turn_deg", s.turn_deg.is_some()),
    ] {
        only_for(at, key, present, "csv")?;
    }
    if s.kind != InputKind::Helix {
        only_for(at, "pitch_m", s.pitch_m.is_some(), "helix")?;
    }
    let (radius_m, lap_s) = path_size(file, at)?;
    let timing = timing(file, at)?;
    let [normal, u, w] = plane(s, shaft_axis, at)?;
    let (shape, angular_rad_s) = shape(s, at)?;
    Ok(Input::Path(PathMotion {
        shape,
        radius_m,
        lap_s,
        u,
        w,
        normal,
        timing,
        angular_rad_s,
    }))
}

/// An error for an input key written for a kind of input that does not use it.
fn only_for(at: &Locator, key: &str, present: bool, kinds: &str) -> Result<(), SceneError> {
    if present {
        Err(at.error(
            &format!("input.{key}"),
            format!("only used by {kinds} inputs"),
        ))
    } else {
        Ok(())
    }
}

/// A required positive number of `[input]`.
fn need(at: &Locator, key: &str, v: Option<f64>) -> Result<f64, SceneError> {
    let key = format!("input.{key}");
    let v = v.ok_or_else(|| at.error(&key, "missing"))?;
    at.positive(&[(&key, v)]).map(|()| v)
}

/// A recorded input: the CSV file's twists and how they are played back.
fn recorded(
    file: &SceneFile,
    dir: &Path,
    shaft_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<RecordedTwists, SceneError> {
    let s = &file.input;
    for (key, present) in [
        ("radius_m", s.radius_m.is_some()),
        ("lap_s", s.lap_s.is_some()),
        ("period_s", s.period_s.is_some()),
        ("pitch_m", s.pitch_m.is_some()),
        ("normal", s.normal.is_some()),
        ("start_s", s.start_s.is_some()),
        ("duration_s", s.duration_s.is_some()),
        ("ramp_s", s.ramp_s.is_some()),
        ("angular_rad_s", s.angular_rad_s.is_some()),
    ] {
        only_for(at, key, present, "path (circle, figure-eight, helix)")?;
    }
    let name = s
        .file
        .as_ref()
        .ok_or_else(|| at.error("input.file", "a csv input needs file = \"...\""))?;
    let csv = dir.join(name);
    let text = crate::text::read_text(&csv).map_err(|e| at.error("input.file", e.to_string()))?;
    let mut recorded = super::twist_csv::read_twists(&csv.display().to_string(), &text)
        .map_err(|e| at.error("input.file", e.to_string()))?;
    recorded.playback = playback(s, &recorded, shaft_axis, at)?;
    Ok(recorded)
}

/// The path's size (m) and the time of one lap (s), which must span enough periods.
fn path_size(file: &SceneFile, at: &Locator) -> Result<(f64, f64), SceneError> {
    let s = &file.input;
    let radius_m = need(at, "radius_m", s.radius_m)?;
    // `period_s` is the old name of `lap_s`: either may be written, not both.
    let (lap_key, lap) = match (s.lap_s, s.period_s) {
        (Some(_), Some(_)) => {
            return Err(at.error(
                "input.period_s",
                "is the old name of input.lap_s; write one of them",
            ))
        }
        (None, Some(v)) => ("period_s", Some(v)),
        (lap, None) => ("lap_s", lap),
    };
    let lap_s = need(at, lap_key, lap)?;
    at_most(
        &[("input.radius_m", radius_m)],
        MAX_PATH_SIZE_M,
        "m (larger than any robot's workspace)",
        at,
    )?;
    let period_s = file.controller.config.period_s;
    if lap_s < MIN_PERIODS_PER_LAP * period_s {
        return Err(at.error(
            &format!("input.{lap_key}"),
            format!(
                "a lap of {} s spans fewer than {MIN_PERIODS_PER_LAP} control periods of {} s",
                readable(lap_s),
                readable(period_s)
            ),
        ));
    }
    Ok((radius_m, lap_s))
}

/// When the motion starts, how long it lasts, and its ramps (s).
fn timing(file: &SceneFile, at: &Locator) -> Result<Timing, SceneError> {
    let s = &file.input;
    let start_s = s.start_s.unwrap_or(0.0);
    at.non_negative(&[("input.start_s", start_s)])?;
    let duration_s = match s.duration_s {
        Some(d) => need(at, "duration_s", Some(d))?,
        None => (file.duration_s - start_s).max(0.0),
    };
    let ramp_s = s.ramp_s.unwrap_or(0.0);
    if !(ramp_s.is_finite() && ramp_s >= 0.0 && 2.0 * ramp_s <= duration_s) {
        return Err(at.error(
            "input.ramp_s",
            format!(
                "{} must be ≥ 0 and at most half the motion's duration ({} s)",
                readable(ramp_s),
                readable(duration_s)
            ),
        ));
    }
    Ok(Timing {
        start_s,
        duration_s,
        ramp_s,
    })
}

/// The path's plane: its unit normal and two unit vectors in it (base frame).
fn plane(
    s: &InputSection,
    shaft_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<[Vector3<f64>; 3], SceneError> {
    let normal = match s.normal {
        Some(v) => {
            let v = finite3("input.normal", v, at)?;
            if v.norm() < 1e-9 {
                return Err(at.error("input.normal", "must not be zero"));
            }
            v.normalize()
        }
        None => *shaft_axis,
    };
    // u: the base axis least aligned with the normal, made orthogonal to it.
    let mut reference = Vector3::zeros();
    reference[normal.iamin()] = 1.0;
    let u = (reference - normal * normal.dot(&reference)).normalize();
    let w = normal.cross(&u);
    Ok([normal, u, w])
}

/// The path's shape and the tip's constant angular velocity (rad/s).
fn shape(s: &InputSection, at: &Locator) -> Result<(Shape, Vector3<f64>), SceneError> {
    let shape = match s.kind {
        InputKind::Circle => Shape::Circle,
        InputKind::FigureEight => Shape::FigureEight,
        InputKind::Helix => Shape::Helix {
            pitch_m: s.pitch_m.unwrap_or(0.0),
        },
        InputKind::Csv => unreachable!("a recorded input has no shape"),
    };
    if let Shape::Helix { pitch_m } = shape {
        if !pitch_m.is_finite() {
            return Err(at.error("input.pitch_m", "must be finite"));
        }
        at_most(
            &[("input.pitch_m", pitch_m)],
            MAX_PATH_SIZE_M,
            "m per lap (larger than any robot's workspace)",
            at,
        )?;
    }
    let angular_rad_s = match s.angular_rad_s {
        Some(v) => {
            let w = finite3("input.angular_rad_s", v, at)?;
            at_most(
                &[("input.angular_rad_s", w.amax())],
                MAX_ANGULAR_RAD_S,
                "rad/s (no instrument turns that fast)",
                at,
            )?;
            w
        }
        None => Vector3::zeros(),
    };
    Ok((shape, angular_rad_s))
}
