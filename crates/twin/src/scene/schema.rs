//! The scene file as written: TOML tables and keys, SI units in the key names. Unknown keys
//! are errors. Resolution against the URDF (frames, limits, start state) is in `resolve`.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

pub use super::policy_keys::{ArmModelKey, ContactModelKey};

#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Short name; defaults to the file stem. Names the output directory.
    pub name: Option<String>,
    pub description: Option<String>,
    /// Simulated time (s).
    #[schemars(range(min = 0.0))]
    pub duration_s: f64,
    /// `"physics"` (the Rapier twin) or `"ideal"` (the measured joint state is the command).
    #[serde(default)]
    pub plant: PlantKind,
    /// Physics plant settings (used with `plant = "physics"`).
    #[serde(default)]
    pub physics: PhysicsSection,
    #[serde(default)]
    pub encoder: EncoderSection,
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
    #[serde(default)]
    pub video: VideoSection,
    /// Live tele-operation (`pivot teleop`); unused by `pivot run`.
    #[serde(default)]
    pub teleop: TeleopSection,
    pub sweep: Option<SweepSection>,
}

/// `[teleop]`: the live input's watchdog and datagram checks.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TeleopSection {
    /// No valid datagram for this long (ms): the tip command goes to zero.
    #[schemars(range(min = 0.0))]
    pub timeout_ms: f64,
    /// Commanded tip speeds above this (m/s) are clamped.
    pub max_speed_m_s: f64,
    /// Sender addresses accepted (IPv4 or IPv6).
    pub allow_from: Vec<String>,
    /// Larger datagrams are dropped (bytes).
    pub max_datagram_bytes: usize,
}

impl Default for TeleopSection {
    fn default() -> Self {
        Self {
            timeout_ms: 20.0,
            max_speed_m_s: 0.5,
            allow_from: vec!["127.0.0.1".into(), "::1".into()],
            max_datagram_bytes: 1024,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    #[default]
    Ideal,
    Physics,
}

#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsSection {
    /// The arm's dynamics: `"joint-space"` (pivot's, links kinematic in Rapier) or
    /// `"multibody"` (Rapier's).
    pub arm: ArmModelKey,
    /// Who solves the joint-space arm's contacts with the cannula: `"rapier"` (its step)
    /// or `"pivot"` (pivot's own, no Rapier step; joint-space arm only).
    pub contact: ContactModelKey,
    #[schemars(range(min = 1, max = crate::scene::MAX_SOLVER_ITERATIONS))]
    pub solver_iterations: usize,
    /// Base frame (m/s²).
    pub gravity_m_s2: [f64; 3],
    /// Motor gains for every joint: N m/rad and N m s/rad.
    pub stiffness: f64,
    pub damping: f64,
    /// Per-joint overrides (stiffness, damping, max_force; default max_force: URDF effort).
    pub joints: BTreeMap<String, MotorOverride>,
    /// Plant joint values count as beyond a limit when past it by more than these: position
    /// (rad) and velocity (fraction of the limit).
    pub position_tolerance_rad: f64,
    pub velocity_tolerance: f64,
}

impl Default for PhysicsSection {
    fn default() -> Self {
        Self {
            arm: ArmModelKey::Multibody,
            contact: ContactModelKey::Rapier,
            solver_iterations: 1,
            gravity_m_s2: [0.0, 0.0, -9.81],
            stiffness: 2e4,
            damping: 2e2,
            joints: BTreeMap::new(),
            position_tolerance_rad: 2e-3,
            velocity_tolerance: 0.05,
        }
    }
}

#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MotorOverride {
    pub stiffness: Option<f64>,
    pub damping: Option<f64>,
    pub max_force: Option<f64>,
}

/// Joint readings as the controller gets them from the physics plant.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct EncoderSection {
    /// Position noise standard deviation (rad) and resolution (rad; 0 = exact).
    pub noise_rad: f64,
    pub quantum_rad: f64,
    /// Readings one period old.
    pub delay: bool,
    pub seed: u64,
}

#[derive(Clone, Debug, Deserialize, JsonSchema)]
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
    /// Folders searched for the URDF's `package://` mesh files, relative to the scene
    /// file (after these: the URDF's folder and its parents).
    #[serde(default)]
    pub package_paths: Vec<String>,
}

/// The registered trocar point, as the controller knows it, and (physics plant) the
/// cannula in the body wall.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrocarSection {
    /// Base-frame position (m).
    pub position_m: Option<[f64; 3]>,
    /// Or: on the shaft at the start, this far from the shaft end towards its start (m).
    pub insertion_depth_m: Option<f64>,
    /// The insertion depth is kept within [min, max] (m); default: 20 mm from each end
    /// of the shaft (widened to include the start).
    pub insertion_range_m: Option<[f64; 2]>,
    /// Deceleration (m/s²) of the insertion motion when it stops at a bound of the range.
    pub insertion_deceleration_m_s2: Option<f64>,
    #[serde(default)]
    pub body: TrocarBodySection,
}

