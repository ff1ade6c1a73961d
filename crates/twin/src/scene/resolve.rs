//! From a scene file on disk (plus `--set` overrides) to a runnable [`Scene`]: the URDF
//! chain, the limits in force, the start state, the trocar point, the controller settings
//! and the input motion, each fault located at its file, line and key.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use pivot_control::{AccelerationConfig, ControllerConfig};
use pivot_kinematics::Chain;
use pivot_sns::AccelerationBoxKind;
use pivot_sns::{JointLimits, SolverConfig};
use pivot_tasks::RcmAccelerationGains;
use serde::Deserialize;

use pivot_physics::model::Primitive;
use pivot_physics::{EncoderConfig, MotorGains, PlantConfig, RobotModel, TrocarConfig};

use super::schema::{InputKind, Level, PlantKind, SceneFile};
use super::source::{KeyPath, Seg, SourceMap};
use super::video::{video_settings, VideoSettings};
use super::SceneError;
use crate::assertions::{Assertion, Metric};
use crate::input::{Input, PathMotion, RecordedTwists, Shape, Timing};

/// A scene ready to run.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    /// The scene file, as given.
    pub path: PathBuf,
    /// The file's content after overrides.
    pub file: SceneFile,
    pub chain: Chain,
    /// Limits in force, chain order.
    pub limits: Vec<JointLimits>,
    pub initial_q: Vec<f64>,
    /// The registered trocar point (base frame, m).
    pub trocar: Point3<f64>,
    pub controller: ControllerConfig,
    /// Set when the scene runs the acceleration level (`controller.level`).
    pub acceleration: Option<AccelerationConfig>,
    pub input: Input,
    pub assertions: Vec<Assertion>,
    /// Control periods to run.
    pub steps: usize,
    /// Where outputs go unless the caller says otherwise.
    pub out_dir: PathBuf,
    /// The physics twin's set-up, with `plant = "physics"`.
    pub physics: Option<PhysicsSetup>,
    /// The URDF file the chain was read from.
    pub urdf: PathBuf,
    /// The port axis: the shaft's direction at the start (unit, base frame).
    pub port_axis: Vector3<f64>,
    pub video: VideoSettings,
    /// When the RCM counts as lost, and what the run does then.
    pub rcm_watch: crate::rcm_watch::RcmWatch,
}

/// Everything the physics plant needs, checked.
#[derive(Clone, Debug)]
pub struct PhysicsSetup {
    pub model: RobotModel,
    pub plant: PlantConfig,
    pub encoder: EncoderConfig,
    pub trocar: TrocarConfig,
    /// Link indices (in `model`) of the shaft's start and end.
    pub shaft: (usize, usize),
    pub push_n: Vector3<f64>,
    pub push_start_s: f64,
    pub push_duration_s: f64,
    /// Tolerances for counting plant joint values beyond limits: rad, fraction of speed.
    pub position_tolerance_rad: f64,
    pub velocity_tolerance: f64,
}

/// Default acceleration limit when neither the joint nor the scene gives one (rad/s²).
pub const DEFAULT_ACCELERATION: f64 = 10.0;

