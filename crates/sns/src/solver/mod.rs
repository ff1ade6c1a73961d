//! The SNS stack solver (docs/SNS.md §2).
//!
//! Each task is solved in the null space of the tasks above it, kept as an orthonormal
//! basis N (the nested null-space form of eq. (1): (J_k P_{k−1})# = N (J_k N)#). Inside a
//! task, saturating joint j adds the constraint q̇_j = bound; it is absorbed by one
//! Householder reflection of the task's working basis, so each SNS iteration costs a
//! reflection and an m-row least-squares factorization rather than the projector products
//! of the paper's form. The answer is the same: the minimum-norm change that meets the
//! saturations exactly and the task in the least-squares sense.
//!
//! The greedy SNS sequence can stop short of the largest feasible scale. When a task with
//! full row rank ends scaled or infeasible, its scale is checked against the linear
//! program "max s: J_k q̇ = s ẋ_k, higher tasks unchanged, q̇ in the box", solved exactly
//! by a small simplex, and the LP's answer is taken when it is larger.
//!
//! The solver is a constant configuration and a workspace of buffers (`workspace.rs`,
//! each documented, sized once). One level of the stack — prepare, saturate, make the
//! scale exact, commit, lock — is in `level.rs`; the KKT certificate of a greedy scale in
//! `certificate.rs`; the exact LP and the polish of its answer in `exact_lp.rs`; the
//! closest command of a task that fits at no scale (or slides) in `closest.rs`; input
//! validation in `validate.rs`.

mod certificate;
mod closest;
mod exact_lp;
mod level;
mod rest;
mod saturation;
mod validate;
mod workspace;

use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView};

use crate::{SnsError, Solution, TaskReport, TaskStatus};
pub use rest::Rest;
use workspace::Workspace;

/// A task: J q̇ = ẋ, with J in the same joint order as the box.
#[derive(Clone, Copy, Debug)]
pub struct Task<'a> {
    pub jacobian: DMatrixView<'a, f64>,
    pub target: DVectorView<'a, f64>,
    /// An unscaled part of the right-hand side: the task is J x = s·target + bias. At
    /// acceleration level (paper eq. (7)) it is −J̇ q̇: only the commanded acceleration is
    /// scaled, never the velocity-product term.
    pub bias: Option<DVectorView<'a, f64>>,
    /// When the task cannot be met in full, command the least-squares answer to its full
    /// target (inside the box and the tasks above) instead of scaling it down: the task
    /// slides along what the limits allow rather than freezing. Off by default.
    pub slide: bool,
    /// Weights of the rows in the closest command's least squares (one per row; `None`:
    /// all 1): the units in which "closest" is measured when a task fits at no scale or
    /// slides, e.g. a tip's angular rows times a length to compare them with its linear
    /// rows in m/s. Met or scaled answers never read them.
    pub row_weights: Option<DVectorView<'a, f64>>,
}

impl<'a> Task<'a> {
    pub fn new(jacobian: &'a DMatrix<f64>, target: &'a DVector<f64>) -> Self {
        Self {
            jacobian: jacobian.as_view(),
            target: target.as_view(),
            bias: None,
            slide: false,
            row_weights: None,
        }
    }

    /// The same task, sliding when it cannot be met (see [`Task::slide`]).
    pub fn sliding(self, slide: bool) -> Self {
        Self { slide, ..self }
    }

    /// The same task, its rows weighed by `weights` in the closest command (see
    /// [`Task::row_weights`]).
    pub fn weighed(self, weights: &'a DVector<f64>) -> Self {
        Self {
            row_weights: Some(weights.as_view()),
            ..self
        }
    }

    /// J x = s·target + bias, with the bias never scaled.
    pub fn with_bias(
        jacobian: &'a DMatrix<f64>,
        target: &'a DVector<f64>,
        bias: &'a DVector<f64>,
    ) -> Self {
        Self {
            bias: Some(bias.as_view()),
            ..Self::new(jacobian, target)
        }
    }

