//! What both control levels share: the kinematic model and its workspace, the RCM and tip
//! tasks with their buffers (Jacobian, target, and the acceleration level's bias), the box
//! of the period, and the SNS solver sized for them.

use nalgebra::{DMatrix, DVector, Dim, Dyn, Matrix, StorageMut, Vector3};
use pivot_kinematics::{Chain, ChainData};
use pivot_sns::{synchronized, JointLimits, Solver, SolverConfig};
use pivot_tasks::{RcmTask, TipTask};

use crate::tip_stop::StopCap;
use crate::{ControllerConfig, ControllerError, InsertionRange, Level};

#[derive(Debug)]
pub(crate) struct TaskStack {
    pub chain: Chain,
    pub data: ChainData,
    pub rcm: RcmTask,
    pub tip: TipTask,
    pub solver: Solver,
    pub j_rcm: DMatrix<f64>,
    pub x_rcm: DVector<f64>,
    pub b_rcm: DVector<f64>,
    pub j_tip: DMatrix<f64>,
    pub x_tip: DVector<f64>,
    pub b_tip: DVector<f64>,
    /// The tip rows' weights in the closest command: 1 for linear, the angular weight
    /// (m) for angular rows (`ControllerConfig::tip_angular_weight_m`).
    pub w_tip: DVector<f64>,
    /// The insertion row (1 × n) and its target, for a period whose insertion rate is
    /// pinned to the range's envelope (`period_solve.rs`).
    pub j_ins: DMatrix<f64>,
    pub x_ins: DVector<f64>,
    /// The null-space damping level below the tip (`None`: off): each joint pulled
    /// towards `rest_target` (rad/s, or rad/s² at acceleration level), weighed by
    /// `rest_weights` (see [`rest_weights`]).
    pub rest_target: Option<DVector<f64>>,
    /// Each joint's weight far from its limits ([`rest_weights`]), and this period's
    /// ([`TaskStack::weigh_rest`]).
    pub rest_base: DVector<f64>,
    pub rest_weights: DVector<f64>,
    pub boxes: PeriodBox,
    /// The acceleration level's on-path stop as a task: J = I, target −r q̇.
    pub j_stop: DMatrix<f64>,
    pub x_stop: DVector<f64>,
}

/// The damping level's weights far from the position limits: joint i's motion counts in
/// shares of its limit `limit(i)` (its speed limit at velocity level, its acceleration
/// limit at acceleration level), normalized so the smallest weight is 1 (the level's
/// singular values then stay at 1 or more, clear of the solver's damping) and held to
/// `REST_MAX_FACTOR` (a limit of 1e308 beside one of 0.1 must not make a weight infinite).
pub(crate) fn rest_weights(
    limits: &[JointLimits],
    limit: impl Fn(&JointLimits) -> f64,
) -> DVector<f64> {
    let largest = limits.iter().map(&limit).fold(0.0f64, f64::max);
    let weight = |l: &JointLimits| (largest / limit(l)).min(REST_MAX_FACTOR);
    DVector::from_iterator(limits.len(), limits.iter().map(weight))
}

/// The share of the way to its position limit a joint needs to stop at which its damping
/// weight has doubled: from there the freedom the tasks leave hands its motion to the
/// other joints, gradually, before its box has to brake it alone.
const REST_KNEE: f64 = 0.05;
/// The largest factor between two joints' base weights, and the largest a joint's weight
/// grows by near its limit.
const REST_MAX_FACTOR: f64 = 1e3;

impl TaskStack {
    /// Turns the damping level on: the rest starts at zero (velocity level: least speed;
    /// the acceleration level sets it each period) and `base` holds the joints' weights
    /// far from their limits ([`rest_weights`]).
    pub fn damp_null_space(&mut self, base: DVector<f64>) {
        self.rest_target = Some(DVector::zeros(base.len()));
        self.rest_base = base;
    }

