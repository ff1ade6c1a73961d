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

use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView};

use crate::box_lsq::BoxLeastSquares;
use crate::dense::{
    dot, ensure_len, make_householder, reflect_columns, reserve_total, Mat, PivotedQr,
};
use crate::lp::{BoundedSimplex, LpOutcome};
use crate::lsq::{DampedSolver, Damping};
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

/// Numerical settings of the solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverConfig {
    /// ε: singular values of a task (in the null space of those above) below this are
    /// damped. In the Jacobian's units (m/rad, 1).
    pub damping_threshold: f64,
    /// λ_max: the damping reached as a singular value goes to zero.
    pub max_damping: f64,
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
            max_damping: 1e-2,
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
        validate(tasks, lo, hi)?;
        let n = lo.len();
        let rows = tasks.iter().map(|t| t.jacobian.nrows()).max().unwrap_or(0);
        self.reserve(n, tasks.len(), rows);

        self.basis.reshape(n, n);
        self.basis.fill(0.0);
        for i in 0..n {
            self.basis[(i, i)] = 1.0;
            // Start from the smallest motion the box allows (zero when it contains zero).
            self.dq[i] = 0.0f64.clamp(lo[i], hi[i]);
            self.tol[i] = 1e-11 * lo[i].abs().max(hi[i].abs()).max(1.0);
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

        // Report from the final command, so every status describes what is sent.
        for i in 0..n {
            self.dq[i] = self.dq[i].clamp(lo[i], hi[i]);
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

    /// One level of the stack. Returns the achieved scale (None: dropped), whether the
    /// exact LP was solved, and whether it supplied the scale.
    fn solve_task(
        &mut self,
        task: &Task,
        lo: &[f64],
        hi: &[f64],
        last: bool,
    ) -> (Option<f64>, bool, bool) {
        let n = self.n;
        let m = task.jacobian.nrows();
        let r = n - self.locked;
        self.jac.reshape(m, n);
        let mut jscale = 1.0f64;
        for l in 0..m {
            for i in 0..n {
                let v = task.jacobian[(l, i)];
                self.jac[(l, i)] = v;
                jscale = jscale.max(v.abs());
            }
            self.dx[l] = task.target[l];
            self.bias[l] = task.bias(l);
        }
        // The primary task's working basis is the identity, and saturations keep it a
        // permutation (a saturated joint's column is swapped to the front instead of
        // reflected), so it is tracked as one: `col_of[i]` is joint i's column.
        let permuted = self.locked == 0;
        self.a.reshape(m, r);
        if permuted {
            for i in 0..n {
                self.col_of[i] = i;
                self.joint_at[i] = i;
            }
            for l in 0..m {
                self.a.row_mut(l).copy_from_slice(self.jac.row(l));
            }
        } else {
            self.z.reshape(n, r);
            for i in 0..n {
                for c in 0..r {
                    self.z[(i, c)] = self.basis[(i, self.locked + c)];
                }
            }
            // A = J Z, a row of J times the rows of Z: r sums side by side.
            for l in 0..m {
                let out = self.a.row_mut(l);
                out.fill(0.0);
                for i in 0..n {
                    let jli = self.jac[(l, i)];
                    for (o, zic) in out.iter_mut().zip(self.z.row(i)) {
                        *o += jli * zic;
                    }
                }
            }
        }
        for l in 0..m {
            self.t0[l] = self.bias[l] - dot(self.jac.row(l), &self.dq[..n]);
        }
        self.a0.copy_from(&self.a);
        let damping = Damping {
            threshold: self.config.damping_threshold,
            max: self.config.max_damping,
            rank_tol: 1e-10 * jscale,
        };

        self.sat_joint.clear();
        self.sat_value.clear();
        self.is_sat[..n].fill(false);
        let mut best_s = -1.0;
        let mut rank0 = None;
        let mut accepted = false;
        loop {
            let p = self.sat_joint.len();
            let f = r - p;
            // Saturated coordinates: the lower-triangular system of the saturated rows.
            for q in 0..p {
                let j = self.sat_joint[q];
                let mut s = self.sat_value[q] - self.dq[j];
                if !permuted {
                    for t in 0..q {
                        s -= self.z[(j, t)] * self.zs[t];
                    }
                    s /= self.z[(j, q)];
                }
                self.zs[q] = s;
            }
            for l in 0..m {
                self.c[l] = self.t0[l] - (0..p).map(|t| self.a[(l, t)] * self.zs[t]).sum::<f64>();
            }
            // Once the task is known to have full rank, a rank drop is all a failed
            // Cholesky can tell, so the SVD is skipped.
            let full_rank_only = rank0 == Some(m);
            self.lsq.factor(&self.a, p, f, damping, full_rank_only);
            match rank0 {
                None => rank0 = Some(self.lsq.rank),
                // Saturation cost the task a direction: no further saturation can help.
                Some(r0) if self.lsq.rank < r0 => break,
                _ => {}
            }
            self.lsq.solve(&self.a, p, &self.dx[..m], &mut self.wa[..f]);
            self.lsq.solve(&self.a, p, &self.c[..m], &mut self.wb[..f]);
            // a = Z_f w_a, b = q̇_prev + Z_s z_s + Z_f w_b, accumulated column by column so
            // the n sums proceed side by side.
            if permuted {
                for i in 0..n {
                    let c = self.col_of[i];
                    let (wa, wb) = if c < p {
                        (0.0, self.zs[c])
                    } else {
                        (self.wa[c - p], self.wb[c - p])
                    };
                    self.va[i] = wa;
                    self.vb[i] = self.dq[i] + wb;
                }
            } else {
                self.va[..n].fill(0.0);
                self.vb[..n].copy_from_slice(&self.dq[..n]);
            }
            for t in 0..if permuted { 0 } else { r } {
                let (wa, wb) = if t < p {
                    (0.0, self.zs[t])
                } else {
                    (self.wa[t - p], self.wb[t - p])
                };
                for i in 0..n {
                    let z = self.z[(i, t)];
                    self.va[i] += z * wa;
                    self.vb[i] += z * wb;
                }
            }
            if (0..n).all(|i| {
                let x = self.va[i] + self.vb[i];
                x >= lo[i] - self.tol[i] && x <= hi[i] + self.tol[i]
            }) {
                for i in 0..n {
                    self.trial[i] = self.va[i] + self.vb[i];
                }
                accepted = true;
                break;
            }
            let (joint, bound) = match self.scale(lo, hi) {
                Scale::Feasible { s, limiting } => {
                    if s > best_s {
                        best_s = s;
                        for i in 0..n {
                            self.best[i] = self.vb[i] + s * self.va[i];
                        }
                    }
                    match limiting {
                        Some(l) => l,
                        None => break,
                    }
                }
                Scale::Infeasible => match self.most_violated(lo, hi) {
                    Some(l) => l,
                    None => break,
                },
            };
            if f == 0 {
                break;
            }
            if permuted {
                // Swap the joint's column to the front of the free ones.
                let (c, other) = (self.col_of[joint], self.joint_at[p]);
                for l in 0..m {
                    let row = self.a.row_mut(l);
                    row.swap(c, p);
                }
                self.joint_at.swap(c, p);
                self.col_of[joint] = p;
                self.col_of[other] = c;
                self.sat_joint.push(joint);
                self.sat_value.push(bound);
                self.is_sat[joint] = true;
                continue;
            }
            // Absorb q̇_joint = bound: reflect the free columns so that only the first of
            // them moves this joint.
            self.hh[..f].copy_from_slice(&self.z.row(joint)[p..r]);
            let (beta, alpha) = make_householder(&mut self.hh[..f]);
            if alpha.abs() <= 1e-12 {
                break; // the free space cannot move this joint at all
            }
            reflect_columns(&mut self.z, p, &self.hh[..f], beta);
            reflect_columns(&mut self.a, p, &self.hh[..f], beta);
            self.z[(joint, p)] = alpha;
            for t in p + 1..r {
                self.z[(joint, t)] = 0.0;
            }
            self.sat_joint.push(joint);
            self.sat_value.push(bound);
            self.is_sat[joint] = true;
        }

        let mut scale = if accepted {
            Some(1.0)
        } else if best_s >= 0.0 {
            self.trial[..n].copy_from_slice(&self.best[..n]);
            Some(best_s)
        } else {
            None
        };
        let full_rank = rank0 == Some(m) && m <= r;
        let mut fallback = false;
        let mut lp_solved = false;
        let certified = match scale {
            Some(s) if s < 1.0 && full_rank => self.certified_optimal(m, r, lo, hi),
            _ => false,
        };
        // The primary task's scale is always made exact. Below it, confirming that no
        // scale fits costs a full LP phase 1 and is common, so a lower task the greedy
        // drops stays dropped; an uncertified scaled answer still goes to the LP.
        let primary = self.locked == 0;
        let needs_lp = match scale {
            None => primary,
            Some(s) => s < 1.0 && !certified,
        };
        if self.config.exact_scale && full_rank && needs_lp {
            lp_solved = true;
            if let Some(s_lp) = self.exact_scale(m, lo, hi) {
                if scale.is_none_or(|s| s_lp > s + 1e-12) {
                    for i in 0..n {
                        self.trial[i] = self.lp.x[i];
                    }
                    scale = Some(s_lp.min(1.0));
                    fallback = true;
                }
            }
        }
        let slide = task.slide && scale.is_none_or(|s| s < 1.0);
        if slide || (scale.is_none() && self.config.closest_when_infeasible) {
            // Closest to the full target (sliding) or to the task's ray.
            let s = self.closest_command(m, r, slide, lo, hi);
            if let Some(last) = self.closest_scale.last_mut() {
                *last = s;
            }
            for i in 0..n {
                self.dq[i] = self.closest.x[i];
            }
            if !last {
                self.lock(m, r, damping.rank_tol);
            }
            // A sliding task is reported against its full target (met or in conflict).
            // A dropped one whose closest command lands on its ray did fit at that scale
            // after all (the greedy sequence missed it; lower tasks get no LP): it is
            // reported scaled. Otherwise it stays dropped, with its residual.
            if slide {
                return (Some(1.0), lp_solved, fallback);
            }
            let mut worst = 0.0f64;
            let mut dx_max = 0.0f64;
            for l in 0..m {
                let v = dot(self.jac.row(l), &self.dq[..n]) - s * self.dx[l] - self.bias[l];
                worst = worst.max(v.abs());
                dx_max = dx_max.max(self.dx[l].abs());
            }
            let on_ray = worst <= self.config.residual_tolerance * dx_max.max(1.0);
            return (on_ray.then_some(s), lp_solved, fallback);
        }
        if let Some(s) = scale {
            for i in 0..n {
                self.dq[i] = self.trial[i].clamp(lo[i], hi[i]);
            }
            if s >= 1.0 - 1e-12 {
                scale = Some(1.0);
            }
            if !last {
                self.lock(m, r, damping.rank_tol);
            }
        }
        (scale, lp_solved, fallback)
    }

    /// The bounded least-squares command inside the tasks above, from the current q̇:
    /// J q̇ as close as the box allows to bias + target (`full`), or to the task's ray
    /// bias + s·target with s ∈ [0, 1] a further unknown (the command closest to the task's
    /// direction, at whatever scale fits best). Returns s.
    fn closest_command(&mut self, m: usize, r: usize, full: bool, lo: &[f64], hi: &[f64]) -> f64 {
        let n = self.n;
        // The ray's scale is one more variable, bounded to [0, 1], with its own column.
        let (vars, cols) = if full { (n, r) } else { (n + 1, r + 1) };
        let ls = &mut self.closest;
        ls.setup(vars, cols, m);
        ls.z.fill(0.0);
        for i in 0..n {
            for c in 0..r {
                ls.z[(i, c)] = self.basis[(i, self.locked + c)];
            }
        }
        for l in 0..m {
            for c in 0..r {
                ls.a[(l, c)] = (0..n).map(|i| self.jac[(l, i)] * ls.z[(i, c)]).sum();
            }
            let target = if full { self.dx[l] } else { 0.0 };
            ls.c[l] = target + self.bias[l] - dot(self.jac.row(l), &self.dq[..n]);
        }
        let (x0, elo, ehi, etol) = (
            &mut self.ext_x0,
            &mut self.ext_lo,
            &mut self.ext_hi,
            &mut self.ext_tol,
        );
        x0[..n].copy_from_slice(&self.dq[..n]);
        elo[..n].copy_from_slice(lo);
        ehi[..n].copy_from_slice(hi);
        etol[..n].copy_from_slice(&self.tol[..n]);
        if !full {
            ls.z[(n, r)] = 1.0;
            for l in 0..m {
                ls.a[(l, r)] = -self.dx[l];
            }
            (x0[n], elo[n], ehi[n], etol[n]) = (0.0, 0.0, 1.0, 1e-12);
        }
        ls.solve(&x0[..vars], &elo[..vars], &ehi[..vars], &etol[..vars]);
        if full {
            1.0
        } else {
            ls.x[n]
        }
    }

    /// Largest s in [0, 1] keeping every free joint of b + s·a in its box.
    fn scale(&self, lo: &[f64], hi: &[f64]) -> Scale {
        let mut s_max = 1.0f64;
        let mut s_min = 0.0f64;
        let mut limiting = None;
        for i in 0..self.n {
            if self.is_sat[i] {
                continue;
            }
            let (a, b) = (self.va[i], self.vb[i]);
            if a.abs() <= 1e-15 {
                if b < lo[i] - self.tol[i] || b > hi[i] + self.tol[i] {
                    return Scale::Infeasible;
                }
                continue;
            }
            let inv = 1.0 / a;
            let (up, low, bound) = if a > 0.0 {
                ((hi[i] - b) * inv, (lo[i] - b) * inv, hi[i])
            } else {
                ((lo[i] - b) * inv, (hi[i] - b) * inv, lo[i])
            };
            if up < s_max {
                s_max = up;
                limiting = Some((i, bound));
            }
            s_min = s_min.max(low);
        }
        if s_max < s_min - 1e-12 || s_max < -1e-12 {
            return Scale::Infeasible;
        }
        Scale::Feasible {
            s: s_max.clamp(0.0, 1.0),
            limiting,
        }
    }

    /// The free joint of b furthest outside its box, with the bound it crosses.
    fn most_violated(&self, lo: &[f64], hi: &[f64]) -> Option<(usize, f64)> {
        let mut worst = None;
        let mut worst_by = 0.0;
        for i in 0..self.n {
            if self.is_sat[i] {
                continue;
            }
            let b = self.vb[i];
            let (by, bound) = if b < lo[i] {
                (lo[i] - b, lo[i])
            } else {
                (b - hi[i], hi[i])
            };
            if by > worst_by + self.tol[i] {
                worst_by = by;
                worst = Some((i, bound));
            }
        }
        worst
    }

    /// Whether the candidate in `trial` provably has the largest feasible scale: a KKT
    /// certificate of the LP "max s: J q̇ = s ẋ, q̇ − q̇_prev ∈ span N, lo ≤ q̇ ≤ hi".
    ///
    /// The candidate is optimal iff some y ∈ ℝᵐ and multipliers μ on the joints at a bound
    /// satisfy Nᵀ (Jᵀ y − Σ μᵢ eᵢ) = 0 and ẋᵀ y = 1, with μᵢ ≥ 0 at an upper and ≤ 0 at a
    /// lower bound: then any feasible direction that raised s would make yᵀ J δ both
    /// positive and non-positive. At a non-degenerate vertex the system is square; when it
    /// is singular (a degenerate vertex) no certificate is claimed and the LP decides.
    fn certified_optimal(&mut self, m: usize, r: usize, lo: &[f64], hi: &[f64]) -> bool {
        let n = self.n;
        self.active.clear();
        for i in 0..n {
            let x = self.trial[i];
            let at_hi = (x - hi[i]).abs() <= self.tol[i];
            let at_lo = (x - lo[i]).abs() <= self.tol[i];
            match (at_lo, at_hi) {
                (true, true) => self.active.push((i, 0.0)),
                (false, true) => self.active.push((i, 1.0)),
                (true, false) => self.active.push((i, -1.0)),
                (false, false) => {}
            }
        }
        if self.locked == 0 {
            return self.certified_primary(m);
        }
        let unknowns = m + self.active.len();
        let equations = r + 1;
        if unknowns > equations {
            return false;
        }
        let (a0, basis, locked, active, dx) =
            (&self.a0, &self.basis, self.locked, &self.active, &self.dx);
        self.kkt_qr.factor(
            equations,
            unknowns,
            |row, col| match (row < r, col < m) {
                (true, true) => a0[(col, row)],
                (true, false) => -basis[(active[col - m].0, locked + row)],
                (false, true) => dx[col],
                (false, false) => 0.0,
            },
            1e-9,
        );
        if self.kkt_qr.rank < unknowns {
            return false;
        }
        let b = &mut self.kkt_rhs;
        b[..equations].fill(0.0);
        b[r] = 1.0;
        if !self.kkt_qr.solve_consistent(&mut b[..equations], 1e-9) {
            return false;
        }
        let scale = b[..unknowns].iter().fold(1.0f64, |acc, v| acc.max(v.abs()));
        (0..unknowns).all(|k| {
            let col = self.kkt_qr.perm[k];
            col < m || self.active[col - m].1 * b[k] >= -1e-9 * scale
        })
    }

    /// The KKT check of [`Solver::certified_optimal`] for the primary task, where N = I:
    /// the free joints' rows give J_Fᵀ y = 0, and each active joint's multiplier is
    /// μᵢ = (Jᵀ y)ᵢ, so only y (m unknowns) is solved for, from |F| + 1 equations.
    fn certified_primary(&mut self, m: usize) -> bool {
        let n = self.n;
        // Free joints are those not in `active` (ascending in both).
        self.free.clear();
        let mut next_active = 0;
        for i in 0..n {
            if next_active < self.active.len() && self.active[next_active].0 == i {
                next_active += 1;
            } else {
                self.free.push(i);
            }
        }
        let equations = self.free.len() + 1;
        if equations < m {
            return false;
        }
        let (jac, free, dx) = (&self.jac, &self.free, &self.dx);
        self.kkt_qr.pivoting = false;
        self.kkt_qr.factor(
            equations,
            m,
            |row, col| {
                if row < free.len() {
                    jac[(col, free[row])]
                } else {
                    dx[col]
                }
            },
            1e-9,
        );
        if self.kkt_qr.rank < m {
            return false;
        }
        let b = &mut self.kkt_rhs;
        b[..equations].fill(0.0);
        b[equations - 1] = 1.0;
        if !self.kkt_qr.solve_consistent(&mut b[..equations], 1e-9) {
            return false;
        }
        let y = &b[..m];
        let mut scale = 1.0f64;
        for &(i, _) in &self.active {
            scale = scale.max((0..m).map(|l| self.jac[(l, i)] * y[l]).sum::<f64>().abs());
        }
        self.active.iter().all(|&(i, side)| {
            let mu: f64 = (0..m).map(|l| self.jac[(l, i)] * y[l]).sum();
            side * mu >= -1e-9 * scale
        })
    }

    /// The exact LP: max s subject to J q̇ − s ẋ = bias, Bᵀ q̇ = Bᵀ q̇_prev (higher tasks
    /// unchanged; B spans their rows), lo ≤ q̇ ≤ hi, 0 ≤ s ≤ 1.
    fn exact_scale(&mut self, m: usize, lo: &[f64], hi: &[f64]) -> Option<f64> {
        let n = self.n;
        let locked = self.locked;
        let rows = locked + m;
        self.lp.reset(rows, n + 1);
        for c in 0..locked {
            let mut f = 0.0;
            for i in 0..n {
                let b = self.basis[(i, c)];
                self.lp.e[(c, i)] = b;
                f += b * self.dq[i];
            }
            self.lp.e[(c, n)] = 0.0;
            self.lp.f[c] = f;
        }
        for l in 0..m {
            for i in 0..n {
                self.lp.e[(locked + l, i)] = self.jac[(l, i)];
            }
            self.lp.e[(locked + l, n)] = -self.dx[l];
            self.lp.f[locked + l] = self.bias[l];
        }
        self.lp.lower[..n].copy_from_slice(lo);
        self.lp.upper[..n].copy_from_slice(hi);
        self.lp.lower[n] = 0.0;
        self.lp.upper[n] = 1.0;
        match self.lp.maximize(n, &self.trial[..n]) {
            LpOutcome::Optimal => Some(self.lp.x[n]),
            LpOutcome::Infeasible | LpOutcome::Stalled => None,
        }
    }

    /// Locks the task's directions for the tasks below: N ← N Q with A0ᵀ P = Q R.
    fn lock(&mut self, m: usize, r: usize, rank_tol: f64) {
        if r == 0 || m == 0 {
            return;
        }
        let a0 = &self.a0;
        self.lock_qr.factor(r, m, |i, l| a0[(l, i)], rank_tol);
        let rank = self.lock_qr.rank;
        if rank == 0 {
            return;
        }
        for i in 0..self.n {
            let row = &mut self.basis.row_mut(i)[self.locked..self.locked + r];
            self.lock_qr.apply_qt(row);
        }
        self.locked += rank;
    }
}

fn validate(tasks: &[Task], lo: &[f64], hi: &[f64]) -> Result<(), SnsError> {
    if lo.len() != hi.len() {
        return Err(SnsError::BoxLength {
            lo: lo.len(),
            hi: hi.len(),
        });
    }
    let n = lo.len();
    if n == 0 {
        return Err(SnsError::NoJoints);
    }
    for joint in 0..n {
        for value in [lo[joint], hi[joint]] {
            if !value.is_finite() {
                return Err(SnsError::NonFiniteBox { joint, value });
            }
        }
        if lo[joint] > hi[joint] {
            return Err(SnsError::BoxCrossed {
                joint,
                lo: lo[joint],
                hi: hi[joint],
            });
        }
    }
    for (k, t) in tasks.iter().enumerate() {
        let (rows, cols) = t.jacobian.shape();
        let bias_ok = t.bias.as_ref().is_none_or(|b| b.len() == rows);
        if cols != n || rows != t.target.len() || rows == 0 || !bias_ok {
            return Err(SnsError::TaskShape {
                task: k,
                rows,
                cols,
                target: t.target.len(),
                joints: n,
            });
        }
        for row in 0..rows {
            for col in 0..cols {
                let value = t.jacobian[(row, col)];
                if !value.is_finite() {
                    return Err(SnsError::NonFiniteJacobian {
                        task: k,
                        row,
                        col,
                        value,
                    });
                }
            }
            let value = if t.target[row].is_finite() {
                t.bias(row)
            } else {
                t.target[row]
            };
            if !value.is_finite() {
                return Err(SnsError::NonFiniteTarget {
                    task: k,
                    row,
                    value,
                });
            }
        }
    }
    Ok(())
}