#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TrocarBodySection {
    /// Where the cannula really is relative to the registered point (m): a registration
    /// error the controller does not know about.
    pub offset_m: [f64; 3],
    /// Gap between the shaft and the cannula rings (m).
    pub clearance_m: f64,
    /// Distance between the two rings (m), capsules per ring, their radius (m).
    pub length_m: f64,
    #[schemars(range(min = 3, max = crate::scene::MAX_CAPSULES))]
    pub capsules: usize,
    pub capsule_radius_m: f64,
    pub mass_kg: f64,
    /// Body wall: lateral stiffness (N/m) and damping (N s/m); tilt stiffness (N m/rad)
    /// and damping (N m s/rad).
    pub stiffness_n_m: f64,
    pub damping_n_s_m: f64,
    pub tilt_stiffness_n_m_rad: f64,
    pub tilt_damping_n_m_s_rad: f64,
    /// An external push on the body wall (N, base frame) from `push_start_s` for
    /// `push_duration_s`.
    pub push_n: [f64; 3],
    pub push_start_s: f64,
    pub push_duration_s: f64,
}

impl Default for TrocarBodySection {
    fn default() -> Self {
        Self {
            offset_m: [0.0; 3],
            clearance_m: 5e-4,
            length_m: 0.04,
            capsules: 12,
            capsule_radius_m: 2e-3,
            mass_kg: 0.05,
            stiffness_n_m: 500.0,
            damping_n_s_m: 5.0,
            tilt_stiffness_n_m_rad: 0.05,
            tilt_damping_n_m_s_rad: 1e-3,
            push_n: [0.0; 3],
            push_start_s: 0.0,
            push_duration_s: 0.0,
        }
    }
}

#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Acceleration limit for joints without their own (rad/s²); URDFs carry none.
    pub acceleration_rad_s2: Option<f64>,
    /// Per-joint overrides of the URDF limits, keyed by joint name.
    #[serde(default)]
    pub joints: BTreeMap<String, JointOverride>,
}

#[derive(Clone, Debug, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointOverride {
    /// [min, max] (rad or m).
    pub position: Option<[f64; 2]>,
    /// Speed limit (rad/s or m/s).
    pub velocity: Option<f64>,
    /// Acceleration limit (rad/s² or m/s²).
    pub acceleration: Option<f64>,
}

/// `[controller]`: the controller's settings under the library's own names (every field
/// of [`pivot_control::ControllerConfig`] that a scene sets, with its defaults), and the
/// scene's watch of the RCM beside them. Read in `scene/controller_keys.rs`.
#[derive(Clone, Debug, Default)]
pub struct ControllerSection {
    pub config: pivot_control::ControllerConfig,
    pub watch: WatchKeys,
}

/// The `[controller]` keys that are the run's, not the controller's.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WatchKeys {
    /// The RCM counts as lost above this model error (m), after `rcm_settling_s` (s).
    pub rcm_alarm_m: f64,
    pub rcm_settling_s: f64,
    /// `"stop"` (bring the robot to rest, end the run) or `"warn"` when the RCM is lost.
    pub on_rcm_lost: crate::run::rcm_watch::OnRcmLost,
    /// Run a scene whose tasks need more joints than the chain has (refused otherwise).
    pub allow_task_conflict: bool,
}

impl Default for WatchKeys {
    fn default() -> Self {
        let watch = crate::run::rcm_watch::RcmWatch::default();
        Self {
            rcm_alarm_m: watch.alarm_m,
            rcm_settling_s: watch.settling_s,
            on_rcm_lost: crate::run::rcm_watch::OnRcmLost::default(),
            allow_task_conflict: false,
        }
    }
}

impl WatchKeys {
    /// Their names, as the section is split by.
    pub const KEYS: [&'static str; 4] = [
        "rcm_alarm_m",
        "rcm_settling_s",
        "on_rcm_lost",
        "allow_task_conflict",
    ];
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    Circle,
    FigureEight,
    Helix,
    Csv,
}

