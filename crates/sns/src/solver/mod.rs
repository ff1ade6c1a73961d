//! The SNS stack solver (design SNS.md §2).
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
//! One level of the stack is in `level.rs`, the exactness checks (KKT certificate, LP,
//! locking a task's directions) in `exact.rs`, the closest command of a task that fits at
//! no scale in `closest.rs`, input validation in `validate.rs`.

mod closest;
mod exact;
mod level;
mod validate;

use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView};

use crate::box_lsq::BoxLeastSquares;
use crate::dense::{ensure_len, reserve_total, Mat, PivotedQr};
use crate::lp::BoundedSimplex;
use crate::lsq::DampedSolver;
use crate::{SnsError, Solution, TaskReport, TaskStatus};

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
}

impl<'a> Task<'a> {
    pub fn new(jacobian: &'a DMatrix<f64>, target: &'a DVector<f64>) -> Self {
        Self {
            jacobian: jacobian.as_view(),
            target: target.as_view(),
            bias: None,
            slide: false,
        }
    }

    /// The same task, sliding when it cannot be met (see [`Task::slide`]).
    pub fn sliding(self, slide: bool) -> Self {
        Self { slide, ..self }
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
    /// exact LP, whose scale is taken when larger. For the primary task this includes a
    /// greedy "infeasible"; for lower tasks a dropped task is not LP-checked (see
    /// [`crate::TaskStatus::Infeasible`]).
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

/// The solver: configuration plus every buffer a solve needs (sized on first use).
#[derive(Clone, Debug)]
pub struct Solver {
    config: SolverConfig,
    n: usize,
    /// Orthonormal n×n basis; columns `locked..` span the null space of the tasks solved.
    basis: Mat,
    locked: usize,
    dq: Vec<f64>,
    jac: Mat,
    dx: Vec<f64>,
    /// The task's unscaled right-hand side (zero without a bias).
    bias: Vec<f64>,
    z: Mat,
    a: Mat,
    a0: Mat,
    t0: Vec<f64>,
    c: Vec<f64>,
    zs: Vec<f64>,
    wa: Vec<f64>,
    wb: Vec<f64>,
    va: Vec<f64>,
    vb: Vec<f64>,
    best: Vec<f64>,
    trial: Vec<f64>,
    hh: Vec<f64>,
    tol: Vec<f64>,
    sat_joint: Vec<usize>,
    sat_value: Vec<f64>,
    col_of: Vec<usize>,
    joint_at: Vec<usize>,
    is_sat: Vec<bool>,
    achieved: Vec<Option<f64>>,
    fallback: Vec<bool>,
    lp_solved: Vec<bool>,
    /// Per task: the scale of the closest command on its ray when it was dropped.
    closest_scale: Vec<f64>,
    /// The box and start extended by the ray's scale, for the closest command.
    ext_x0: Vec<f64>,
    ext_lo: Vec<f64>,
    ext_hi: Vec<f64>,
    ext_tol: Vec<f64>,
    lsq: DampedSolver,
    lock_qr: PivotedQr,
    kkt_qr: PivotedQr,
    kkt_rhs: Vec<f64>,
    /// Joints at a bound in the candidate: index and side (+1 upper, −1 lower, 0 both).
    active: Vec<(usize, f64)>,
    free: Vec<usize>,
    lp: BoundedSimplex,
    /// The LP answer's polish: normal equations on its equality rows, and room for the
    /// residual, the right-hand side, the multipliers and the candidate.
    polish_qr: PivotedQr,
    polish: Vec<f64>,
    polish_held: Vec<bool>,
    closest: BoxLeastSquares,
    solution: Solution,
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
            n: 0,
            basis: Mat::default(),
            locked: 0,
            dq: Vec::new(),
            jac: Mat::default(),
            dx: Vec::new(),
            bias: Vec::new(),
            z: Mat::default(),
            a: Mat::default(),
            a0: Mat::default(),
            t0: Vec::new(),
            c: Vec::new(),
            zs: Vec::new(),
            wa: Vec::new(),
            wb: Vec::new(),
            va: Vec::new(),
            vb: Vec::new(),
            best: Vec::new(),
            trial: Vec::new(),
            hh: Vec::new(),
            tol: Vec::new(),
            sat_joint: Vec::new(),
            sat_value: Vec::new(),
            col_of: Vec::new(),
            joint_at: Vec::new(),
            is_sat: Vec::new(),
            achieved: Vec::new(),
            fallback: Vec::new(),
            lp_solved: Vec::new(),
            closest_scale: Vec::new(),
            ext_x0: Vec::new(),
            ext_lo: Vec::new(),
            ext_hi: Vec::new(),
            ext_tol: Vec::new(),
            lsq: DampedSolver::default(),
            lock_qr: PivotedQr::pivoted(),
            kkt_qr: PivotedQr::default(),
            kkt_rhs: Vec::new(),
            active: Vec::new(),
            free: Vec::new(),
            lp: BoundedSimplex::default(),
            polish_qr: PivotedQr::pivoted(),
            polish: Vec::new(),
            polish_held: Vec::new(),
            closest: BoxLeastSquares::default(),
            solution: Solution {
                dq: DVector::zeros(0),
                tasks: Vec::new(),
                saturated: Vec::new(),
            },
        }
    }

