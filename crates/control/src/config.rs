//! The controller's settings: one flat set for both levels (SI units, the unit in each
//! name or doc), read as they are written in a scene's `[controller]` section. Settings of
//! the other level are kept and ignored, as Ruckig's input keeps limits its control
//! interface does not use.

use pivot_sns::{AccelerationBoxKind, SolverConfig};
use pivot_tasks::RcmAccelerationGains;

use crate::{EstopKind, InsertionRange, Level, TipInfeasible, VelocityFeedback};

/// The acceleration level's K_a (1/s) when none is set, before the period caps it.
pub const DEFAULT_TIP_ACCEL_GAIN_PER_S: f64 = 100.0;
/// The velocity level's RCM error filter (s) when none is set, before the gain caps it.
pub const DEFAULT_RCM_ERROR_FILTER_S: f64 = 0.01;

/// Controller settings (SI units). [`Default`] gives pivot's: the velocity level at 1 kHz
/// with every guard on.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(default, deny_unknown_fields)
)]
pub struct ControllerConfig {
    /// Which quantity the controller solves for: joint velocities or accelerations.
    pub level: Level,
    /// Control period T (s).
    #[cfg_attr(feature = "schemars", schemars(range(min = 0.0)))]
    pub period_s: f64,
    /// Velocity level: RCM gains K_p (1/s) and K_v (1), paper eq. (2).
    pub rcm_kp: f64,
    pub rcm_kv: f64,
    /// Velocity level: time constant (s) of a first-order filter on the RCM error the
    /// K_p term feeds back (0: none, the paper's). Encoder noise enters the task through
    /// that error alone; at K_p = 10/s a 1e-4 rad noise asks the joints for a new
    /// correction every period, more than a small acceleration window can give. Unset:
    /// [`DEFAULT_RCM_ERROR_FILTER_S`], shortened to 1/(4 K_p) where the gain needs it
    /// ([`Self::rcm_error_filter_in_force_s`]).
    pub rcm_error_filter_s: Option<f64>,
    /// Acceleration level: RCM task ẍ = K_p [i m]ᵀ e − K_d J q̇, K_p (1/s²), K_d (1/s).
    pub rcm_accel_kp: f64,
    pub rcm_accel_kd: f64,
    /// K'_p: input twist to tip twist, eq. (4).
    pub tip_gain: f64,
    /// Acceleration level: K_a (1/s), the commanded tip acceleration is K'_p d(input)/dt
    /// plus K_a times the twist gap K'_p input − J q̇. Unset:
    /// [`DEFAULT_TIP_ACCEL_GAIN_PER_S`], held to 0.5/T ([`Self::tip_accel_gain_in_force`]).
    pub tip_accel_gain: Option<f64>,
    /// Track only the linear part of the input.
    pub translation_only: bool,
    /// Length (m) by which the tip's angular rows are weighed when the command closest to
    /// an unrealizable tip task is chosen: 1 rad/s of angular error counts as this many
    /// m/s of linear error. In plain rad/s a 0.3 rad/s turn outweighs a 20 mm/s motion
    /// and the tip leaves its direction to keep turning.
    pub tip_angular_weight_m: f64,
    /// With the synchronized stop: the farthest (m) the tip may need to stop along its
    /// path (0: no cap). The stop's horizon is held to 2 × this / the tip's speed, so the
    /// tip is slowed before it needs further: a command turning or reversing then costs at
    /// most about this much drift off its new direction, even on small acceleration limits.
    pub tip_stop_distance_m: f64,
    /// What the tip does when its full command cannot be realized.
    pub tip_infeasible: TipInfeasible,
    /// Velocity level: braking terms in the velocity box (docs/SNS.md §1).
    pub braking: bool,
    /// Velocity level: also keep each joint's commanded acceleration within its limit
    /// (docs/SNS.md §1, the acceleration-aware window around the previous command).
    pub acceleration_window: bool,
    /// Keep the motion stoppable along its own direction (every joint braking together)
    /// before any position limit, so the tip task is scaled down early instead of one
    /// joint braking alone (docs/STOPPING.md, rules 1–2). At velocity level it needs the
    /// braking terms and the acceleration window.
    pub synchronized_stop: bool,
    /// Acceleration level: the box, the paper's original (eqs. (5)–(6)) or extended
    /// (Algorithm 1).
    pub acceleration_box: AccelerationBoxKind,
    /// Acceleration level: look-ahead window m (periods; 0 = off). Before a period's
    /// command is accepted, the controller is run m periods ahead from its state with the
    /// input held; if that foresees an e-stop or a tip scale dropping and recovering, the
    /// robot is held (braked to rest) this period instead (paper Sec. III-D).
    #[cfg_attr(feature = "schemars", schemars(range(max = crate::MAX_LOOK_AHEAD)))]
    pub look_ahead: usize,
    /// Acceleration level: how the software e-stop (and a look-ahead hold) brakes.
    pub estop: EstopKind,
    /// Acceleration level: which joint velocity q̇ the tasks' feedback reads (the tip's
    /// twist gap, the RCM's damping).
    pub velocity_feedback: VelocityFeedback,
    /// The null-space damping level below the tip (1/s; 0: off, the paper's): at velocity
    /// level the freedom the tasks leave takes the least joint speed, each joint's speed
    /// counted as a share of its limit; at acceleration level that freedom brakes the
    /// joints' speed at this rate, each acceleration counted as a share of its limit.
    /// Motion no task asks for then decays instead of running into a position limit; no
    /// task's answer changes.
    pub null_space_damping_per_s: f64,
    /// Damped least squares: singular-value threshold ε (the Jacobian's units) and the
    /// largest damping λ ([`SolverConfig`]).
    pub damping_threshold: f64,
    pub damping_max: f64,
    /// LP-certified scales: the largest primary scale, and no task dropped that a scale
    /// fits ([`SolverConfig::exact_scale`]).
    pub exact_scale: bool,
    /// Keep the port on the shaft: limits on the insertion depth (`None`: unlimited). A
    /// scene sets it from its `[trocar]` section.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub insertion: Option<InsertionRange>,
    /// Link names: shaft start and end (the RCM task) and the tool tip. A scene sets them
    /// from its `[robot]` section.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub shaft_start: String,
    #[cfg_attr(feature = "serde", serde(skip))]
    pub shaft_end: String,
    #[cfg_attr(feature = "serde", serde(skip))]
    pub tip: String,
}

