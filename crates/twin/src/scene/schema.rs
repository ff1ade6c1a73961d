//! The scene file as written: TOML tables and keys, SI units in the key names. Unknown keys
//! are errors. Resolution against the URDF (frames, limits, start state) is in `resolve`.

use std::collections::BTreeMap;

use serde::Deserialize;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Short name; defaults to the file stem. Names the output directory.
    pub name: Option<String>,
    pub description: Option<String>,
    /// Simulated time (s).
    pub duration_s: f64,
    /// `"ideal"`: the measured joint state is the command.
    #[serde(default)]
    pub plant: PlantKind,
    pub robot: RobotSection,
    pub trocar: TrocarSection,
    #[serde(default)]
    pub limits: LimitsSection,
    #[serde(default)]
    pub controller: ControllerSection,
    pub input: InputSection,
    #[serde(default, rename = "assert")]
    pub assertions: Vec<AssertionSection>,
    #[serde(default)]
    pub outputs: OutputsSection,
    pub sweep: Option<SweepSection>,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    #[default]
    Ideal,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// URDF path, relative to the scene file.
    pub urdf: String,
    pub base: String,
    pub shaft_start: String,
    pub shaft_end: String,
    pub tip: String,
    /// Start configuration (rad or m), chain order.
    pub initial_q: Vec<f64>,
}

/// The registered trocar point, as the controller knows it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrocarSection {
    /// Base-frame position (m).
    pub position_m: Option<[f64; 3]>,
    /// Or: on the shaft at the start, this far from the shaft end towards its start (m).
    pub insertion_depth_m: Option<f64>,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Acceleration limit for joints without their own (rad/s²); URDFs carry none.
    pub acceleration_rad_s2: Option<f64>,
    /// Per-joint overrides of the URDF limits, keyed by joint name.
    #[serde(default)]
    pub joints: BTreeMap<String, JointOverride>,
}

#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointOverride {
    /// [min, max] (rad or m).
    pub position: Option<[f64; 2]>,
    /// Speed limit (rad/s or m/s).
    pub velocity: Option<f64>,
    /// Acceleration limit (rad/s² or m/s²).
    pub acceleration: Option<f64>,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Level {
    #[default]
    Velocity,
    Acceleration,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    pub level: Level,
    /// Control period T (s).
    pub period_s: f64,
    /// RCM task gains, paper eq. (2): K_p (1/s), K_v (1).
    pub rcm_kp: f64,
    pub rcm_kv: f64,
    /// K'_p, paper eq. (4).
    pub tip_gain: f64,
    /// Track only the linear part of the input twist (3 task rows).
    pub translation_only: bool,
    /// Braking terms in the velocity box (SNS.md §1).
    pub braking: bool,
    /// Keep commanded accelerations within limits at velocity level.
    pub acceleration_window: bool,
    /// Damped least squares: singular-value threshold ε and largest damping λ.
    pub damping_threshold: f64,
    pub damping_max: f64,
    /// Exact (LP-certified) primary-task scale.
    pub exact_scale: bool,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            level: Level::Velocity,
            period_s: 1e-3,
            rcm_kp: 10.0,
            rcm_kv: 0.0,
            tip_gain: 1.0,
            translation_only: false,
            braking: true,
            acceleration_window: true,
            damping_threshold: 1e-3,
            damping_max: 1e-2,
            exact_scale: true,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    Circle,
    FigureEight,
    Helix,
    Csv,
}

/// The surgeon's motion: an analytic tip path whose time derivative is the commanded
/// twist, or a CSV file of timestamped twists.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputSection {
    pub kind: InputKind,
    /// Path size (m): circle and helix radius, figure-eight half-width.
    pub radius_m: Option<f64>,
    /// Time of one lap at full speed (s).
    pub period_s: Option<f64>,
    /// Helix: advance along the normal per lap (m).
    pub pitch_m: Option<f64>,
    /// Plane normal (base frame); default: the shaft axis at the start, so the tip moves
    /// laterally and the instrument pivots about the port.
    pub normal: Option<[f64; 3]>,
    /// Motion starts after this delay (s) and lasts `duration_s` (default: to the end).
    pub start_s: Option<f64>,
    pub duration_s: Option<f64>,
    /// Smooth speed-up and slow-down at each end of the motion (s).
    pub ramp_s: Option<f64>,
    /// Constant tip angular velocity (rad/s, base frame) while moving.
    pub angular_rad_s: Option<[f64; 3]>,
    /// CSV of twists: header `t_s,vx,vy,vz,wx,wy,wz`; path relative to the scene file.
    pub file: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssertionSection {
    /// A summary metric, e.g. `rcm.model_max_m` or `scaling.min_scale.tip`.
    pub metric: String,
    pub max: Option<f64>,
    pub min: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputsSection {
    /// Output directory, relative to the working directory; default `out/<name>`.
    pub dir: Option<String>,
    pub log: bool,
    pub plots: bool,
}

impl Default for OutputsSection {
    fn default() -> Self {
        Self {
            dir: None,
            log: true,
            plots: true,
        }
    }
}

/// Runs the scene once per value of one key (e.g. the paper's Fig. 13 gain comparison).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    pub key: String,
    pub values: Vec<f64>,
}
