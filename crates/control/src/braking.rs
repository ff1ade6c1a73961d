//! Braking at acceleration level: the on-path stop's box and target, and what a braking
//! period reports for the tip it no longer tracks.

use nalgebra::{DMatrix, DVector};
use pivot_sns::synchronized;
use pivot_sns::{
    joint_acceleration_bounds, AccelerationBoxConfig, AccelerationBoxKind, JointLimits, TaskReport,
    TaskStatus, TriggerPoints,
};

/// The box and target of the on-path stop (see [`EstopKind::OnPath`](crate::EstopKind::OnPath)): the common rate
/// r = minᵢ Aᵢ/|q̇ᵢ| (capped so that one period reaches rest), the target q̈ = −r q̇, and
/// around it the acceleration each joint has left, Aᵢ − r|q̇ᵢ|, for the RCM (never so much
/// that a joint speeds up or turns back).
///
/// `lo`/`hi` come in as the extended box. A joint whose share of the stop ends before its
/// limit (it travels |q̇ᵢ| (T + 1/(2r)), as in `pivot_sns::synchronized::stop_bound`) does not
/// need its trigger-point braking: its box is the original one (speed, one-period
/// position, ±Aᵢ). A joint whose share would overshoot keeps the extended box. The stop's
/// window is then intersected where it overlaps; where it does not, the box wins.
pub(crate) fn on_path_stop_box(
    limits: &[JointLimits],
    q: &[f64],
    dq: &[f64],
    period_s: f64,
    lo: &mut [f64],
    hi: &mut [f64],
    target: &mut DVector<f64>,
) {
    // Rest in one period at most; r = 1/τ of the synchronized stop.
    let rate = 1.0 / synchronized::stop_time(limits, dq).max(period_s);
    let original = AccelerationBoxConfig {
        period_s,
        kind: AccelerationBoxKind::Original,
    };
    let no_trigger = TriggerPoints {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        speed: f64::INFINITY,
    };
    for i in 0..dq.len() {
        let l = &limits[i];
        let room = synchronized::room(l, q[i], dq[i]);
        let travel = dq[i].abs() * (period_s + 0.5 / rate);
        if travel <= room {
            let b = joint_acceleration_bounds(l, &no_trigger, q[i], dq[i], &original);
            let a = l.acceleration_max;
            let (blo, bhi) = (b.min.clamp(-a, a), b.max.clamp(-a, a));
            if blo <= bhi {
                (lo[i], hi[i]) = (blo, bhi);
            }
        }
        let brake = -rate * dq[i];
        let margin = (l.acceleration_max - rate * dq[i].abs()).max(0.0);
        // Within the margin, but never speeding the joint up or reversing it: the next
        // speed lies between rest and the present one.
        let (to_rest, keep) = if dq[i] >= 0.0 {
            (-dq[i] / period_s, 0.0)
        } else {
            (0.0, -dq[i] / period_s)
        };
        let (a, b) = ((brake - margin).max(to_rest), (brake + margin).min(keep));
        target[i] = brake.clamp(lo[i], hi[i]);
        if a <= hi[i] && b >= lo[i] {
            lo[i] = lo[i].max(a);
            hi[i] = hi[i].min(b);
        } else if b < lo[i] {
            // The window misses the box (by rounding, for the joint that sets the stop
            // time): the box's nearest point, never a free joint that may speed up.
            hi[i] = lo[i];
        } else {
            lo[i] = hi[i];
        }
    }
}

/// The tip task's report for a braking period: not tracked (infeasible, scale 0), with the
/// residual the sent command leaves against its scale-0 target.
pub(crate) fn abandoned(j: &DMatrix<f64>, bias: &DVector<f64>, ddq: &[f64]) -> TaskReport {
    let mut residual = 0.0f64;
    for r in 0..j.nrows() {
        let v: f64 = (0..ddq.len()).map(|c| j[(r, c)] * ddq[c]).sum();
        residual = residual.max((v - bias[r]).abs());
    }
    TaskReport {
        status: TaskStatus::Infeasible,
        scale: 0.0,
        residual,
        lp_solved: false,
        exact_fallback: false,
    }
}
