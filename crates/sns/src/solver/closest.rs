//! The command closest to a task's target or ray, inside the box and the tasks above
//! (`crate::box_lsq`), for a task that fits at no scale or slides.

use super::level::Level;
use super::workspace::Workspace;
use super::{SolverConfig, Task, OFF_RAY_PROOF, SCALE_TOLERANCE};
use crate::dense::dot;

impl Workspace {
    /// For a task the greedy sequence drops (and the LP would be asked about): its closest
    /// command to the ray first, kept for `commit`. When that optimum stays clearly off the
    /// ray, no scale fits — what the LP would prove, for the price of the answer needed
    /// anyway. Returns whether that proof holds.
    pub(super) fn closest_off_the_ray(
        &mut self,
        config: &SolverConfig,
        task: &Task,
        level: &mut Level,
        lo: &[f64],
        hi: &[f64],
    ) -> bool {
        if task.slide || !config.closest_when_infeasible || !config.exact_scale || !level.full_rank
        {
            return false;
        }
        let s = self.closest_command(level.m, level.r, false, lo, hi);
        level.closest_s = Some(s);
        if !self.closest.converged {
            return false;
        }
        let (worst, dx_max) = self.ray_residual(level.m, s, |i| self.closest.x[i]);
        worst > OFF_RAY_PROOF * dx_max.max(1.0)
    }

    /// The largest |J x − s ẋ − bias| over the level's rows for the command x(i), and the
    /// largest |ẋ|.
    pub(super) fn ray_residual(&self, m: usize, s: f64, x: impl Fn(usize) -> f64) -> (f64, f64) {
        let n = self.n;
        let (mut worst, mut dx_max) = (0.0f64, 0.0f64);
        for l in 0..m {
            let jx: f64 = (0..n).map(|i| self.jac[(l, i)] * x(i)).sum();
            worst = worst.max((jx - s * self.dx[l] - self.bias[l]).abs());
            dx_max = dx_max.max(self.dx[l].abs());
        }
        (worst, dx_max)
    }

    /// Copies the free space's basis (columns `locked..locked + r` of the stack's basis)
    /// into the closest command's Z, the first n rows and r columns.
    pub(super) fn load_free_basis(&mut self, r: usize) {
        for i in 0..self.n {
            for c in 0..r {
                self.closest.z[(i, c)] = self.basis[(i, self.locked + c)];
            }
        }
    }

    /// The bounded least-squares command inside the tasks above, from the current q̇:
    /// J q̇ as close as the box allows to bias + target (`full`), or to the task's ray
    /// bias + s·target with s ∈ [0, 1] a further unknown (the command closest to the task's
    /// direction, at whatever scale fits best). Returns s.
    pub(super) fn closest_command(
        &mut self,
        m: usize,
        r: usize,
        full: bool,
        lo: &[f64],
        hi: &[f64],
    ) -> f64 {
        let n = self.n;
        // The ray's scale is one more variable, bounded to [0, 1], with its own column.
        let (vars, cols) = if full { (n, r) } else { (n + 1, r + 1) };
        self.closest.setup(vars, cols, m);
        self.closest.z.fill(0.0);
        self.load_free_basis(r);
        let ls = &mut self.closest;
        // Row l measured in the task's weight w_l (`Task::row_weights`).
        for l in 0..m {
            let w = self.weight[l];
            for c in 0..r {
                ls.a[(l, c)] = w * (0..n).map(|i| self.jac[(l, i)] * ls.z[(i, c)]).sum::<f64>();
            }
            let target = if full { self.dx[l] } else { 0.0 };
            ls.c[l] = w * (target + self.bias[l] - dot(self.jac.row(l), &self.dq[..n]));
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
                ls.a[(l, r)] = -self.weight[l] * self.dx[l];
            }
            (x0[n], elo[n], ehi[n], etol[n]) = (0.0, 0.0, 1.0, SCALE_TOLERANCE);
        }
        ls.solve(&x0[..vars], &elo[..vars], &ehi[..vars], &etol[..vars]);
        if full {
            1.0
        } else {
            ls.x[n]
        }
    }
}
