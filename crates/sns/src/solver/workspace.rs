//! The solver's per-call workspace: every buffer a solve writes, sized once for the
//! largest stack seen so that solving allocates nothing (the constant part, the
//! configuration, lives in `Solver`). Names follow the derivation in docs/SNS.md §2: a level
//! writes its candidate as q̇(s) = b + s·a, with a and b expressed in a working basis Z of
//! the free space, split into saturated and free coordinates.

use nalgebra::DVector;

use crate::box_lsq::BoxLeastSquares;
use crate::dense::{ensure_len, reserve_total, Mat, PivotedQr};
use crate::lp::BoundedSimplex;
use crate::lsq::DampedSolver;
use crate::Solution;

#[derive(Clone, Debug)]
pub(super) struct Workspace {
    /// Joints of the current solve.
    pub n: usize,

    // The stack so far.
    /// Orthonormal n×n basis; columns `locked..` span the null space of the tasks solved.
    pub basis: Mat,
    /// Columns of `basis` taken by the tasks solved (their rank).
    pub locked: usize,
    /// The command so far (rad/s, or rad/s² at acceleration level).
    pub dq: Vec<f64>,
    /// Per joint, how far outside the box still counts as inside (`BOX_TOLERANCE` × size).
    pub tol: Vec<f64>,

    // The level being solved (m task rows, r = n − locked free directions).
    /// The task's Jacobian (m×n), copied so that reflections never touch the caller's.
    pub jac: Mat,
    /// The task's target ẋ (m) and its unscaled bias (m; zero without one).
    pub dx: Vec<f64>,
    pub bias: Vec<f64>,
    /// The task's row weights in the closest command (m; 1 without).
    pub weight: Vec<f64>,
    /// Z: the level's working basis of the free space (n×r), reflected as joints saturate
    /// (unused for the primary task, whose basis stays a permutation of the identity).
    pub z: Mat,
    /// A = J Z (m×r), its columns permuted or reflected with Z's; `a0` is A before any
    /// saturation (the KKT certificate and the lock read it).
    pub a: Mat,
    pub a0: Mat,
    /// t0 = bias − J q̇_prev (m): what the level must add to the command above it.
    pub t0: Vec<f64>,
    /// t0 less the saturated coordinates' share (m), the right-hand side for b; after the
    /// solve, J q̇ of each task for its residual.
    pub c: Vec<f64>,
    /// Saturated coordinates (p): their values fixed by the saturated joints' bounds.
    pub zs: Vec<f64>,
    /// Free coordinates (r − p) of a (per unit scale) and of b.
    pub wa: Vec<f64>,
    pub wb: Vec<f64>,
    /// a and b in joint space (n): the candidate is b + s·a.
    pub va: Vec<f64>,
    pub vb: Vec<f64>,
    /// The best scaled candidate met so far in the saturation sequence (n).
    pub best: Vec<f64>,
    /// The level's answer before it is committed to `dq` (n).
    pub trial: Vec<f64>,
    /// A Householder vector (r − p) absorbing one saturation.
    pub hh: Vec<f64>,
    /// Saturated joints in the order saturated, and the bound each was fixed at.
    pub sat_joint: Vec<usize>,
    pub sat_value: Vec<f64>,
    pub is_sat: Vec<bool>,
    /// The primary task's permutation: joint i's column, and the joint at column c.
    pub col_of: Vec<usize>,
    pub joint_at: Vec<usize>,
    /// The factorization of the free columns of A (damped where singular).
    pub lsq: DampedSolver,

    // Per task of the stack.
    /// Scale reached (None: dropped), whether the LP supplied it, whether it was solved.
    pub achieved: Vec<Option<f64>>,
    pub fallback: Vec<bool>,
    pub lp_solved: Vec<bool>,
    /// The scale of the closest command on the task's ray when it was dropped.
    pub closest_scale: Vec<f64>,

    // Exactness checks (`certificate.rs`, `exact_lp.rs`) and the lock.
    /// Joints at a bound in the candidate: index and side (+1 upper, −1 lower, 0 both),
    /// and the joints that are not.
    pub active: Vec<(usize, f64)>,
    pub free: Vec<usize>,
    /// The KKT system and its right-hand side (then its solution: y and the multipliers).
    pub kkt_qr: PivotedQr,
    pub kkt_rhs: Vec<f64>,
    /// The exact LP of a level's scale.
    pub lp: BoundedSimplex,
    /// The LP answer's polish: normal equations on its equality rows, and room for the
    /// residual, the right-hand side, the multipliers and the candidate; joints held.
    pub polish_qr: PivotedQr,
    pub polish: Vec<f64>,
    pub polish_held: Vec<bool>,
    /// The QR of A0ᵀ that locks a solved task's directions.
    pub lock_qr: PivotedQr,

    // The closest command (`closest.rs`): bounded least squares over the free space, with
    // the ray's scale as one more variable, so the box and start have n + 1 entries.
    pub closest: BoxLeastSquares,
    pub ext_x0: Vec<f64>,
    pub ext_lo: Vec<f64>,
    pub ext_hi: Vec<f64>,
    pub ext_tol: Vec<f64>,

    /// The answer handed out.
    pub solution: Solution,
}

impl Workspace {
    pub fn new() -> Self {
        Self {
            n: 0,
            basis: Mat::default(),
            locked: 0,
            dq: Vec::new(),
            tol: Vec::new(),
            jac: Mat::default(),
            dx: Vec::new(),
            bias: Vec::new(),
            weight: Vec::new(),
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
            sat_joint: Vec::new(),
            sat_value: Vec::new(),
            is_sat: Vec::new(),
            col_of: Vec::new(),
            joint_at: Vec::new(),
            lsq: DampedSolver::default(),
            achieved: Vec::new(),
            fallback: Vec::new(),
            lp_solved: Vec::new(),
            closest_scale: Vec::new(),
            active: Vec::new(),
            free: Vec::new(),
            kkt_qr: PivotedQr::default(),
            kkt_rhs: Vec::new(),
            lp: BoundedSimplex::default(),
            polish_qr: PivotedQr::pivoted(),
            polish: Vec::new(),
            polish_held: Vec::new(),
            lock_qr: PivotedQr::pivoted(),
            closest: BoxLeastSquares::default(),
            ext_x0: Vec::new(),
            ext_lo: Vec::new(),
            ext_hi: Vec::new(),
            ext_tol: Vec::new(),
            solution: Solution {
                dq: DVector::zeros(0),
                tasks: Vec::new(),
                saturated: Vec::new(),
            },
        }
    }

    /// Grows every buffer to fit `n` joints, `tasks` tasks of up to `rows` rows (a no-op
    /// once they fit).
    pub fn reserve(&mut self, n: usize, tasks: usize, rows: usize) {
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
        for v in [
            &mut self.dx,
            &mut self.bias,
            &mut self.weight,
            &mut self.t0,
            &mut self.c,
        ] {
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
}