    pub fn config(&self) -> &SolverConfig {
        &self.config
    }

    /// The last solve's answer (empty before the first).
    pub fn last(&self) -> &Solution {
        &self.solution
    }

    /// A solver whose buffers already fit `joints` joints, `tasks` tasks and tasks of up
    /// to `rows` rows, so that even the first solve does not allocate.
    pub fn with_capacity(config: SolverConfig, joints: usize, tasks: usize, rows: usize) -> Self {
        let mut s = Self::new(config);
        s.reserve(joints, tasks, rows);
        // One dry solve at full size grows every inner buffer.
        let j = DMatrix::from_fn(rows, joints, |i, k| if i == k { 1.0 } else { 0.0 });
        let dx = DVector::from_element(rows, 10.0);
        let lo = vec![-1.0; joints];
        let hi = vec![1.0; joints];
        let stack: Vec<Task> = (0..tasks).map(|_| Task::new(&j, &dx)).collect();
        let _ = s.solve(&stack, &lo, &hi);
        s
    }

    fn reserve(&mut self, n: usize, tasks: usize, rows: usize) {
        self.n = n;
        self.basis.reshape(n, n);
        self.jac.reshape(rows, n);
        self.z.reshape(n, n);
        self.a.reshape(rows, n);
        self.a0.reshape(rows, n);
        for v in [
            &mut self.dq,
            &mut self.va,
            &mut self.vb,
            &mut self.best,
            &mut self.trial,
            &mut self.hh,
            &mut self.tol,
            &mut self.zs,
            &mut self.wa,
            &mut self.wb,
        ] {
            ensure_len(v, n);
        }
        for v in [&mut self.dx, &mut self.bias, &mut self.t0, &mut self.c] {
            ensure_len(v, rows);
        }
        self.lsq.reserve(rows, n);
        self.lock_qr.reserve(n, rows);
        self.kkt_qr.reserve(n + 1, n + rows);
        ensure_len(&mut self.kkt_rhs, n + 1);
        reserve_total(&mut self.active, n);
        reserve_total(&mut self.free, n);
        self.lp.reserve(n + rows, n + 1);
        self.polish_qr.reserve(n + rows, n + rows);
        ensure_len(&mut self.polish, 3 * (n + rows) + n);
        if self.polish_held.len() < n {
            self.polish_held.resize(n, false);
        }
        self.closest.reserve(n + 1, n + 1, rows);
        if self.col_of.len() < n {
            self.col_of.resize(n, 0);
            self.joint_at.resize(n, 0);
        }
        if self.is_sat.len() < n {
            self.is_sat.resize(n, false);
        }
        reserve_total(&mut self.sat_joint, n);
        reserve_total(&mut self.sat_value, n);
        reserve_total(&mut self.achieved, tasks);
        reserve_total(&mut self.fallback, tasks);
        reserve_total(&mut self.lp_solved, tasks);
        reserve_total(&mut self.closest_scale, tasks);
        for v in [
            &mut self.ext_x0,
            &mut self.ext_lo,
            &mut self.ext_hi,
            &mut self.ext_tol,
        ] {
            ensure_len(v, n + 1);
        }
        reserve_total(&mut self.solution.tasks, tasks);
        reserve_total(&mut self.solution.saturated, n);
        if self.solution.dq.len() != n {
            self.solution.dq = DVector::zeros(n);
        }
    }

