//! The command closest to a task's target or ray, inside the box and the tasks above
//! (`crate::box_lsq`), for a task that fits at no scale or slides.

use super::workspace::Workspace;
use super::SCALE_TOLERANCE;
use crate::dense::dot;

impl Workspace {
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
        let ls = &mut self.closest;
        ls.setup(vars, cols, m);
        ls.z.fill(0.0);
        for i in 0..n {
            for c in 0..r {
                ls.z[(i, c)] = self.basis[(i, self.locked + c)];
            }
        }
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