impl Scene {
    /// Loads and checks a scene. `overrides` are `key.path=value` strings; the value is read
    /// as a TOML value, or as a string when it is not one.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let file_name = path.display().to_string();
        let text = crate::text::read_text(path)
            .map_err(|e| SceneError::new(&file_name, e.message).at_line(e.line))?;
        let map = SourceMap::new(&text);
        let at_offset = |e: &toml::de::Error| {
            let message = e.message().trim_end();
            let mut err = SceneError::new(&file_name, message);
            // "missing field `x`": name the key and its table, not what the span starts at.
            let missing = message
                .strip_prefix("missing field `")
                .and_then(|m| m.split('`').next());
            match (e.span(), missing) {
                (Some(span), Some(field)) => {
                    let table = map.key_at(span.start).filter(|_| span.start > 0);
                    err = match &table {
                        Some(t) => err
                            .at_line(Some(map.line_col(span.start).0))
                            .key(format!("{t}.{field}")),
                        None => err.key(field.to_string()),
                    };
                    err.message = match table {
                        Some(t) => format!("missing key `{field}` in [{t}]"),
                        None => format!("missing key `{field}` (or its table [{field}])"),
                    };
                }
                (Some(span), None) => {
                    let (line, col) = map.line_col(span.start);
                    err = err.at_line(Some(line)).at_column(Some(col));
                    if let Some(key) = map.key_at(span.start) {
                        err = err.key(key.to_string());
                    }
                }
                _ => {}
            }
            err
        };
        let mut table: toml::Table = toml::from_str(&text).map_err(|e| at_offset(&e))?;
        let mut overridden = Vec::new();
        for arg in overrides {
            let key = apply_override(&mut table, arg)
                .map_err(|m| SceneError::new(&file_name, m).key(format!("--set {arg}")))?;
            overridden.push((key, arg.clone()));
        }
        let file = match SceneFile::deserialize(table.clone()) {
            Ok(f) => f,
            Err(e) => {
                // Report with the file's own spans when the file alone is at fault.
                if let Err(e) = toml::from_str::<SceneFile>(&text) {
                    return Err(at_offset(&e));
                }
                let mut err = SceneError::new(&file_name, e.message().trim_end());
                // A fixed-size array of the wrong length carries no span: find it.
                if let Some(key) = wrong_length_array(&table, e.message()) {
                    let path = KeyPath::parse(&key).unwrap_or_default();
                    err = err.at_line(map.line_of(&path)).key(key);
                    return Err(err);
                }
                if overrides.is_empty() {
                    return Err(err);
                }
                return Err(err.key(format!("--set {}", overrides.join(" --set "))));
            }
        };
        let locate = Locator {
            file: &file_name,
            map: &map,
            overridden: &overridden,
        };
        resolve(path, file, &locate)
    }
}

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
fn wrong_length_array(table: &toml::Table, message: &str) -> Option<String> {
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

/// Turns key paths into located errors.
pub(super) struct Locator<'a> {
    file: &'a str,
    map: &'a SourceMap<'a>,
    overridden: &'a [(KeyPath, String)],
}

impl Locator<'_> {
    pub(super) fn error(&self, key: &str, message: impl Into<String>) -> SceneError {
        let path = KeyPath::parse(key).unwrap_or_default();
        let err = SceneError::new(self.file, message);
        if let Some((_, arg)) = self
            .overridden
            .iter()
            .find(|(k, _)| path.starts_with(k) || k.starts_with(&path))
        {
            return err.key(format!("{key} (from --set {arg})"));
        }
        err.at_line(self.map.line_of(&path)).key(key)
    }

    /// Whether the user wrote `key` (in the file or with `--set`), not a default.
    pub(super) fn written(&self, key: &str) -> bool {
        let Some(path) = KeyPath::parse(key) else {
            return false;
        };
        self.map.span_of(&path).is_some()
            || self
                .overridden
                .iter()
                .any(|(k, _)| path.starts_with(k) || k.starts_with(&path))
    }

    /// Each value must be finite and > 0.
    pub(super) fn positive(&self, values: &[(&str, f64)]) -> Result<(), SceneError> {
        match values.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            Some((key, v)) => Err(self.error(key, format!("{v} must be a positive number"))),
            None => Ok(()),
        }
    }

    /// Each value must be finite and ≥ 0.
    pub(super) fn non_negative(&self, values: &[(&str, f64)]) -> Result<(), SceneError> {
        match values.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
            Some((key, v)) => Err(self.error(key, format!("{v} must be a finite number ≥ 0"))),
            None => Ok(()),
        }
    }
}

fn apply_override(table: &mut toml::Table, arg: &str) -> Result<KeyPath, String> {
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| "expected key.path=value".to_string())?;
    let path = KeyPath::parse(key.trim()).ok_or_else(|| format!("bad key path \"{key}\""))?;
    let value = value.trim();
    let parsed: toml::Value = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let mut slot: &mut toml::Value = table
        .entry(match &path.0[0] {
            Seg::Key(k) => k.clone(),
            Seg::Index(_) => unreachable!("paths start with a key"),
        })
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    for seg in &path.0[1..] {
        slot = match (seg, slot) {
            (Seg::Key(k), toml::Value::Table(t)) => t
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            (Seg::Index(i), toml::Value::Array(a)) => {
                let len = a.len();
                a.get_mut(*i)
                    .ok_or_else(|| format!("index {i} is past the end ({len} elements)"))?
            }
            (_, other) => {
                return Err(format!(
                    "cannot go into a {} value at {key}",
                    other.type_str()
                ))
            }
        };
    }
    *slot = parsed;
    Ok(path)
}