    fn bias(&self, row: usize) -> f64 {
        self.bias.as_ref().map_or(0.0, |b| b[row])
    }

    fn row_weight(&self, row: usize) -> f64 {
        self.row_weights.as_ref().map_or(1.0, |w| w[row])
    }
}

// The solver's fixed tolerances, named once (the tunable ones are in `SolverConfig`).
/// A joint counts as at a bound, and an answer inside the box, within this fraction of the
/// box's size (at least 1 rad/s or m/s).
pub(super) const BOX_TOLERANCE: f64 = 1e-11;
/// Scales closer than this are equal: s ≥ 1 − it counts as met, an LP scale must beat the
/// greedy one by more, and a scale window narrower than −it is empty.
pub(super) const SCALE_TOLERANCE: f64 = 1e-12;
/// Rank decisions of the KKT certificate (relative to its largest entry), the consistency
/// of its right-hand side, and the sign of its multipliers (relative to their size).
pub(super) const KKT_TOLERANCE: f64 = 1e-9;
/// Rank decisions of the LP answer's polish (relative to its largest entry, at least 1).
pub(super) const POLISH_RANK_TOLERANCE: f64 = 1e-12;
/// Rank of a level's Jacobian, relative to its largest singular value.
pub(super) const LEVEL_RANK_TOLERANCE: f64 = 1e-10;
/// How far an answer may stray outside the box by rounding before its clamp, relative to
/// the box's size (at least 1 rad/s or m/s). Checked in debug builds only. A level's
/// least squares in a saturated null space leave up to about 5e-10 on random scenes (more
/// than `BOX_TOLERANCE`, which decides saturation, not rounding); beyond this it is a bug.
pub(super) const ROUNDING_BEFORE_CLAMP: f64 = 1e-8;
/// A dropped task's closest command (at its optimum) further than this from the task's
/// ray, relative to max(1, |ẋ|∞), proves that no scale fits without the LP: far above the
/// residual tolerance and the closest command's regularization (`box_lsq.rs`).
pub(super) const OFF_RAY_PROOF: f64 = 1e-6;
/// Below this a reflection cannot move a joint: the free space is blind to it.
pub(super) const PIVOT_TOLERANCE: f64 = 1e-12;
/// A scaled direction whose component is below this does not move the joint.
pub(super) const STILL_DIRECTION: f64 = 1e-15;

/// Numerical settings of the solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverConfig {
    /// ε: singular values of a task (in the null space of those above) below this are
    /// damped. In the Jacobian's units (m/rad, 1).
    pub damping_threshold: f64,
    /// λ_max: the damping reached as a singular value goes to zero.
    pub damping_max: f64,
    /// Make scales exact: a greedy answer that the KKT check cannot certify goes to an
    /// exact LP, whose scale is taken when larger; so does a greedy "infeasible", at every
    /// level (see [`crate::TaskStatus::Infeasible`]).
    pub exact_scale: bool,
    /// A task counts as achieved when |J q̇ − s ẋ|∞ ≤ this × max(1, |ẋ|∞).
    pub residual_tolerance: f64,
    /// A task that fits at no scale, not even 0, gets the command closest to its scale-0
    /// target (bounded least squares inside the box and the tasks above; at velocity
    /// level the tip at rest) rather than being dropped with the command of the tasks
    /// above. On by default; off is the paper's SNS.
    pub closest_when_infeasible: bool,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            damping_threshold: 1e-3,
            damping_max: 1e-2,
            exact_scale: true,
            residual_tolerance: 1e-9,
            closest_when_infeasible: true,
        }
    }
}

/// The solver: its configuration (constant) and a workspace of every buffer a solve
/// writes (sized on first use, or up front by [`Solver::with_capacity`]).
#[derive(Clone, Debug)]
pub struct Solver {
    config: SolverConfig,
    ws: Workspace,
}

/// What a level achieved: its scale (`None`: dropped), whether the exact LP was solved
/// for it, and whether the LP's scale was taken.
#[derive(Clone, Copy, Debug)]
pub(super) struct Outcome {
    pub scale: Option<f64>,
    pub lp_solved: bool,
    pub lp_won: bool,
}