/// The surgeon's motion: an analytic tip path whose time derivative is the commanded
/// twist, or a CSV file of timestamped twists.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InputSection {
    pub kind: InputKind,
    /// Path size (m): circle and helix radius, figure-eight half-width.
    pub radius_m: Option<f64>,
    /// Time of one lap at full speed (s).
    pub lap_s: Option<f64>,
    /// The old name of `lap_s` (same meaning), still accepted: see scenes/README.md,
    /// "Renamed keys".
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
    /// CSV playback: start this far into the recording (s), play it `speed` times as
    /// fast, its path `scale` times as large, turned by `turn_deg` about the port axis.
    pub offset_s: Option<f64>,
    pub speed: Option<f64>,
    pub scale: Option<f64>,
    pub turn_deg: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AssertionSection {
    /// A summary metric, e.g. `rcm.model_max_m` or `scaling.min_scale.tip`.
    pub metric: String,
    pub max: Option<f64>,
    pub min: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct OutputsSection {
    /// Output directory, relative to the working directory; default `out/<name>`.
    pub dir: Option<String>,
    pub log: bool,
    pub plots: bool,
    /// timing.csv: each period's controller step wall time (differs between runs).
    pub timing: bool,
    /// run.mcap: the run as an MCAP recording of ROS 2 messages (as `--mcap` writes).
    pub mcap: bool,
    /// replay.html: the run as one self-contained page for a browser (3D view, timeline,
    /// plots); needs a build with the `render` feature.
    pub replay: bool,
    /// The angle (deg) beyond which a moving tip period counts as off direction in
    /// summary.json's `tip.off_direction_periods`.
    pub off_direction_deg: f64,
}

impl Default for OutputsSection {
    fn default() -> Self {
        Self {
            dir: None,
            log: true,
            plots: true,
            timing: false,
            mcap: false,
            replay: true,
            off_direction_deg: crate::record::path_summary::DEFAULT_OFF_DIRECTION_DEG,
        }
    }
}

/// How `pivot run --video` renders the run (flags override `fps` and `size`).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct VideoSection {
    /// Frames per second of simulated time.
    #[schemars(range(min = 0.0))]
    pub fps: f64,
    /// Width and height in pixels (even: H.264 stores colour at half resolution).
    pub size: [u32; 2],
    /// Multisample anti-aliasing: 1 (off) or 4 samples per pixel.
    pub msaa: u32,
    /// Target bit rate of the H.264 stream (bit/s).
    pub bitrate_bps: u32,
    /// A status line in each frame: time, task scales, RCM error, saturation, e-stop.
    pub hud: bool,
    /// The robot's geometry drawn: its URDF visuals, or the collision shapes the physics
    /// plant collides.
    pub robot: DrawnGeometry,
    /// What a visual whose mesh file cannot be read does to the video.
    pub missing_mesh: MissingMesh,
    /// How far a drawn mesh may depart from its file's surface (m): meshes are simplified
    /// to that tolerance for drawing (0 draws them as they are). The physics never sees it.
    /// Default: half a pixel's footprint at the camera's target, within 0.1–2 mm.
    pub mesh_tolerance_m: Option<f64>,
    pub camera: CameraSection,
}

impl Default for VideoSection {
    fn default() -> Self {
        Self {
            fps: 30.0,
            size: [1280, 720],
            msaa: 4,
            bitrate_bps: 6_000_000,
            hud: true,
            robot: DrawnGeometry::default(),
            missing_mesh: MissingMesh::default(),
            mesh_tolerance_m: None,
            camera: CameraSection::default(),
        }
    }
}

/// Which of a link's URDF geometry a picture shows.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum DrawnGeometry {
    #[default]
    Visual,
    Collision,
}

/// A visual mesh file that is missing or unreadable.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum MissingMesh {
    /// The video is refused, naming the URDF line.
    #[default]
    Error,
    /// A warning, and the link's collision shapes drawn in its place.
    Collision,
}

/// What a camera without `eye_m` and `target_m` frames.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum CameraView {
    /// The whole robot and the trocar.
    #[default]
    Robot,
    /// A close-up of the port: the cannula, the RCM point and the tip's workspace.
    Port,
}

/// A pinhole camera; without `eye_m` and `target_m` it frames what `view` says.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSection {
    pub view: CameraView,
    /// Camera position and the point it looks at (base frame, m).
    pub eye_m: Option<[f64; 3]>,
    pub target_m: Option<[f64; 3]>,
    /// Which way is up in the picture (base frame).
    pub up: [f64; 3],
    /// Vertical field of view (degrees).
    #[schemars(range(min = 1.0, max = 170.0))]
    pub fov_deg: f64,
}

impl Default for CameraSection {
    fn default() -> Self {
        Self {
            view: CameraView::Robot,
            eye_m: None,
            target_m: None,
            up: [0.0, 0.0, 1.0],
            fov_deg: 40.0,
        }
    }
}

/// Runs the scene once per value of one key (e.g. the paper's Fig. 13 gain comparison).
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    pub key: String,
    pub values: Vec<f64>,
}