fn resolve(path: &Path, file: SceneFile, at: &Locator) -> Result<Scene, SceneError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let c = &file.controller;
    at.positive(&[
        ("duration_s", file.duration_s),
        ("controller.period_s", c.period_s),
    ])?;
    let period = c.period_s;
    let steps = periods(file.duration_s, period, at)?;
    at.non_negative(&[
        ("controller.rcm_kp", c.rcm_kp),
        ("controller.rcm_kv", c.rcm_kv),
        ("controller.tip_gain", c.tip_gain),
        ("controller.damping_max", c.damping_max),
        ("controller.damping_threshold", c.damping_threshold),
        ("controller.rcm_accel_kp", c.rcm_accel_kp),
        ("controller.rcm_accel_kd", c.rcm_accel_kd),
        ("controller.tip_accel_gain", c.tip_accel_gain),
    ])?;

    if c.look_ahead > MAX_LOOK_AHEAD {
        return Err(at.error(
            "controller.look_ahead",
            format!(
                "{} periods: each period would simulate that many ahead; at most {MAX_LOOK_AHEAD}",
                c.look_ahead
            ),
        ));
    }

    let urdf = dir.join(&file.robot.urdf);
    let r = &file.robot;
    let chain = Chain::from_urdf_file(&urdf, &r.base, &r.tip)
        .map_err(|e| at.error("robot.urdf", e.to_string()))?;
    for (key, link) in [
        ("robot.shaft_start", &r.shaft_start),
        ("robot.shaft_end", &r.shaft_end),
    ] {
        if chain.link(link).is_none() {
            return Err(at.error(
                key,
                format!(
                    "no link \"{link}\" on the chain {} → {}; links: {}",
                    r.base,
                    r.tip,
                    chain.link_names().join(", ")
                ),
            ));
        }
    }

    let limits = joint_limits(&chain, &file, at)?;
    let n = chain.dof();
    if n > MAX_JOINTS {
        return Err(at.error(
            "robot.tip",
            format!(
                "the chain {} → {} has {n} joints; pivot supports at most {MAX_JOINTS}",
                r.base, r.tip
            ),
        ));
    }
    if r.initial_q.len() != n {
        return Err(at.error(
            "robot.initial_q",
            format!("{} values, the chain has {n} joints", r.initial_q.len()),
        ));
    }
    for (i, (&q, l)) in r.initial_q.iter().zip(&limits).enumerate() {
        let name = &chain.joints()[i].name;
        if !q.is_finite() {
            return Err(at.error(
                &format!("robot.initial_q[{i}]"),
                format!("{q} is not finite"),
            ));
        }
        if q < l.position_min || q > l.position_max {
            return Err(at.error(
                &format!("robot.initial_q[{i}]"),
                format!(
                    "{name} starts at {}, outside its position limits [{}, {}]",
                    readable(q),
                    readable(l.position_min),
                    readable(l.position_max)
                ),
            ));
        }
    }

    let mut data = chain.new_data();
    chain
        .forward_kinematics(&r.initial_q, &mut data)
        .map_err(|e| at.error("robot.initial_q", e.to_string()))?;
    let origin = |link: &str| data.link_pose(chain.link(link).unwrap()).translation.vector;
    let (ps, pe) = (origin(&r.shaft_start), origin(&r.shaft_end));
    let shaft = pe - ps;
    if shaft.norm() < 1e-6 {
        return Err(at.error("robot.shaft_end", "the shaft start and end coincide"));
    }
    let axis = shaft.normalize();
    let trocar = match (file.trocar.position_m, file.trocar.insertion_depth_m) {
        (Some(p), None) => finite3("trocar.position_m", p, at).map(Point3::from)?,
        (None, Some(d)) => {
            if !(d.is_finite() && d >= 0.0 && d <= shaft.norm()) {
                return Err(at.error(
                    "trocar.insertion_depth_m",
                    format!("{d} must lie within the shaft (0 to {} m)", shaft.norm()),
                ));
            }
            Point3::from(pe - axis * d)
        }
        _ => {
            return Err(at.error(
                "trocar",
                "give exactly one of position_m or insertion_depth_m",
            ))
        }
    };

    let start_depth = {
        let lambda = ((trocar.coords - ps).dot(&shaft) / shaft.norm_squared()).clamp(0.0, 1.0);
        (1.0 - lambda) * shaft.norm()
    };
    let insertion = super::safety::insertion_range(&file, shaft.norm(), start_depth, at)?;
    let rcm_watch = super::safety::rcm_watch(&file, at)?;

    let input = input(&file, dir, &axis, at)?;

    let physics = match file.plant {
        PlantKind::Ideal => None,
        PlantKind::Physics => Some(physics_setup(
            &file, &urdf, &chain, period, &trocar, &axis, at,
        )?),
    };

    let mut assertions = Vec::new();
    for (i, a) in file.assertions.iter().enumerate() {
        let metric = Metric::parse(&a.metric).ok_or_else(|| {
            let names: Vec<String> = Metric::all().iter().map(Metric::name).collect();
            at.error(
                &format!("assert[{i}].metric"),
                format!(
                    "unknown metric \"{}\"; known: {}",
                    a.metric,
                    names.join(", ")
                ),
            )
        })?;
        if a.max.is_none() && a.min.is_none() {
            return Err(at.error(&format!("assert[{i}]"), "give max, min or both"));
        }
        if let (Some(lo), Some(hi)) = (a.min, a.max) {
            if lo > hi {
                return Err(at.error(
                    &format!("assert[{i}].min"),
                    format!(
                        "min {} is above max {}: the assertion could never pass",
                        readable(lo),
                        readable(hi)
                    ),
                ));
            }
        }
        for (k, v) in [("max", a.max), ("min", a.min)] {
            if v.is_some_and(f64::is_nan) {
                return Err(at.error(&format!("assert[{i}].{k}"), "NaN is not a bound"));
            }
        }
        assertions.push(Assertion {
            metric,
            max: a.max,
            min: a.min,
        });
    }
    if let Some(sweep) = &file.sweep {
        if KeyPath::parse(&sweep.key).is_none() || sweep.values.is_empty() {
            return Err(at.error("sweep", "needs a key path and at least one value"));
        }
        if let Some(i) = sweep.values.iter().position(|v| !v.is_finite()) {
            return Err(at.error(
                &format!("sweep.values[{i}]"),
                format!("{} is not a finite number", sweep.values[i]),
            ));
        }
    }

    let name = file.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy().into_owned())
    });
    if name.is_empty()
        || name.contains(['/', '\\'])
        || name.chars().any(char::is_control)
        || name.len() > MAX_NAME_BYTES
        || name == "."
        || name == ".."
    {
        return Err(at.error(
            "name",
            format!(
                "{:?} cannot name a directory (no slashes or control characters, at most {MAX_NAME_BYTES} bytes)",
                crate::text::truncated(&name, 60)
            ),
        ));
    }
    let out_dir = file
        .outputs
        .dir
        .as_ref()
        .map_or_else(|| Path::new("out").join(&name), PathBuf::from);
    let mut framed: Vec<Point3<f64>> = chain
        .link_names()
        .iter()
        .filter_map(|l| chain.link(l))
        .map(|l| Point3::from(data.link_pose(l).translation.vector))
        .collect();
    framed.push(trocar);
    let video = video_settings(&file.video, period, &framed, &trocar, at)?;
    let controller = ControllerConfig {
        period_s: period,
        rcm_kp: c.rcm_kp,
        rcm_kv: c.rcm_kv,
        tip_gain: c.tip_gain,
        translation_only: c.translation_only,
        braking: c.braking,
        acceleration_window: c.acceleration_window,
        solver: SolverConfig {
            damping_threshold: c.damping_threshold,
            max_damping: c.damping_max,
            exact_scale: c.exact_scale,
            ..SolverConfig::default()
        },
        insertion: Some(insertion),
        shaft_start: r.shaft_start.clone(),
        shaft_end: r.shaft_end.clone(),
        tip: r.tip.clone(),
    };
    let acceleration = (c.level == Level::Acceleration).then(|| AccelerationConfig {
        period_s: period,
        rcm: RcmAccelerationGains {
            kp: c.rcm_accel_kp,
            kd: c.rcm_accel_kd,
        },
        tip_gain: c.tip_gain,
        tip_accel_gain: c.tip_accel_gain,
        translation_only: c.translation_only,
        look_ahead: c.look_ahead,
        box_kind: match c.acceleration_box {
            super::schema::AccelerationBox::Extended => AccelerationBoxKind::Extended,
            super::schema::AccelerationBox::Original => AccelerationBoxKind::Original,
        },
        solver: controller.solver,
        insertion: Some(insertion),
        shaft_start: r.shaft_start.clone(),
        shaft_end: r.shaft_end.clone(),
        tip: r.tip.clone(),
    });
    Ok(Scene {
        acceleration,
        name,
        path: path.to_path_buf(),
        initial_q: r.initial_q.clone(),
        chain,
        limits,
        trocar,
        controller,
        input,
        assertions,
        steps,
        out_dir,
        physics,
        urdf,
        port_axis: axis,
        video,
        rcm_watch,
        file,
    })
}

