//! What a solve reports: the command, and per task what was achieved.

use nalgebra::DVector;

/// The outcome of one task in the stack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskStatus {
    /// Achieved in full: J·q̇ = ẋ (to the residual tolerance).
    Met,
    /// Achieved scaled down, J·q̇ = s·ẋ with the given s in [0, 1): the limits allow no more.
    Scaled(f64),
    /// Not achievable exactly because it conflicts with the tasks above it or with the
    /// kinematics (an algorithmic or kinematic singularity, handled with damping); the
    /// reported residual says how far off it is.
    Conflict,
    /// Dropped this period: no scale, not even 0, fits the limits given the tasks above.
    /// Proven by the exact LP for every task of full row rank (with
    /// [`crate::SolverConfig::exact_scale`], the default); otherwise the SNS saturation
    /// sequence's verdict.
    Infeasible,
}

impl TaskStatus {
    /// The lower-case name used in logs and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            TaskStatus::Met => "met",
            TaskStatus::Scaled(_) => "scaled",
            TaskStatus::Conflict => "conflict",
            TaskStatus::Infeasible => "infeasible",
        }
    }
}

/// One task's report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskReport {
    pub status: TaskStatus,
    /// The scale s the command achieves for this task. When infeasible: 0, or, with
    /// [`crate::SolverConfig::closest_when_infeasible`], the scale on the task's ray that
    /// the closest command came nearest to (the residual says how near).
    pub scale: f64,
    /// |J·q̇ − s·ẋ|∞ for the returned q̇.
    pub residual: f64,
    /// The exact LP was solved for this task (the greedy answer could not be certified).
    pub lp_solved: bool,
    /// ... and its scale replaced the greedy one.
    pub exact_fallback: bool,
}

/// Everything one solve returns. Buffers are reused between solves.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The joint velocity command.
    pub dq: DVector<f64>,
    /// One report per task, highest priority first.
    pub tasks: Vec<TaskReport>,
    /// Joints commanded exactly at a bound of their box, ascending.
    pub saturated: Vec<usize>,
}