impl ControllerConfig {
    /// The solver's settings: the three a controller exposes, the rest the solver's own.
    pub fn solver(&self) -> SolverConfig {
        SolverConfig {
            damping_threshold: self.damping_threshold,
            damping_max: self.damping_max,
            exact_scale: self.exact_scale,
            ..SolverConfig::default()
        }
    }

    /// The acceleration level's RCM gains.
    pub fn rcm_accel_gains(&self) -> RcmAccelerationGains {
        RcmAccelerationGains {
            kp: self.rcm_accel_kp,
            kd: self.rcm_accel_kd,
        }
    }

    /// K_a (1/s): the one set, or the default held to 0.5/T so that any period keeps the
    /// rule K_a T ≤ 1. With the feedback on the command's own velocity the gap it closes
    /// is the controller's own, so a fast gain costs no noise.
    pub fn tip_accel_gain_in_force(&self) -> f64 {
        self.tip_accel_gain
            .unwrap_or_else(|| DEFAULT_TIP_ACCEL_GAIN_PER_S.min(0.5 / self.period_s))
    }

    /// The RCM error filter (s): the one set, or the default shortened to 1/(4 K_p) so
    /// that the filtered loop stays overdamped at any gain (a gain set legally is never
    /// refused for a filter nobody set).
    pub fn rcm_error_filter_in_force_s(&self) -> f64 {
        match self.rcm_error_filter_s {
            Some(tau) => tau,
            None if self.rcm_kp > 0.0 => DEFAULT_RCM_ERROR_FILTER_S.min(0.25 / self.rcm_kp),
            None => DEFAULT_RCM_ERROR_FILTER_S,
        }
    }

    /// The synchronized stop in force: at velocity level it needs the braking terms and
    /// the acceleration window (the window bounds how the stop time can grow).
    pub fn synchronized(&self) -> bool {
        match self.level {
            Level::Velocity => self.synchronized_stop && self.braking && self.acceleration_window,
            Level::Acceleration => self.synchronized_stop,
        }
    }
}
