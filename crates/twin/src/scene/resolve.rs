//! From a scene file on disk (plus `--set` overrides) to a runnable [`Scene`]: the URDF
//! chain, the limits in force, the start state, the trocar point, the controller settings
//! and the input motion, each fault located at its file, line and key.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use pivot_control::ControllerConfig;
use pivot_kinematics::{Chain, RobotDescription};
use pivot_sns::JointLimits;
use serde::Deserialize;

use super::checks::{
    periods, readable, within_length, wrong_length_array, MAX_JOINTS, MAX_NAME_BYTES,
};
use super::controller::controller_config;
use super::limits::joint_limits;
use super::locate::{finite3, Locator};
use super::motion::input;
use super::physics::physics_setup;
use super::schema::{PlantKind, RobotSection, SceneFile};
use super::source::{KeyPath, Seg, SourceMap};
use super::video::{video_settings, VideoSettings};
use super::SceneError;
use crate::record::assertions::Assertion;
use crate::run::input::Input;
use crate::run::physics_plant::PhysicsSetup;

/// A scene ready to run.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    /// The scene file, as given.
    pub path: PathBuf,
    /// The file's content after overrides.
    pub file: SceneFile,
    /// The robot as its URDF describes it (read once): the physics and the renderer are
    /// built from it.
    pub robot: RobotDescription,
    /// The description's kinematic chain (`robot.chain`), for the controller.
    pub chain: Chain,
    /// Limits in force, chain order.
    pub limits: Vec<JointLimits>,
    pub initial_q: Vec<f64>,
    /// The registered trocar point (base frame, m).
    pub trocar: Point3<f64>,
    /// The controller's settings, its level and its period T (s) among them: the run's
    /// one clock, t = k·T, read by the plant, the trace and the summary.
    pub controller: ControllerConfig,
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
    /// Where the URDF's `package://` files are looked for first (`robot.package_paths`).
    pub package_paths: Vec<PathBuf>,
    /// The port axis: the shaft's direction at the start (unit, base frame).
    pub port_axis: Vector3<f64>,
    pub video: VideoSettings,
    /// When the RCM counts as lost, and what the run does then.
    pub rcm_watch: crate::run::rcm_watch::RcmWatch,
    /// The live input's settings (`pivot teleop`).
    pub teleop: crate::teleop::TeleopConfig,
    /// What the load adjusted on its own (a default changed to fit a value the scene
    /// set), for the run's notes.
    pub notes: Vec<String>,
}

/// The cannula as drawn and recorded: where it rests (base frame, z along the port axis),
/// its outer radius and its length (m). The physics plant's trocar where there is one,
/// else a typical 8 mm port at the registered point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CannulaShape {
    pub rest: nalgebra::Isometry3<f64>,
    pub radius_m: f64,
    pub length_m: f64,
}

impl Scene {
    /// The cannula at rest (see [`CannulaShape`]).
    pub fn cannula(&self) -> CannulaShape {
        let rotation = pivot_kinematics::z_onto(&self.port_axis);
        let at = |p: Point3<f64>| nalgebra::Isometry3::from_parts(p.coords.into(), rotation);
        match &self.physics {
            Some(p) => {
                let t = &p.trocar;
                CannulaShape {
                    rest: at(t.centre),
                    radius_m: t.shaft_radius_m + t.clearance_m + 2.0 * t.capsule_radius_m,
                    length_m: t.length_m,
                }
            }
            None => CannulaShape {
                rest: at(self.trocar),
                radius_m: 0.0085,
                length_m: 0.04,
            },
        }
    }

    /// The control period T (s).
    pub fn period_s(&self) -> f64 {
        self.controller.period_s
    }

    /// The chain's joint names, in chain order.
    pub fn joint_names(&self) -> Vec<String> {
        self.chain.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Loads and checks a scene. `overrides` are `key.path=value` strings; the value is read
    /// as a TOML value, or as a string when it is not one.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let file_name = path.display().to_string();
        let text = crate::text::read_text(path)
            .map_err(|e| SceneError::new(&file_name, e.message).at_line(e.line))?;
        Self::from_text(&text, path, overrides)
    }

