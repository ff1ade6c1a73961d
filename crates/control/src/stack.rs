//! What both control levels share: the kinematic model and its workspace, the RCM and tip
//! tasks with their buffers (Jacobian, target, and the acceleration level's bias), the box
//! of the period, and the SNS solver sized for them.

use nalgebra::{DMatrix, DVector, Dim, Dyn, Matrix, StorageMut, Vector3};
use pivot_kinematics::{Chain, ChainData};
use pivot_sns::{JointLimits, Solver, SolverConfig};
use pivot_tasks::{RcmTask, TipTask};

use crate::tip_stop::StopCap;
use crate::{ControllerError, InsertionRange};

/// The link names the tasks use: shaft start, shaft end, tool tip.
pub(crate) struct Frames<'a> {
    pub shaft_start: &'a str,
    pub shaft_end: &'a str,
    pub tip: &'a str,
}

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
    pub boxes: PeriodBox,
}

impl TaskStack {
    /// `rcm_gains` are the velocity-level K_p, K_v (unused at acceleration level).
    pub fn new(
        chain: Chain,
        frames: Frames,
        rcm_gains: (f64, f64),
        translation_only: bool,
        tip_gain: f64,
        angular_weight_m: f64,
        solver: SolverConfig,
    ) -> Result<Self, ControllerError> {
        let n = chain.dof();
        let rcm = RcmTask::new(
            &chain,
            frames.shaft_start,
            frames.shaft_end,
            rcm_gains.0,
            rcm_gains.1,
        )?;
        let tip = TipTask::new(&chain, frames.tip, translation_only, tip_gain)?;
        let rows = tip.rows();
        Ok(Self {
            data: chain.new_data(),
            // Rows for the tip task, or for the on-path stop's n-row task.
            solver: Solver::with_capacity(solver, n, 2, rows.max(n)),
            j_rcm: DMatrix::zeros(2, n),
            x_rcm: DVector::zeros(2),
            b_rcm: DVector::zeros(2),
            j_tip: DMatrix::zeros(rows, n),
            x_tip: DVector::zeros(rows),
            b_tip: DVector::zeros(rows),
            w_tip: DVector::from_fn(rows, |l, _| if l < 3 { 1.0 } else { angular_weight_m }),
            boxes: PeriodBox {
                lo: vec![0.0; n],
                hi: vec![0.0; n],
            },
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
    /// The insertion range the tip command is shaped with at joint velocity `dq`: with the
    /// synchronized stop (`synchronized`), braked no harder than the joints can together
    /// along their motion ([`InsertionRange::within_joint_braking`]); else as configured.
    /// Needs the RCM task evaluated this period (its shaft-end Jacobian).
    pub fn insertion_shaping(
        &self,
        range: InsertionRange,
        synchronized: bool,
        axis: &Vector3<f64>,
        dq: &[f64],
        limits: &[JointLimits],
    ) -> InsertionRange {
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
    /// tip cannot (issue 12, case 703). `1 / w` undoes it.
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

/// The box of a period (joint velocities or accelerations).
#[derive(Debug)]
pub(crate) struct PeriodBox {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// Solves the stack in the box narrowed by `narrow` (the synchronized stop; `None`: the
/// hard box alone). The narrowed bounds are limits like the hard ones, above every task:
/// when they leave the RCM task short, it is reported short and the RCM watch stops the
/// arm while the motion can still stop together. Solving such a period in the hard box
/// instead (as pivot did until 2026-12-18) kept the RCM for that period at the cost of
/// the stop: in large random family case 404 (seed 1200) 360 periods of it let a joint
/// run on towards its limit alone, the RCM was lost anyway, and in the stop that followed
/// the model RCM error reached 17.6 mm and the insertion left its range by 20 mm; reported
/// at once, the stop ends at 0.25 mm.
pub(crate) fn solve_narrowed<'s>(
    solver: &'s mut Solver,
    tasks: &[pivot_sns::Task],
    b: &mut PeriodBox,
    narrow: Option<impl FnOnce(&mut [f64], &mut [f64])>,
) -> Result<&'s pivot_sns::Solution, pivot_sns::SnsError> {
    if let Some(narrow) = narrow {
        narrow(&mut b.lo, &mut b.hi);
    }
    solver.solve(tasks, &b.lo, &b.hi)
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