#[allow(clippy::too_many_arguments)]
fn physics_setup(
    file: &SceneFile,
    urdf: &Path,
    chain: &Chain,
    period: f64,
    registered: &Point3<f64>,
    shaft_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<PhysicsSetup, SceneError> {
    let r = &file.robot;
    let p = &file.physics;
    let model = RobotModel::from_urdf_file(urdf, &r.base, &r.tip)
        .map_err(|e| at.error("robot.urdf", e.to_string()))?;
    let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    for name in p.joints.keys() {
        if !names.contains(&name.as_str()) {
            return Err(at.error(
                &format!("physics.joints.{name}"),
                format!(
                    "no joint \"{name}\" on the chain; joints: {}",
                    names.join(", ")
                ),
            ));
        }
    }
    if p.solver_iterations == 0 {
        return Err(at.error("physics.solver_iterations", "must be at least 1"));
    }
    let gravity = finite3("physics.gravity_m_s2", p.gravity_m_s2, at)?;
    let mut gains = Vec::new();
    for (k, (_, j)) in model.moving_joints().enumerate() {
        let o = p.joints.get(&j.name).cloned().unwrap_or_default();
        let key = format!("physics.joints.{}", j.name);
        let g = MotorGains {
            stiffness: o.stiffness.unwrap_or(p.stiffness),
            damping: o.damping.unwrap_or(p.damping),
            max_force: o.max_force.unwrap_or(j.effort),
        };
        at.positive(&[
            (&format!("{key}.stiffness"), g.stiffness),
            (&format!("{key}.damping"), g.damping),
        ])?;
        at.positive(&[(&format!("{key}.max_force"), g.max_force)])
            .map_err(|mut e| {
                e.message.push_str(" (the URDF gives no effort limit?)");
                e
            })?;
        debug_assert_eq!(names[k], j.name);
        gains.push(g);
    }
    let e = &file.encoder;
    at.non_negative(&[
        ("physics.position_tolerance_rad", p.position_tolerance_rad),
        ("physics.velocity_tolerance", p.velocity_tolerance),
        ("encoder.noise_rad", e.noise_rad),
        ("encoder.quantum_rad", e.quantum_rad),
    ])?;
    let shaft = match (
        model.link_index(&r.shaft_start),
        model.link_index(&r.shaft_end),
    ) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(at.error("robot.shaft_start", "the shaft links are not on the chain")),
    };
    let shaft_radius = model.links[shaft.0]
        .collisions
        .iter()
        .find_map(|(_, c)| match c {
            Primitive::Cylinder { radius, .. } => Some(*radius),
            _ => None,
        })
        .ok_or_else(|| {
            at.error(
                "robot.shaft_start",
                format!(
                    "link \"{}\" has no collision cylinder to be the shaft",
                    r.shaft_start
                ),
            )
        })?;
    let b = &file.trocar.body;
    let offset = finite3("trocar.body.offset_m", b.offset_m, at)?;
    at.positive(&[
        ("trocar.body.clearance_m", b.clearance_m),
        ("trocar.body.length_m", b.length_m),
        ("trocar.body.capsule_radius_m", b.capsule_radius_m),
        ("trocar.body.mass_kg", b.mass_kg),
        ("trocar.body.stiffness_n_m", b.stiffness_n_m),
        ("trocar.body.damping_n_s_m", b.damping_n_s_m),
        (
            "trocar.body.tilt_stiffness_n_m_rad",
            b.tilt_stiffness_n_m_rad,
        ),
        (
            "trocar.body.tilt_damping_n_m_s_rad",
            b.tilt_damping_n_m_s_rad,
        ),
    ])?;
    if !(3..=MAX_CAPSULES).contains(&b.capsules) {
        return Err(at.error(
            "trocar.body.capsules",
            format!(
                "{} capsules: a ring needs at least 3 and at most {MAX_CAPSULES}",
                b.capsules
            ),
        ));
    }
    let push_n = finite3("trocar.body.push_n", b.push_n, at)?;
    at.non_negative(&[
        ("trocar.body.push_start_s", b.push_start_s),
        ("trocar.body.push_duration_s", b.push_duration_s),
    ])?;
    Ok(PhysicsSetup {
        plant: PlantConfig {
            dt_s: period,
            gravity,
            solver_iterations: p.solver_iterations,
            gains,
        },
        encoder: EncoderConfig {
            noise_rad: e.noise_rad,
            quantum_rad: e.quantum_rad,
            delay: e.delay,
            seed: e.seed,
        },
        trocar: TrocarConfig {
            centre: registered + offset,
            axis: *shaft_axis,
            clearance_m: b.clearance_m,
            shaft_radius_m: shaft_radius,
            length_m: b.length_m,
            capsules: b.capsules,
            capsule_radius_m: b.capsule_radius_m,
            mass_kg: b.mass_kg,
            stiffness_n_m: b.stiffness_n_m,
            damping_n_s_m: b.damping_n_s_m,
            tilt_stiffness_n_m_rad: b.tilt_stiffness_n_m_rad,
            tilt_damping_n_m_s_rad: b.tilt_damping_n_m_s_rad,
        },
        shaft,
        push_n,
        push_start_s: b.push_start_s,
        push_duration_s: b.push_duration_s,
        position_tolerance_rad: p.position_tolerance_rad,
        velocity_tolerance: p.velocity_tolerance,
        model,
    })
}

