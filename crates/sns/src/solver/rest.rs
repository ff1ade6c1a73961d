//! The level below every task: the motion the stack's remaining freedom is pulled towards
//! (zero joint speed at velocity level, decaying speed at acceleration level), so that
//! motion no task asks for decays instead of wandering into a limit.

use nalgebra::{DVector, DVectorView};

use super::workspace::Workspace;

/// The rest level: pull each joint i towards `target[i]`, its distance from it weighed
/// by `weights[i]` (e.g. 1 / speed limit: motion is paid for in shares of a joint's limit).
/// Solved only in the null space of every task, as near the target as the box allows: no
/// task's answer changes.
#[derive(Clone, Copy, Debug)]
pub struct Rest<'a> {
    pub target: DVectorView<'a, f64>,
    pub weights: DVectorView<'a, f64>,
}

impl<'a> Rest<'a> {
    pub fn new(target: &'a DVector<f64>, weights: &'a DVector<f64>) -> Self {
        Self {
            target: target.as_view(),
            weights: weights.as_view(),
        }
    }
}

/// The most active-set steps the rest level takes in one solve: every step moves the
/// answer nearer the rest inside the box, and the next period goes on from there, so a
/// few bound changes a period are enough and keep the level cheap.
const REST_STEPS: usize = 3;

impl Workspace {
    /// Moves the answer to the point of the tasks' solution set (inside the box) nearest
    /// the rest in its weights: min |W (q̇ + Z w − d)| with lo ≤ q̇ + Z w ≤ hi, Z the
    /// free space's basis. The bounded least squares of the closest command
    /// (`crate::box_lsq`), started at the answer so far, for at most `REST_STEPS` steps.
    pub(super) fn pull_to_rest(&mut self, rest: &Rest, lo: &[f64], hi: &[f64]) {
        let n = self.n;
        let r = n - self.locked;
        if r == 0 {
            return;
        }
        self.closest.setup(n, r, n);
        self.load_free_basis(r);
        let ls = &mut self.closest;
        for i in 0..n {
            let w = rest.weights[i];
            for c in 0..r {
                ls.a[(i, c)] = w * ls.z[(i, c)];
            }
            ls.c[i] = w * (rest.target[i] - self.dq[i]);
        }
        self.ext_x0[..n].copy_from_slice(&self.dq[..n]);
        ls.solve_within(&self.ext_x0[..n], lo, hi, &self.tol[..n], REST_STEPS);
        self.dq[..n].copy_from_slice(&ls.x[..n]);
    }
}