impl Outcome {
    /// Dropped, proven so by the closest command (no LP solved).
    pub(super) const PROVEN_DROPPED: Outcome = Outcome {
        scale: None,
        lp_solved: false,
        lp_won: false,
    };
}

enum Scale {
    /// The largest s in [0, 1] keeping every free joint in its box, and the joint that
    /// limits it with the bound it reaches.
    Feasible {
        s: f64,
        limiting: Option<(usize, f64)>,
    },
    /// Even s = 0 leaves a free joint outside its box.
    Infeasible,
}

impl Default for Solver {
    fn default() -> Self {
        Self::new(SolverConfig::default())
    }
}

impl Solver {
    pub fn new(config: SolverConfig) -> Self {
        Self {
            config,
            ws: Workspace::new(),
        }
    }

    pub fn config(&self) -> &SolverConfig {
        &self.config
    }

    /// The last solve's answer (empty before the first).
    pub fn last(&self) -> &Solution {
        &self.ws.solution
    }

    /// A solver whose buffers already fit `joints` joints, `tasks` tasks and tasks of up
    /// to `rows` rows, so that even the first solve does not allocate.
    pub fn with_capacity(config: SolverConfig, joints: usize, tasks: usize, rows: usize) -> Self {
        let mut s = Self::new(config);
        s.ws.reserve(joints, tasks, rows.max(joints));
        // One dry solve at full size grows every inner buffer.
        let j = DMatrix::from_fn(rows, joints, |i, k| if i == k { 1.0 } else { 0.0 });
        let dx = DVector::from_element(rows, 10.0);
        let lo = vec![-1.0; joints];
        let hi = vec![1.0; joints];
        let stack: Vec<Task> = (0..tasks).map(|_| Task::new(&j, &dx)).collect();
        let _ = s.solve(&stack, &lo, &hi);
        s
    }

    /// Solves the stack for joint velocities inside [lo, hi] (one entry per joint).
    pub fn solve(&mut self, tasks: &[Task], lo: &[f64], hi: &[f64]) -> Result<&Solution, SnsError> {
        self.solve_resting(tasks, None, lo, hi)
    }

    /// Solves the stack, then moves the answer towards `rest` in the freedom the tasks
    /// leave (see [`Rest`]): every task's answer and report are as without it.
    pub fn solve_resting(
        &mut self,
        tasks: &[Task],
        rest: Option<&Rest>,
        lo: &[f64],
        hi: &[f64],
    ) -> Result<&Solution, SnsError> {
        validate::validate(tasks, lo, hi)?;
        let n = lo.len();
        if let Some(r) = rest {
            validate::validate_rest(r, n)?;
        }
        let rows = tasks.iter().map(|t| t.jacobian.nrows()).max().unwrap_or(0);
        let rows = if rest.is_some() { rows.max(n) } else { rows };
        self.ws.reserve(n, tasks.len(), rows);
        self.ws.start(lo, hi);
        for (k, task) in tasks.iter().enumerate() {
            self.ws.closest_scale.push(0.0);
            let last = k + 1 == tasks.len() && rest.is_none();
            let outcome = self.ws.solve_task(&self.config, task, lo, hi, last);
            self.ws.achieved.push(outcome.scale);
            self.ws.lp_solved.push(outcome.lp_solved);
            self.ws.fallback.push(outcome.lp_won);
        }
        if let Some(r) = rest {
            self.ws.pull_to_rest(r, lo, hi);
        }
        self.ws.clamp_answer(lo, hi)?;
        self.report_tasks(tasks)?;
        self.ws.mark_saturated(lo, hi);
        Ok(&self.ws.solution)
    }
}

