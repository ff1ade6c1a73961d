//! The acceleration level's choices where the paper's form and pivot's differ: how the
//! e-stop brakes, and which velocity the tip task's feedback reads.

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
/// the measured one is the paper's (scenes/README.md has the figures of both).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VelocityFeedback {
    /// The velocity the controller commanded (and integrates), for the tip and the RCM.
    #[default]
    Command,
    /// The measured joint velocity, as the paper writes the tasks.
    Measured,
}

/// How the robot brakes when the RCM task is infeasible (or the look-ahead holds it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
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
