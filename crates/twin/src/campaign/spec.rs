//! The campaign spec file (TOML): a base scene, the variations each case draws, the
//! metrics recorded per case and the assertions over them. Checked at load like a scene:
//! every fault names the file, the line and the key.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::record::assertions::Metric;
use crate::scene::source::{KeyPath, SourceMap};
use crate::{Scene, SceneError};

/// Metrics recorded when the spec names none: the limits, the port and the path.
pub const DEFAULT_METRICS: [&str; 10] = [
    "violations.position",
    "violations.velocity",
    "violations.acceleration",
    "rcm.model_max_m",
    "rcm.after_settling_max_m",
    "rcm.lost_events",
    "insertion.min_m",
    "insertion.max_m",
    "tip.off_direction_periods",
    "scaling.min_scale.tip",
];

/// The most cases a campaign may ask for (each is a run).
pub const MAX_CASES: u64 = 10_000_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    name: Option<String>,
    /// The base scene, relative to the spec file.
    scene: String,
    cases: u64,
    #[serde(default)]
    seed: u64,
    /// Overrides applied to every case before its variations (`key=value`, as `--set`).
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    metrics: Option<Vec<String>>,
    #[serde(default)]
    vary: Vec<VarySection>,
    #[serde(default, rename = "assert")]
    assertions: Vec<AssertSection>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VarySection {
    key: Option<String>,
    uniform: Option<[f64; 2]>,
    log_uniform: Option<[f64; 2]>,
    integers: Option<[i64; 2]>,
    choice: Option<Vec<toml::Value>>,
    joint_limits: Option<JointLimitsSection>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointLimitsSection {
    /// How many joints get a user limit: an inclusive range.
    joints: [u32; 2],
    width_rad: [f64; 2],
    velocity_rad_s: Option<[f64; 2]>,
    acceleration_rad_s2: Option<[f64; 2]>,
    /// Where the start lies in the new range: "inside", "on-bound" or "mixed".
    #[serde(default = "inside")]
    start: String,
}

fn inside() -> String {
    "inside".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AssertSection {
    metric: String,
    stat: String,
    min: Option<f64>,
    max: Option<f64>,
}

/// One variation: what each case draws, in spec order.
#[derive(Clone, Debug, PartialEq)]
pub enum Variation {
    Uniform { key: String, lo: f64, hi: f64 },
    LogUniform { key: String, lo: f64, hi: f64 },
    Integers { key: String, lo: i64, hi: i64 },
    Choice { key: String, values: Vec<String> },
    JointLimits(JointLimitsDraw),
}

/// "Random joints get a user limit": `joints` of the chain's joints, drawn without
/// replacement, each a position range of a width in `width_rad` placed at the start pose.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimitsDraw {
    pub joints: (u32, u32),
    pub width_rad: (f64, f64),
    pub velocity_rad_s: Option<(f64, f64)>,
    pub acceleration_rad_s2: Option<(f64, f64)>,
    pub start: StartPlacement,
    /// The chain's joint names and start pose (from the base scene).
    pub names: Vec<String>,
    pub initial_q: Vec<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartPlacement {
    Inside,
    OnBound,
    Mixed,
}

/// A statistic of a metric over the cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stat {
    Min,
    Median,
    Mean,
    P95,
    P99,
    Max,
    /// Of the metric `passed`: the share of cases that passed.
    Fraction,
}

impl Stat {
    pub const NAMES: [&'static str; 7] = ["min", "median", "mean", "p95", "p99", "max", "fraction"];

    fn parse(s: &str) -> Option<Stat> {
        Some(match s {
            "min" => Stat::Min,
            "median" => Stat::Median,
            "mean" => Stat::Mean,
            "p95" => Stat::P95,
            "p99" => Stat::P99,
            "max" => Stat::Max,
            "fraction" => Stat::Fraction,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        Stat::NAMES[self as usize]
    }
}

/// A campaign-level assertion: `stat` of `metric` within [min, max].
#[derive(Clone, Debug, PartialEq)]
pub struct CampaignAssertion {
    pub metric: String,
    pub stat: Stat,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// A checked campaign spec.
#[derive(Clone, Debug)]
pub struct CampaignSpec {
    pub name: String,
    pub path: PathBuf,
    pub scene: PathBuf,
    pub cases: u64,
    pub seed: u64,
    pub set: Vec<String>,
    pub metrics: Vec<String>,
    pub vary: Vec<Variation>,
    pub assertions: Vec<CampaignAssertion>,
}

impl CampaignSpec {
    /// Reads and checks a spec; the base scene is loaded once with the fixed overrides
    /// (its faults are reported as a scene's).
    pub fn load(path: &Path) -> Result<CampaignSpec, SceneError> {
        let file_name = path.display().to_string();
        let text = crate::text::read_text(path)
            .map_err(|e| SceneError::new(&file_name, e.message).at_line(e.line))?;
        let map = SourceMap::new(&text);
        let raw: SpecFile =
            toml::from_str(&text).map_err(|e| SceneError::from_toml(&file_name, &map, &e))?;
        let at = |key: &str, message: String| {
            let line = KeyPath::parse(key).and_then(|p| map.line_of(&p));
            SceneError::new(&file_name, message).at_line(line).key(key)
        };
        if !(1..=MAX_CASES).contains(&raw.cases) {
            return Err(at(
                "cases",
                format!("{} cases: from 1 to {MAX_CASES}", raw.cases),
            ));
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let scene = dir.join(&raw.scene);
        let base = Scene::load(&scene, &raw.set)?;
        let metrics = raw
            .metrics
            .unwrap_or_else(|| DEFAULT_METRICS.iter().map(|m| m.to_string()).collect());
        for (i, m) in metrics.iter().enumerate() {
            if Metric::parse(m).is_none() {
                return Err(at(
                    &format!("metrics[{i}]"),
                    format!("unknown metric \"{m}\" (the metrics of `[[assert]]` in scenes)"),
                ));
            }
        }
        let mut vary = Vec::new();
        for (i, v) in raw.vary.into_iter().enumerate() {
            vary.push(variation(v, &base, &|key, m| {
                at(&format!("vary[{i}].{key}"), m)
            })?);
        }
        let mut assertions = Vec::new();
        for (i, a) in raw.assertions.into_iter().enumerate() {
            let here = |key: &str, m: String| at(&format!("assert[{i}].{key}"), m);
            let stat = Stat::parse(&a.stat).ok_or_else(|| {
                here(
                    "stat",
                    format!("\"{}\": one of {}", a.stat, Stat::NAMES.join(", ")),
                )
            })?;
            let recorded = metrics.contains(&a.metric);
            match (a.metric.as_str(), stat) {
                ("passed", Stat::Fraction) => {}
                ("passed", _) | (_, Stat::Fraction) => {
                    return Err(here(
                        "stat",
                        "`fraction` goes with the metric \"passed\", and only it".into(),
                    ))
                }
                (m, _) if !recorded => {
                    return Err(here(
                        "metric",
                        format!("\"{m}\" is not among the campaign's metrics"),
                    ))
                }
                _ => {}
            }
            let finite = |v: Option<f64>| v.is_none_or(f64::is_finite);
            if (a.min.is_none() && a.max.is_none()) || !finite(a.min) || !finite(a.max) {
                return Err(here("max", "give a finite min, max or both".into()));
            }
            if let (Some(lo), Some(hi)) = (a.min, a.max) {
                if lo > hi {
                    return Err(here("min", format!("min {lo} is above max {hi}")));
                }
            }
            assertions.push(CampaignAssertion {
                metric: a.metric,
                stat,
                min: a.min,
                max: a.max,
            });
        }
        Ok(CampaignSpec {
            name: raw.name.unwrap_or_else(|| {
                path.file_stem()
                    .map_or("campaign".into(), |s| s.to_string_lossy().into_owned())
            }),
            path: path.to_path_buf(),
            scene,
            cases: raw.cases,
            seed: raw.seed,
            set: raw.set,
            metrics,
            vary,
            assertions,
        })
    }
}

type Here<'a> = dyn Fn(&str, String) -> SceneError + 'a;

fn variation(v: VarySection, base: &Scene, at: &Here) -> Result<Variation, SceneError> {
    let given = [
        v.uniform.is_some(),
        v.log_uniform.is_some(),
        v.integers.is_some(),
        v.choice.is_some(),
        v.joint_limits.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err(at(
            "key",
            "give exactly one of uniform, log_uniform, integers, choice, joint_limits".into(),
        ));
    }
    if let Some(j) = v.joint_limits {
        if v.key.is_some() {
            return Err(at("key", "joint_limits sets its own keys".into()));
        }
        return joint_limits(j, base, at).map(Variation::JointLimits);
    }
    let key = v
        .key
        .ok_or_else(|| at("key", "missing key `key`: the scene key to vary".into()))?;
    if KeyPath::parse(&key).is_none() {
        return Err(at("key", format!("\"{key}\" is not a key path")));
    }
    let range = |name: &str, r: [f64; 2], positive: bool| {
        let ok = r.iter().all(|x| x.is_finite()) && r[0] <= r[1] && (!positive || r[0] > 0.0);
        if ok {
            Ok((r[0], r[1]))
        } else {
            let need = if positive {
                "0 < lo ≤ hi"
            } else {
                "lo ≤ hi"
            };
            Err(at(
                name,
                format!("[{}, {}]: finite, with {need}", r[0], r[1]),
            ))
        }
    };
    Ok(if let Some(r) = v.uniform {
        let (lo, hi) = range("uniform", r, false)?;
        Variation::Uniform { key, lo, hi }
    } else if let Some(r) = v.log_uniform {
        let (lo, hi) = range("log_uniform", r, true)?;
        Variation::LogUniform { key, lo, hi }
    } else if let Some([lo, hi]) = v.integers {
        if lo > hi {
            return Err(at("integers", format!("[{lo}, {hi}]: lo ≤ hi")));
        }
        Variation::Integers { key, lo, hi }
    } else {
        let values = v.choice.unwrap_or_default();
        if values.is_empty() {
            return Err(at("choice", "at least one value".into()));
        }
        Variation::Choice {
            key,
            values: values.iter().map(inline_toml).collect(),
        }
    })
}

fn joint_limits(
    j: JointLimitsSection,
    base: &Scene,
    at: &Here,
) -> Result<JointLimitsDraw, SceneError> {
    let names: Vec<String> = base.chain.joints().iter().map(|j| j.name.clone()).collect();
    let [lo, hi] = j.joints;
    if lo > hi || hi as usize > names.len() {
        return Err(at(
            "joint_limits.joints",
            format!(
                "[{lo}, {hi}]: lo ≤ hi ≤ {} (the chain's joints)",
                names.len()
            ),
        ));
    }
    let positive = |key: &str, r: Option<[f64; 2]>| match r {
        None => Ok(None),
        Some(r) if r.iter().all(|x| x.is_finite()) && 0.0 < r[0] && r[0] <= r[1] => {
            Ok(Some((r[0], r[1])))
        }
        Some(r) => Err(at(
            &format!("joint_limits.{key}"),
            format!("[{}, {}]: finite, with 0 < lo ≤ hi", r[0], r[1]),
        )),
    };
    let width = positive("width_rad", Some(j.width_rad))?.unwrap_or_default();
    let start = match j.start.as_str() {
        "inside" => StartPlacement::Inside,
        "on-bound" => StartPlacement::OnBound,
        "mixed" => StartPlacement::Mixed,
        other => {
            return Err(at(
                "joint_limits.start",
                format!("\"{other}\": one of inside, on-bound, mixed"),
            ))
        }
    };
    Ok(JointLimitsDraw {
        joints: (lo, hi),
        width_rad: width,
        velocity_rad_s: positive("velocity_rad_s", j.velocity_rad_s)?,
        acceleration_rad_s2: positive("acceleration_rad_s2", j.acceleration_rad_s2)?,
        start,
        names,
        initial_q: base.initial_q.clone(),
    })
}

/// A TOML value written inline, as `--set` reads it.
pub fn inline_toml(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("{s:?}"),
        toml::Value::Float(f) => format_float(*f),
        toml::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(inline_toml).collect();
            format!("[{}]", items.join(", "))
        }
        toml::Value::Table(t) => {
            let items: Vec<String> = t
                .iter()
                .map(|(k, v)| format!("{k} = {}", inline_toml(v)))
                .collect();
            format!("{{ {} }}", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The shortest text that reads back as `f` (TOML accepts Rust's shortest form).
pub fn format_float(f: f64) -> String {
    let s = format!("{f:?}");
    if s.contains(['.', 'e', 'i', 'N']) {
        s
    } else {
        format!("{s}.0")
    }
}