    /// This period's damping weights at the commanded state `(q, dq)`: the base weight
    /// times 1 + (ρ / `REST_KNEE`)², ρ the joint's stopping distance at its acceleration
    /// limit over its distance to the position limit it moves towards.
    pub fn weigh_rest(&mut self, limits: &[JointLimits], q: &[f64], dq: &[f64]) {
        for (i, l) in limits.iter().enumerate() {
            let v = dq[i];
            let stop = v * v / (2.0 * l.acceleration_max);
            let rho = if stop > 0.0 {
                stop / synchronized::room(l, q[i], v).max(f64::MIN_POSITIVE)
            } else {
                0.0
            };
            let factor = (1.0 + (rho / REST_KNEE).powi(2)).min(REST_MAX_FACTOR);
            self.rest_weights[i] = self.rest_base[i] * factor;
        }
    }
}

impl TaskStack {
    /// The tasks on `config`'s frames (the RCM task with the velocity level's gains, unused
    /// at acceleration level), and every buffer a period writes.
    pub fn new(
        chain: Chain,
        config: &ControllerConfig,
        solver: SolverConfig,
    ) -> Result<Self, ControllerError> {
        let n = chain.dof();
        let (kp, kv) = match config.level {
            Level::Velocity => (config.rcm_kp, config.rcm_kv),
            Level::Acceleration => (0.0, 0.0),
        };
        let rcm = RcmTask::new(&chain, &config.shaft_start, &config.shaft_end, kp, kv)?;
        let tip = TipTask::new(
            &chain,
            &config.tip,
            config.translation_only,
            config.tip_gain,
        )?;
        let rows = tip.rows();
        let angular_weight_m = config.tip_angular_weight_m;
        Ok(Self {
            data: chain.new_data(),
            // Rows for the tip task, or for the on-path stop's n-row task; three levels
            // while the insertion rate is pinned.
            solver: Solver::with_capacity(solver, n, 3, rows.max(n)),
            j_rcm: DMatrix::zeros(2, n),
            x_rcm: DVector::zeros(2),
            b_rcm: DVector::zeros(2),
            j_tip: DMatrix::zeros(rows, n),
            x_tip: DVector::zeros(rows),
            b_tip: DVector::zeros(rows),
            w_tip: DVector::from_fn(rows, |l, _| if l < 3 { 1.0 } else { angular_weight_m }),
            j_ins: DMatrix::zeros(1, n),
            x_ins: DVector::zeros(1),
            rest_target: None,
            rest_base: DVector::from_element(n, 1.0),
            rest_weights: DVector::from_element(n, 1.0),
            boxes: PeriodBox::new(n),
            j_stop: DMatrix::identity(n, n),
            x_stop: DVector::zeros(n),
            chain,
            rcm,
            tip,
        })
    }
}

/// How much more the tip task's insertion component weighs while the insertion range
/// binds (see [`TaskStack::weigh_insertion`]).
pub(crate) const INSERTION_WEIGHT: f64 = 100.0;

impl TaskStack {
    /// The insertion range the tip command is shaped with, and the answer held to, at
    /// joint velocity `dq`: braked no harder than half of what the joints can give the
    /// insertion ([`InsertionRange::within_joint_authority`]) and, with the synchronized
    /// stop (`synchronized`), than the joints can together along their motion
    /// ([`InsertionRange::within_joint_braking`]). Needs the RCM task evaluated this
    /// period (its shaft-end Jacobian).
    pub fn insertion_shaping(
        &mut self,
        range: InsertionRange,
        synchronized: bool,
        axis: &Vector3<f64>,
        dq: &[f64],
        limits: &[JointLimits],
    ) -> InsertionRange {
        self.rcm.insertion_row(axis, &mut self.j_ins);
        let authority_m_s2: f64 = limits
            .iter()
            .enumerate()
            .map(|(c, l)| self.j_ins[(0, c)].abs() * l.acceleration_max)
            .sum();
        let range = range.within_joint_authority(authority_m_s2);
        if synchronized {
            range.within_joint_braking(self.rcm.insertion_rate(axis, dq), dq, limits)
        } else {
            range
        }
    }