    /// Reads and checks a scene from its text, as [`Scene::load`] does with a file's:
    /// `path` names it in errors and places its relative paths (the URDF, a recorded
    /// input), though nothing is read from it.
    pub fn from_text(text: &str, path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let file_name = path.display().to_string();
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let map = SourceMap::new(text);
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| SceneError::from_toml(&file_name, &map, &e))?;
        let mut overridden = Vec::new();
        for arg in overrides {
            let key = apply_override(&mut table, arg)
                .map_err(|m| SceneError::new(&file_name, m).key(format!("--set {arg}")))?;
            drop_file_alternative(&mut table, &key, &overridden);
            overridden.push((key, arg.clone()));
        }
        let file = match SceneFile::deserialize(table.clone()) {
            Ok(f) => f,
            Err(e) => {
                // Report with the file's own spans when the file alone is at fault.
                if let Err(e) = toml::from_str::<SceneFile>(text) {
                    let err = SceneError::from_toml(&file_name, &map, &e);
                    return Err(in_controller(err, &table, &map));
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
        let locate = Locator::new(&file_name, &map, &overridden);
        resolve(path, file, &locate)
    }
}

/// A refusal of the `[controller]` section as a whole, placed at the key that causes it.
fn in_controller(err: SceneError, table: &toml::Table, map: &SourceMap) -> SceneError {
    let section = match table.get("controller") {
        Some(toml::Value::Table(t)) if err.key.as_deref() == Some("controller") => t,
        _ => return err,
    };
    match super::controller::culprit(section) {
        Some(key) => {
            let key = format!("controller.{key}");
            let line = map.line_of(&KeyPath::parse(&key).unwrap_or_default());
            err.at_line(line).at_column(None).key(key)
        }
        None => err,
    }
}

/// Keys of which a scene gives exactly one, by section: an override of one replaces the
/// file's other, so that `--set trocar.position_m=[..]` works on a scene that registers
/// its port by depth. Two overrides of a pair are still refused at resolution.
const ALTERNATIVES: &[(&str, [&str; 2])] = &[("trocar", ["position_m", "insertion_depth_m"])];

fn drop_file_alternative(table: &mut toml::Table, key: &KeyPath, earlier: &[(KeyPath, String)]) {
    let [Seg::Key(section), Seg::Key(name)] = key.0.as_slice() else {
        return;
    };
    for (s, pair) in ALTERNATIVES {
        let Some(i) = pair.iter().position(|k| k == name) else {
            continue;
        };
        let other = pair[1 - i];
        let other_path = KeyPath(vec![Seg::Key(section.clone()), Seg::Key(other.into())]);
        if s == section && !earlier.iter().any(|(k, _)| *k == other_path) {
            if let Some(toml::Value::Table(t)) = table.get_mut(section.as_str()) {
                t.remove(other);
            }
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
    at.positive(&[("duration_s", file.duration_s)])?;
    let period = c.config.period_s;
    pivot_control::check_period(period).map_err(|e| super::controller::located(&e, at))?;
    let steps = periods(file.duration_s, period, at)?;
    let urdf = dir.join(&file.robot.urdf);
    let r = &file.robot;
    // The URDF's one reading: the chain, and the links' inertia, collisions and visuals
    // for the physics and the renderer.
    let robot = RobotDescription::from_urdf_file(&urdf, &r.base, &r.tip)
        .map_err(|e| at.error("robot.urdf", e.to_string()))?;
    let chain = robot.chain.clone();
    shaft_links_on(&chain, r, at)?;
    let limits = joint_limits(&chain, &file, at)?;
    super::checks::task_rows(c, chain.dof(), at)?;
    start_within_limits(&chain, r, &limits, at)?;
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
    let trocar = trocar_point(&file, (ps, pe), at)?;
    let lambda = ((trocar.coords - ps).dot(&shaft) / shaft.norm_squared()).clamp(0.0, 1.0);
    let start_depth = (1.0 - lambda) * shaft.norm();
    let start_error = (trocar.coords - (ps + shaft * lambda)).norm();
    let insertion = super::safety::insertion_range(&file, shaft.norm(), start_depth, at)?;
    let rcm_watch = super::safety::rcm_watch(&file, start_error, at)?;
    let teleop = super::safety::teleop(&file, at)?;
    let input = input(&file, dir, &axis, at)?;
    let physics = match file.plant {
        PlantKind::Ideal => None,
        PlantKind::Physics => Some(physics_setup(&file, &robot, period, &trocar, &axis, at)?),
    };
    let assertions = super::asserts::assertions(&file, at)?;
    check_sweep(&file, at)?;
    let name = scene_name(&file, path, at)?;
    let out_dir = out_dir(&file, &name, at)?;
    let mut framed: Vec<Point3<f64>> = chain
        .link_names()
        .iter()
        .filter_map(|l| chain.link(l))
        .map(|l| Point3::from(data.link_pose(l).translation.vector))
        .collect();
    framed.push(trocar);
    let video = video_settings(&file.video, period, &framed, &trocar, at)?;
    let mut notes = Vec::new();
    let controller = controller_config(c, r, insertion, at, &mut notes)?;
    Ok(Scene {
        notes,
        name,
        path: path.to_path_buf(),
        initial_q: r.initial_q.clone(),
        chain,
        robot,
        limits,
        trocar,
        controller,
        input,
        assertions,
        steps,
        out_dir,
        physics,
        urdf,
        package_paths: r.package_paths.iter().map(|p| dir.join(p)).collect(),
        port_axis: axis,
        video,
        rcm_watch,
        teleop,
        file,
    })
}

/// The shaft's two links are on the chain.
fn shaft_links_on(chain: &Chain, r: &RobotSection, at: &Locator) -> Result<(), SceneError> {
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
    Ok(())
}

/// The chain is one pivot supports, and the start is one value per joint, each finite and
/// within its position limits.
fn start_within_limits(
    chain: &Chain,
    r: &RobotSection,
    limits: &[JointLimits],
    at: &Locator,
) -> Result<(), SceneError> {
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
    for (i, (&q, l)) in r.initial_q.iter().zip(limits).enumerate() {
        let name = &chain.joints()[i].name;
        let key = format!("robot.initial_q[{i}]");
        if !q.is_finite() {
            return Err(at.error(&key, format!("{q} is not finite")));
        }
        if q < l.position_min || q > l.position_max {
            return Err(at.error(
                &key,
                format!(
                    "{name} starts at {}, outside its position limits [{}, {}]",
                    readable(q),
                    readable(l.position_min),
                    readable(l.position_max)
                ),
            ));
        }
    }
    Ok(())
}

/// The registered trocar point (base frame, m): given, or on the shaft from its start
/// `ps` to its end `pe` at the start pose, the given depth from its end.
fn trocar_point(
    file: &SceneFile,
    (ps, pe): (Vector3<f64>, Vector3<f64>),
    at: &Locator,
) -> Result<Point3<f64>, SceneError> {
    let shaft = pe - ps;
    match (file.trocar.position_m, file.trocar.insertion_depth_m) {
        (Some(p), None) => finite3("trocar.position_m", p, at).map(Point3::from),
        (None, Some(d)) => {
            // The shaft's length is computed through the chain's poses: a depth written as
            // the length (0.3 on a 0.3 m rod) may exceed it by rounding.
            let length = shaft.norm();
            if !(d.is_finite() && within_length(d, length)) {
                return Err(at.error(
                    "trocar.insertion_depth_m",
                    format!(
                        "{d} must lie within the shaft (0 to {} m)",
                        readable(length)
                    ),
                ));
            }
            Ok(Point3::from(pe - shaft.normalize() * d.clamp(0.0, length)))
        }
        _ => Err(at.error(
            "trocar",
            "give exactly one of position_m or insertion_depth_m",
        )),
    }
}

/// A sweep names a key path and at least one finite value.
fn check_sweep(file: &SceneFile, at: &Locator) -> Result<(), SceneError> {
    let Some(sweep) = &file.sweep else {
        return Ok(());
    };
    if KeyPath::parse(&sweep.key).is_none() || sweep.values.is_empty() {
        return Err(at.error("sweep", "needs a key path and at least one value"));
    }
    if let Some(i) = sweep.values.iter().position(|v| !v.is_finite()) {
        return Err(at.error(
            &format!("sweep.values[{i}]"),
            format!("{} is not a finite number", sweep.values[i]),
        ));
    }
    Ok(())
}

/// Where outputs go unless the caller says otherwise (default `out/<name>`), after the
/// outputs' own setting is checked.
fn out_dir(file: &SceneFile, name: &str, at: &Locator) -> Result<PathBuf, SceneError> {
    let deg = file.outputs.off_direction_deg;
    if !(deg > 0.0 && deg < 180.0) {
        return Err(at.error(
            "outputs.off_direction_deg",
            format!("{deg} must be an angle between 0 and 180 degrees"),
        ));
    }
    Ok(file
        .outputs
        .dir
        .as_ref()
        .map_or_else(|| Path::new("out").join(name), PathBuf::from))
}

/// The scene's name (default: the file stem), which names a directory.
fn scene_name(file: &SceneFile, path: &Path, at: &Locator) -> Result<String, SceneError> {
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
    Ok(name)
}