/// The most control periods one run may have: its trace is kept in memory (about 1 kB a
/// period for the 9-joint robot on the physics plant), so 10 million periods (2.8 h at
/// 1 ms) is about 10 GB.
pub const MAX_PERIODS: usize = 10_000_000;
/// The look-ahead simulates this many periods per period at most.
pub const MAX_LOOK_AHEAD: usize = 1_000;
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
fn periods(duration_s: f64, period_s: f64, at: &Locator) -> Result<usize, SceneError> {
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

pub(super) fn finite3(key: &str, v: [f64; 3], at: &Locator) -> Result<Vector3<f64>, SceneError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(v))
    } else {
        Err(at.error(key, format!("{v:?} is not a finite vector")))
    }
}

/// URDF limits, then the scene's default acceleration, then per-joint overrides.
fn joint_limits(
    chain: &Chain,
    file: &SceneFile,
    at: &Locator,
) -> Result<Vec<JointLimits>, SceneError> {
    let default_acc = file
        .limits
        .acceleration_rad_s2
        .unwrap_or(DEFAULT_ACCELERATION);
    let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    for name in file.limits.joints.keys() {
        if !names.contains(&name.as_str()) {
            return Err(at.error(
                &format!("limits.joints.{name}"),
                format!(
                    "no joint \"{name}\" on the chain; joints: {}",
                    names.join(", ")
                ),
            ));
        }
    }
    let mut out = Vec::with_capacity(chain.dof());
    for j in chain.joints() {
        let mut l = JointLimits {
            position_min: j.lower,
            position_max: j.upper,
            velocity_max: j.velocity,
            acceleration_max: default_acc,
        };
        let key = format!("limits.joints.{}", j.name);
        if let Some(o) = file.limits.joints.get(&j.name) {
            if let Some([lo, hi]) = o.position {
                l.position_min = lo;
                l.position_max = hi;
            }
            if let Some(v) = o.velocity {
                l.velocity_max = v;
            }
            if let Some(a) = o.acceleration {
                l.acceleration_max = a;
            }
        }
        if !(l.velocity_max.is_finite() && l.velocity_max > 0.0) {
            return Err(at.error(
                &format!("{key}.velocity"),
                format!(
                    "{}: velocity limit {} must be positive (the URDF gives none?)",
                    j.name, l.velocity_max
                ),
            ));
        }
        l.validate()
            .map_err(|m| at.error(&key, format!("{}: {m}", j.name)))?;
        if !l.acceleration_max.is_finite() {
            return Err(at.error(&key, format!("{}: acceleration must be finite", j.name)));
        }
        out.push(l);
    }
    Ok(out)
}

