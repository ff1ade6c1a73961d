//! pivot's defaults for both levels, written once: the scene format reads its defaults
//! from here. Link names are those of the bundled instrument (`assets/robots`).

use pivot_sns::{AccelerationBoxKind, SolverConfig};
use pivot_tasks::RcmAccelerationGains;

use crate::{AccelerationConfig, ControllerConfig, EstopKind, TipInfeasible, VelocityFeedback};

/// The shaft's and the tool tip's link names in the bundled instrument.
const SHAFT_START: &str = "shaft_start_link";
const SHAFT_END: &str = "shaft_end_link";
const TIP: &str = "tool_tip_link";

impl Default for ControllerConfig {
    /// The velocity level at 1 kHz as pivot runs it: the paper's gains (K_p = 10/s,
    /// K_v = 0, K'_p = 1) with every guard on (braking terms, the acceleration window, the
    /// synchronized stop capped at 1.5 mm, the closest command, a 10 ms RCM error filter,
    /// the null-space damping level) and no insertion range.
    fn default() -> Self {
        Self {
            period_s: 1e-3,
            rcm_kp: 10.0,
            rcm_kv: 0.0,
            rcm_error_filter_s: 0.01,
            tip_gain: 1.0,
            translation_only: false,
            tip_angular_weight_m: 0.01,
            tip_stop_distance_m: 1.5e-3,
            braking: true,
            acceleration_window: true,
            synchronized_stop: true,
            tip_infeasible: TipInfeasible::Stop,
            null_space_damping_per_s: 20.0,
            solver: SolverConfig::default(),
            insertion: None,
            shaft_start: SHAFT_START.into(),
            shaft_end: SHAFT_END.into(),
            tip: TIP.into(),
        }
    }
}

impl Default for AccelerationConfig {
    /// The acceleration level at 1 kHz as pivot runs it: the RCM's PD at 400/s² and 40/s,
    /// the tip's gap closed at 100/s on the command's own velocity, the extended box, the
    /// on-path e-stop and no look-ahead; what both levels share as at velocity level.
    fn default() -> Self {
        let v = ControllerConfig::default();
        Self {
            period_s: v.period_s,
            rcm: RcmAccelerationGains {
                kp: 400.0,
                kd: 40.0,
            },
            tip_gain: v.tip_gain,
            tip_accel_gain: 100.0,
            translation_only: v.translation_only,
            tip_angular_weight_m: v.tip_angular_weight_m,
            tip_stop_distance_m: v.tip_stop_distance_m,
            box_kind: AccelerationBoxKind::Extended,
            look_ahead: 0,
            estop: EstopKind::OnPath,
            synchronized_stop: v.synchronized_stop,
            tip_infeasible: v.tip_infeasible,
            velocity_feedback: VelocityFeedback::Command,
            null_space_damping_per_s: v.null_space_damping_per_s,
            solver: v.solver,
            insertion: v.insertion,
            shaft_start: v.shaft_start,
            shaft_end: v.shaft_end,
            tip: v.tip,
        }
    }
}
