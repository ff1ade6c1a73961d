/// Input a solve refuses; each variant says which entry is at fault (indices 0-based).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SnsError {
    #[error("the box has {lo} lower and {hi} upper bounds; it needs one of each per joint")]
    BoxLength { lo: usize, hi: usize },
    #[error("box of joint {joint}: bound {value} is not finite")]
    NonFiniteBox { joint: usize, value: f64 },
    #[error("box of joint {joint}: lower bound {lo} is above upper bound {hi}")]
    BoxCrossed { joint: usize, lo: f64, hi: f64 },
    #[error("tasks[{task}]: Jacobian is {rows}×{cols} and target has {target} entries; the box has {joints} joints")]
    TaskShape {
        task: usize,
        rows: usize,
        cols: usize,
        target: usize,
        joints: usize,
    },
    #[error("tasks[{task}]: Jacobian entry ({row}, {col}) is not finite ({value})")]
    NonFiniteJacobian {
        task: usize,
        row: usize,
        col: usize,
        value: f64,
    },
    #[error("tasks[{task}]: target entry {row} is not finite ({value})")]
    NonFiniteTarget { task: usize, row: usize, value: f64 },
    /// The task's unscaled bias (acceleration level: −J̇q̇ and the feedback terms).
    #[error("tasks[{task}]: bias entry {row} is not finite ({value})")]
    NonFiniteBias { task: usize, row: usize, value: f64 },
    #[error("rest: {target} targets and {weights} weights given; the box has {joints} joints")]
    RestShape {
        target: usize,
        weights: usize,
        joints: usize,
    },
    /// A rest weight must be finite and positive, a rest target finite.
    #[error("rest: {what} of joint {joint} is {value}; it must be finite{}", if *what == "weight" { " and positive" } else { "" })]
    BadRest {
        what: &'static str,
        joint: usize,
        value: f64,
    },
    #[error("the stack has no joints")]
    NoJoints,
    /// Finite input whose answer overflowed (e.g. entries near 1e308): no command is
    /// better than a non-finite one.
    #[error("the answer for joint {joint} is not finite ({value}): the input is too large to solve in floating point")]
    NonFiniteSolution { joint: usize, value: f64 },
    #[error("tasks[{task}]: what the answer achieves (J dq) is not finite: the input is too large to solve in floating point")]
    NonFiniteResidual { task: usize },
}