fn input(
    file: &SceneFile,
    dir: &Path,
    shaft_axis: &Vector3<f64>,
    at: &Locator,
) -> Result<Input, SceneError> {
    let s = &file.input;
    let only_for = |key: &str, present: bool, kinds: &str| {
        if present {
            Err(at.error(
                &format!("input.{key}"),
                format!("only used by {kinds} inputs"),
            ))
        } else {
            Ok(())
        }
    };
    if s.kind == InputKind::Csv {
        for (key, present) in [
            ("radius_m", s.radius_m.is_some()),
            ("period_s", s.period_s.is_some()),
            ("pitch_m", s.pitch_m.is_some()),
            ("normal", s.normal.is_some()),
            ("start_s", s.start_s.is_some()),
            ("duration_s", s.duration_s.is_some()),
            ("ramp_s", s.ramp_s.is_some()),
            ("angular_rad_s", s.angular_rad_s.is_some()),
        ] {
            only_for(key, present, "path (circle, figure-eight, helix)")?;
        }
        let name = s
            .file
            .as_ref()
            .ok_or_else(|| at.error("input.file", "a csv input needs file = \"...\""))?;
        let csv = dir.join(name);
        let text =
            crate::text::read_text(&csv).map_err(|e| at.error("input.file", e.to_string()))?;
        return RecordedTwists::parse(&csv.display().to_string(), &text)
            .map(Input::Recorded)
            .map_err(|e| at.error("input.file", e.to_string()));
    }
    only_for("file", s.file.is_some(), "csv")?;
    if s.kind != InputKind::Helix {
        only_for("pitch_m", s.pitch_m.is_some(), "helix")?;
    }
    let need = |key: &str, v: Option<f64>| {
        let key = format!("input.{key}");
        let v = v.ok_or_else(|| at.error(&key, "missing"))?;
        at.positive(&[(&key, v)]).map(|()| v)
    };
    let radius_m = need("radius_m", s.radius_m)?;
    let lap_s = need("period_s", s.period_s)?;
    let start_s = s.start_s.unwrap_or(0.0);
    at.non_negative(&[("input.start_s", start_s)])?;
    let duration_s = match s.duration_s {
        Some(d) => need("duration_s", Some(d))?,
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
    let shape = match s.kind {
        InputKind::Circle => Shape::Circle,
        InputKind::FigureEight => Shape::FigureEight,
        InputKind::Helix => Shape::Helix {
            pitch_m: s.pitch_m.unwrap_or(0.0),
        },
        InputKind::Csv => unreachable!("handled above"),
    };
    if let Shape::Helix { pitch_m } = shape {
        if !pitch_m.is_finite() {
            return Err(at.error("input.pitch_m", "must be finite"));
        }
    }
    let angular_rad_s = match s.angular_rad_s {
        Some(v) => finite3("input.angular_rad_s", v, at)?,
        None => Vector3::zeros(),
    };
    Ok(Input::Path(PathMotion {
        shape,
        radius_m,
        lap_s,
        u,
        w,
        normal,
        timing: Timing {
            start_s,
            duration_s,
            ramp_s,
        },
        angular_rad_s,
    }))
}