impl Workspace {
    /// A solve's start: the full joint space free, the answer the smallest motion the box
    /// allows, the box's tolerances, nothing achieved yet.
    fn start(&mut self, lo: &[f64], hi: &[f64]) {
        let n = lo.len();
        self.basis.reshape(n, n);
        self.basis.fill(0.0);
        for i in 0..n {
            self.basis[(i, i)] = 1.0;
            // Start from the smallest motion the box allows (zero when it contains zero).
            self.dq[i] = 0.0f64.clamp(lo[i], hi[i]);
            self.tol[i] = BOX_TOLERANCE * lo[i].abs().max(hi[i].abs()).max(1.0);
        }
        self.locked = 0;
        self.achieved.clear();
        self.fallback.clear();
        self.lp_solved.clear();
        self.closest_scale.clear();
    }

    /// The answer clamped into the box and copied into the solution.
    fn clamp_answer(&mut self, lo: &[f64], hi: &[f64]) -> Result<(), SnsError> {
        let n = lo.len();
        // Report from the final command, so every status describes what is sent. The
        // answer is inside the box up to rounding: the clamp only removes that rounding
        // (checked in debug builds on the unclamped answer, since a test of the clamped one
        // would prove nothing).
        for i in 0..n {
            let clamped = self.dq[i].clamp(lo[i], hi[i]);
            debug_assert!(
                !self.dq[i].is_finite()
                    || (clamped - self.dq[i]).abs()
                        <= ROUNDING_BEFORE_CLAMP * (hi[i] - lo[i]).abs().max(1.0),
                "joint {i}: answer {} outside [{}, {}] by more than rounding",
                self.dq[i],
                lo[i],
                hi[i],
            );
            self.dq[i] = clamped;
            self.solution.dq[i] = self.dq[i];
            if !self.dq[i].is_finite() {
                return Err(SnsError::NonFiniteSolution {
                    joint: i,
                    value: self.dq[i],
                });
            }
        }
        Ok(())
    }

    /// The joints at a bound of the box (within tolerance).
    fn mark_saturated(&mut self, lo: &[f64], hi: &[f64]) {
        let n = lo.len();
        self.solution.saturated.clear();
        for i in 0..n {
            if (self.dq[i] - hi[i]).abs() <= self.tol[i]
                || (self.dq[i] - lo[i]).abs() <= self.tol[i]
            {
                self.solution.saturated.push(i);
            }
        }
    }
}

impl Solver {
    /// Each task's report from the final command: its scale, its residual |J q̇ − s ẋ − b|∞
    /// and its status.
    fn report_tasks(&mut self, tasks: &[Task]) -> Result<(), SnsError> {
        self.ws.solution.tasks.clear();
        for (k, task) in tasks.iter().enumerate() {
            let scale = self.ws.achieved[k].unwrap_or(self.ws.closest_scale[k]);
            let j = &task.jacobian;
            let dx = &task.target;
            let mut residual = 0.0f64;
            let mut dx_max = 0.0f64;
            // J q̇ column by column (J is column-major): the row sums proceed side by side.
            let rows = j.nrows();
            self.ws.c[..rows].fill(0.0);
            for (i, col) in j.column_iter().enumerate() {
                let qi = self.ws.dq[i];
                for (acc, jri) in self.ws.c[..rows].iter_mut().zip(col.iter()) {
                    *acc += jri * qi;
                }
            }
            for r in 0..rows {
                residual = residual.max((self.ws.c[r] - scale * dx[r] - task.bias(r)).abs());
                dx_max = dx_max.max(dx[r].abs());
            }
            if !(residual.is_finite() && self.ws.c[..rows].iter().all(|c| c.is_finite())) {
                return Err(SnsError::NonFiniteResidual { task: k });
            }
            let status = match self.ws.achieved[k] {
                None => TaskStatus::Infeasible,
                Some(_) if residual > self.config.residual_tolerance * dx_max.max(1.0) => {
                    TaskStatus::Conflict
                }
                Some(s) if s >= 1.0 => TaskStatus::Met,
                Some(s) => TaskStatus::Scaled(s),
            };
            self.ws.solution.tasks.push(TaskReport {
                status,
                scale,
                residual,
                lp_solved: self.ws.lp_solved[k],
                exact_fallback: self.ws.fallback[k],
            });
        }
        Ok(())
    }
}
