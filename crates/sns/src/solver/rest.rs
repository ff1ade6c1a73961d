//! The level below every task: the motion the stack's remaining freedom is pulled towards
//! (zero joint speed at velocity level, decaying speed at acceleration level), so that
//! motion no task asks for decays instead of wandering into a limit.

use nalgebra::{DMatrix, DVector, DVectorView};

use super::workspace::Workspace;
use super::{SolverConfig, Task};

/// The rest level: pull each joint i towards `target[i]`, its distance from it weighed
/// by `weights[i]` (e.g. 1 / speed limit: motion is paid for in shares of a joint's limit).
/// Solved only in the null space of every task, as far towards the target as the box
/// allows: no task's answer changes.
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

/// The rest level's task buffers: W, W (d − q̇) and W q̇ for the answer q̇ so far.
#[derive(Clone, Debug)]
pub(super) struct RestBuffers {
    jacobian: DMatrix<f64>,
    target: DVector<f64>,
    bias: DVector<f64>,
}

impl RestBuffers {
    pub fn new() -> Self {
        Self {
            jacobian: DMatrix::zeros(0, 0),
            target: DVector::zeros(0),
            bias: DVector::zeros(0),
        }
    }

    pub fn reserve(&mut self, n: usize) {
        if self.target.len() != n {
            self.jacobian = DMatrix::zeros(n, n);
            self.target = DVector::zeros(n);
            self.bias = DVector::zeros(n);
        }
    }

    /// Moves the answer in `ws` towards `rest` in the free space the tasks left: the task
    /// W x = s·W (d − q̇) + W q̇, whose scale s is the share of the way taken. No exact
    /// scale and no closest command: when the box allows no share, the answer stays.
    pub fn pull(
        &mut self,
        ws: &mut Workspace,
        config: &SolverConfig,
        rest: &Rest,
        lo: &[f64],
        hi: &[f64],
    ) {
        let n = ws.n;
        if ws.locked >= n {
            return;
        }
        self.reserve(n);
        for i in 0..n {
            let w = rest.weights[i];
            self.jacobian[(i, i)] = w;
            self.target[i] = w * (rest.target[i] - ws.dq[i]);
            self.bias[i] = w * ws.dq[i];
        }
        let plain = SolverConfig {
            exact_scale: false,
            closest_when_infeasible: false,
            ..*config
        };
        let task = Task::with_bias(&self.jacobian, &self.target, &self.bias);
        ws.resting = true;
        ws.solve_task(&plain, &task, lo, hi, true);
        ws.resting = false;
    }
}
