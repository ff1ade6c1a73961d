//! pivot's defaults, written once: the scene format reads its defaults from here. Link
//! names are those of the bundled instrument (`assets/robots`).

use pivot_sns::{AccelerationBoxKind, SolverConfig};

use crate::{ControllerConfig, EstopKind, Level, TipInfeasible, VelocityFeedback};

/// The shaft's and the tool tip's link names in the bundled instrument.
const SHAFT_START: &str = "shaft_start_link";
const SHAFT_END: &str = "shaft_end_link";
const TIP: &str = "tool_tip_link";

impl Default for ControllerConfig {
    /// The velocity level at 1 kHz as pivot runs it: the paper's gains (K_p = 10/s,
    /// K_v = 0, K'_p = 1) with every guard on (braking terms, the acceleration window, the
    /// synchronized stop capped at 1.5 mm, the closest command, a 10 ms RCM error filter,
    /// the null-space damping level) and no insertion range. At acceleration level: the
    /// RCM's PD at 400/s² and 40/s, the tip's gap closed at 100/s on the command's own
    /// velocity, the extended box, the on-path e-stop and no look-ahead.
    fn default() -> Self {
        let solver = SolverConfig::default();
        Self {
            level: Level::Velocity,
            period_s: 1e-3,
            rcm_kp: 10.0,
            rcm_kv: 0.0,
            rcm_error_filter_s: None,
            rcm_accel_kp: 400.0,
            rcm_accel_kd: 40.0,
            tip_gain: 1.0,
            tip_accel_gain: None,
            translation_only: false,
            tip_angular_weight_m: 0.01,
            tip_stop_distance_m: 1.5e-3,
            tip_infeasible: TipInfeasible::Stop,
            braking: true,
            acceleration_window: true,
            synchronized_stop: true,
            acceleration_box: AccelerationBoxKind::Extended,
            look_ahead: 0,
            estop: EstopKind::OnPath,
            velocity_feedback: VelocityFeedback::Command,
            null_space_damping_per_s: 20.0,
            damping_threshold: solver.damping_threshold,
            damping_max: solver.damping_max,
            exact_scale: solver.exact_scale,
            insertion: None,
            shaft_start: SHAFT_START.into(),
            shaft_end: SHAFT_END.into(),
            tip: TIP.into(),
        }
    }
}

impl ControllerConfig {
    /// pivot's defaults at acceleration level.
    ///
    /// ```
    /// use pivot_control::{ControllerConfig, Level};
    /// let config = ControllerConfig::acceleration();
    /// assert_eq!(config.level, Level::Acceleration);
    /// assert_eq!(config.tip_accel_gain_in_force(), 100.0); // 1/s at 1 kHz
    /// ```
    pub fn acceleration() -> Self {
        Self {
            level: Level::Acceleration,
            ..Self::default()
        }
    }
}