    /// Keeps the tip's stopping distance within `cap_m` (m; 0: no cap) from the commanded
    /// joint state `(q, dq)` (see [`StopCap::of_period`]): scales the tip target by the
    /// command factor and returns the cap, whose horizon the synchronized bounds take. The
    /// tip task must be evaluated this period, its target the commanded part alone.
    pub fn cap_tip_stop(
        &mut self,
        limits: &[JointLimits],
        (q, dq): (&[f64], &[f64]),
        period_s: f64,
        commanded_m_s: f64,
        cap_m: f64,
    ) -> StopCap {
        // The command's tip speed at this configuration sets the stop time allowed.
        let speed = self.tip.achieved(dq).fixed_rows::<3>(0).norm();
        let cap = StopCap::of_period(limits, q, dq, period_s, speed, commanded_m_s, cap_m);
        if cap.command_factor < 1.0 {
            self.x_tip *= cap.command_factor;
        }
        cap
    }

    /// Weighs the insertion component (along the unit shaft axis `axis`, base frame) of
    /// the tip task's linear rows by `w`: Jacobian, target and bias become W·(J, ẋ, b)
    /// with W = I + (w − 1) a aᵀ. W is invertible, so a tip task that is met or scaled is
    /// solved as before; a command closest to one that fits at no scale (or sliding) keeps
    /// the insertion w times nearer its command, so the insertion range holds when the
    /// tip cannot. `1 / w` undoes it.
    pub fn weigh_insertion(&mut self, axis: &Vector3<f64>, w: f64) {
        weigh_rows(&mut self.j_tip, axis, w);
        weigh_rows(&mut self.x_tip, axis, w);
        weigh_rows(&mut self.b_tip, axis, w);
    }
}

/// Rows 0..3 of `m`, column by column, multiplied by I + (w − 1) a aᵀ.
fn weigh_rows<C: Dim, S: StorageMut<f64, Dyn, C>>(
    m: &mut Matrix<f64, Dyn, C, S>,
    axis: &Vector3<f64>,
    w: f64,
) {
    for c in 0..m.ncols() {
        let d: f64 = (0..3).map(|k| axis[k] * m[(k, c)]).sum();
        for k in 0..3 {
            m[(k, c)] += (w - 1.0) * d * axis[k];
        }
    }
}

/// The box of a period (joint velocities or accelerations), and a copy of the hard box
/// while `lo`/`hi` hold the synchronized stop's narrower one.
#[derive(Debug)]
pub(crate) struct PeriodBox {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    hard_lo: Vec<f64>,
    hard_hi: Vec<f64>,
}

impl PeriodBox {
    fn new(n: usize) -> Self {
        Self {
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            hard_lo: vec![0.0; n],
            hard_hi: vec![0.0; n],
        }
    }

    /// Keeps the box as it is now (the hard one) for [`restore_hard`](Self::restore_hard).
    pub fn keep_hard(&mut self) {
        self.hard_lo.copy_from_slice(&self.lo);
        self.hard_hi.copy_from_slice(&self.hi);
    }

    pub fn restore_hard(&mut self) {
        self.lo.copy_from_slice(&self.hard_lo);
        self.hi.copy_from_slice(&self.hard_hi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// W = I + (w − 1) a aᵀ scales the component along a by w and leaves the rest (and
    /// rows 3..) alone; 1/w undoes it.
    #[test]
    fn weighing_the_insertion_rows_scales_the_axis_component_only() {
        let axis = Vector3::new(0.0, 0.6, 0.8);
        let m0 = DMatrix::from_fn(6, 4, |r, c| (r as f64 + 1.0) * 0.3 - c as f64 * 0.7);
        let mut m = m0.clone();
        weigh_rows(&mut m, &axis, 100.0);
        for c in 0..4 {
            let before = m0.fixed_view::<3, 1>(0, c).into_owned();
            let after = m.fixed_view::<3, 1>(0, c).into_owned();
            let along = |v: &Vector3<f64>| v.dot(&axis);
            assert!((along(&after) - 100.0 * along(&before)).abs() < 1e-12);
            let across = |v: &Vector3<f64>| v - axis * v.dot(&axis);
            assert!((across(&after) - across(&before)).norm() < 1e-12);
            for r in 3..6 {
                assert_eq!(m[(r, c)], m0[(r, c)]);
            }
        }
        weigh_rows(&mut m, &axis, 1.0 / 100.0);
        assert!((m - m0).abs().max() < 1e-12);
    }
}