    /// Solves the stack for joint velocities inside [lo, hi] (one entry per joint).
    pub fn solve(&mut self, tasks: &[Task], lo: &[f64], hi: &[f64]) -> Result<&Solution, SnsError> {
        validate::validate(tasks, lo, hi)?;
        let n = lo.len();
        let rows = tasks.iter().map(|t| t.jacobian.nrows()).max().unwrap_or(0);
        self.reserve(n, tasks.len(), rows);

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
        for (k, task) in tasks.iter().enumerate() {
            self.closest_scale.push(0.0);
            let (scale, lp_solved, fallback) = self.solve_task(task, lo, hi, k + 1 == tasks.len());
            self.achieved.push(scale);
            self.lp_solved.push(lp_solved);
            self.fallback.push(fallback);
        }

        // Report from the final command, so every status describes what is sent. The
        // answer is inside the box up to rounding: the clamp only removes that rounding
        // (checked in debug builds on the unclamped answer, since a test of the clamped one
        // would prove nothing).
        for i in 0..n {
            let clamped = self.dq[i].clamp(lo[i], hi[i]);
            debug_assert!(
                !self.dq[i].is_finite() || (clamped - self.dq[i]).abs() <= self.tol[i],
                "joint {i}: answer {} outside [{}, {}] by more than {}",
                self.dq[i],
                lo[i],
                hi[i],
                self.tol[i]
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
        self.solution.tasks.clear();
        for (k, task) in tasks.iter().enumerate() {
            let scale = self.achieved[k].unwrap_or(self.closest_scale[k]);
            let j = &task.jacobian;
            let dx = &task.target;
            let mut residual = 0.0f64;
            let mut dx_max = 0.0f64;
            // J q̇ column by column (J is column-major): the row sums proceed side by side.
            let rows = j.nrows();
            self.c[..rows].fill(0.0);
            for (i, col) in j.column_iter().enumerate() {
                let qi = self.dq[i];
                for (acc, jri) in self.c[..rows].iter_mut().zip(col.iter()) {
                    *acc += jri * qi;
                }
            }
            for r in 0..rows {
                residual = residual.max((self.c[r] - scale * dx[r] - task.bias(r)).abs());
                dx_max = dx_max.max(dx[r].abs());
            }
            if !(residual.is_finite() && self.c[..rows].iter().all(|c| c.is_finite())) {
                return Err(SnsError::NonFiniteResidual { task: k });
            }
            let status = match self.achieved[k] {
                None => TaskStatus::Infeasible,
                Some(_) if residual > self.config.residual_tolerance * dx_max.max(1.0) => {
                    TaskStatus::Conflict
                }
                Some(s) if s >= 1.0 => TaskStatus::Met,
                Some(s) => TaskStatus::Scaled(s),
            };
            self.solution.tasks.push(TaskReport {
                status,
                scale,
                residual,
                lp_solved: self.lp_solved[k],
                exact_fallback: self.fallback[k],
            });
        }
        self.solution.saturated.clear();
        for i in 0..n {
            if (self.dq[i] - hi[i]).abs() <= self.tol[i]
                || (self.dq[i] - lo[i]).abs() <= self.tol[i]
            {
                self.solution.saturated.push(i);
            }
        }
        Ok(&self.solution)
    }
}
