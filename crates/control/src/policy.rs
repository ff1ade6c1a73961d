//! The controller's named choices: its level, what the tip does when its command cannot
//! be realized and, at acceleration level, where the paper's form and pivot's differ (how
//! the e-stop brakes, which velocity the tasks' feedback reads). Scene files spell them in
//! kebab case (`"acceleration"`, `"on-path"`).

use pivot_sns::SolverConfig;

/// Which quantity the controller solves for each period: the joint velocities (the
/// paper's Section II) or the joint accelerations (Section III, with the extended box,
/// the e-stop and the look-ahead).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(rename_all = "kebab-case")
)]
pub enum Level {
    #[default]
    Velocity,
    Acceleration,
}

/// What the tip does when its full command cannot be realized.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(rename_all = "kebab-case")
)]
pub enum TipInfeasible {
    /// Scale the command down along its direction (SNS); when not even rest fits, the
    /// command closest to the tip at rest (bounded least squares, RCM first).
    #[default]
    Stop,
    /// Follow the part of the full command the limits allow (bounded least squares to the
    /// full command, RCM first): the tip slides instead of freezing, off its direction.
    Closest,
    /// The paper's SNS: an infeasible tip task is dropped and the RCM-only command sent.
    Release,
}

impl TipInfeasible {
    /// The solver settings for this policy (whether the tip task slides is
    /// `self == Closest`, read where the stack is solved).
    pub(crate) fn apply(self, solver: SolverConfig) -> SolverConfig {
        let closest = self != TipInfeasible::Release && solver.closest_when_infeasible;
        SolverConfig {
            closest_when_infeasible: closest,
            ..solver
        }
    }
}

/// Which joint velocity q̇ the acceleration-level tasks' feedback reads.
///
/// A joint-position-actuated arm follows the command with a lag: its measured velocity
/// trails the commanded one. Closing the gap on the measured velocity makes the command
/// chase that lag: each period it adds what the plant has not yet done, and the commanded
/// twist leaves the command's direction (50–60° on a 4 mm/s helix whose multibody tracks
/// to 0.26 mrad) while the task reports `met`. The controller's own commanded velocity is
/// what it integrates and sends; closing the gap on it keeps the commanded twist on the
/// command whatever the plant's lag, and the plant follows the command as at velocity
/// level. On a plant without lag the two are the same. The commanded form is the default;
/// the measured one is the paper's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(rename_all = "kebab-case")
)]
pub enum VelocityFeedback {
    /// The velocity the controller commanded (and integrates), for the tip and the RCM.
    #[default]
    Command,
    /// The measured joint velocity, as the paper writes the tasks.
    Measured,
}

/// How the robot brakes when the RCM task is infeasible (or the look-ahead holds it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(rename_all = "kebab-case")
)]
pub enum EstopKind {
    /// Every joint decelerates at the same fraction of its speed, q̈ = −r q̇ with
    /// r = minᵢ Aᵢ/|q̇ᵢ|, so all reach rest together along the current joint-space
    /// direction; the RCM task rides at first priority in the acceleration left over
    /// (Aᵢ − r|q̇ᵢ|), inside the extended box so the stop ends before the position limits.
    #[default]
    OnPath,
    /// The paper's e-stop: each joint brakes as hard as its own box allows (Fig. 8). The
    /// joints stop at different times and the shaft can leave the port.
    PerJoint,
}
