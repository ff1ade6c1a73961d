//! What a period decided, at either level: one report, kept by the controller and
//! overwritten in place each period (no allocation after set-up). The commanded joint
//! state it holds is the controller's own: the next period starts from it.

use nalgebra::Vector6;
use pivot_sns::TaskReport;
use pivot_tasks::RcmState;

use crate::RcmOutlook;

/// One period's decision. Joint quantities are in chain order (rad or m, and their rates);
/// twists are in the base frame.
#[derive(Clone, Debug)]
pub struct StepReport {
    /// The position command the robot receives, and the velocity it is integrated from.
    pub q_command: Vec<f64>,
    pub dq_command: Vec<f64>,
    /// The commanded acceleration: the solved q̈ at acceleration level; at velocity level
    /// the change of the velocity command over the period, (q̇ − q̇_prev)/T.
    pub ddq_command: Vec<f64>,
    /// The box the command had to respect: joint velocities at velocity level, joint
    /// accelerations at acceleration level.
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// Joints whose limits could not all be met this period (box crossed).
    pub crossed: usize,
    /// Per task, RCM then tip: status, scale, residual. The tip's scale is that of its
    /// full command. While `insertion_limited`, the tip's residual is measured with its
    /// insertion component weighted by 100.
    pub tasks: Vec<TaskReport>,
    /// Joints the solver saturated.
    pub saturated: Vec<usize>,
    /// Where the shaft met the port, from the controller's model.
    pub rcm: RcmState,
    /// The twist asked of the tip: K'_p × the input, before the insertion range shapes
    /// it; angular part zero when only the translation is tracked.
    pub tip_command: Vector6<f64>,
    /// The twist the command gives the tip, J_tip(q measured) q̇ command, with q̇ command
    /// the velocity this period reaches: the same meaning at both levels.
    pub tip_twist: Vector6<f64>,
    /// The insertion range held back the insertion part of the input this period.
    pub insertion_limited: bool,
    /// The RCM task's shortfall and the error it could lead to within a stop.
    pub rcm_outlook: RcmOutlook,
    /// Acceleration level: the RCM task was infeasible (or the insertion ran away), and
    /// the robot braked instead of following the tasks. Always false at velocity level.
    pub estop: bool,
    /// Acceleration level: the look-ahead foresaw the scales oscillating, and the robot
    /// was held (braked to rest). Always false at velocity level.
    pub held: bool,
}

impl StepReport {
    /// A report of rest at the origin for `n` joints, sized once.
    pub(crate) fn at_rest(n: usize) -> Self {
        Self {
            q_command: vec![0.0; n],
            dq_command: vec![0.0; n],
            ddq_command: vec![0.0; n],
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            crossed: 0,
            tasks: Vec::with_capacity(2),
            saturated: Vec::with_capacity(n),
            rcm: RcmState::default(),
            tip_command: Vector6::zeros(),
            tip_twist: Vector6::zeros(),
            insertion_limited: false,
            rcm_outlook: RcmOutlook::default(),
            estop: false,
            held: false,
        }
    }

    /// The task scales, RCM then tip (1 before the first period).
    pub fn scales(&self) -> [f64; 2] {
        [0, 1].map(|k| self.tasks.get(k).map_or(1.0, |t| t.scale))
    }
}
