//! The SNS saturation sequence of one level: solve in the free directions and, while the
//! answer leaves the box, fix the joint that limits its scale (or the one furthest out)
//! at its bound.

use super::level::Level;
use super::workspace::Workspace;
use super::{Scale, PIVOT_TOLERANCE};
use crate::dense::{make_householder, reflect_columns};

/// Where the saturation sequence ended: an answer inside the box at full scale, else the
/// best scale met (−1: none), and the task's rank at the start.
pub(super) struct Saturation {
    pub accepted: bool,
    pub best_s: f64,
    pub rank0: Option<usize>,
}

impl Workspace {
    /// The SNS saturation sequence: solve in the free directions, and while the answer
    /// leaves the box, fix the joint that limits its scale (or the one furthest out) at
    /// its bound. Leaves an accepted answer in `trial`, the best scaled one in `best`.
    pub(super) fn saturate(&mut self, level: &Level, lo: &[f64], hi: &[f64]) -> Saturation {
        let Level {
            m,
            r,
            permuted,
            damping,
            ..
        } = *level;
        self.sat_joint.clear();
        self.sat_value.clear();
        self.is_sat[..self.n].fill(false);
        let mut best_s = -1.0;
        let mut rank0 = None;
        let mut accepted = false;
        loop {
            let p = self.sat_joint.len();
            let f = r - p;
            self.saturated_coordinates(m, permuted);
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
            self.free_answer(p, r, permuted);
            if self.accept_if_inside(lo, hi) {
                accepted = true;
                break;
            }
            let Some((joint, bound)) = self.next_bound(lo, hi, &mut best_s) else {
                break;
            };
            if f == 0 || !self.fix(joint, bound, p, r, m, permuted) {
                break;
            }
        }
        Saturation {
            accepted,
            best_s,
            rank0,
        }
    }

    /// The saturated joints' coordinates z_s (from the lower-triangular system of their
    /// rows, or their values directly when the columns are permuted) and what they leave
    /// the task's rows to do, c = t0 − A_s z_s.
    fn saturated_coordinates(&mut self, m: usize, permuted: bool) {
        let p = self.sat_joint.len();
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
    }

    /// The answer in two parts, a = Z_f w_a (along the target) and b = q̇_prev + Z_s z_s +
    /// Z_f w_b, accumulated column by column so the n sums proceed side by side.
    fn free_answer(&mut self, p: usize, r: usize, permuted: bool) {
        let n = self.n;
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
    }

    /// The full answer a + b, kept in `trial` when it lies in the box (within tolerance).
    fn accept_if_inside(&mut self, lo: &[f64], hi: &[f64]) -> bool {
        let n = self.n;
        let inside = (0..n).all(|i| {
            let x = self.va[i] + self.vb[i];
            x >= lo[i] - self.tol[i] && x <= hi[i] + self.tol[i]
        });
        if inside {
            for i in 0..n {
                self.trial[i] = self.va[i] + self.vb[i];
            }
        }
        inside
    }

    /// The joint to saturate next and its bound: the one that limits the scale (the
    /// scaled answer kept in `best` when it scales further than `best_s`), or, when no
    /// scale fits, the one furthest out. `None`: nothing left to saturate.
    fn next_bound(&mut self, lo: &[f64], hi: &[f64], best_s: &mut f64) -> Option<(usize, f64)> {
        match self.scale(lo, hi) {
            Scale::Feasible { s, limiting } => {
                if s > *best_s {
                    *best_s = s;
                    for i in 0..self.n {
                        self.best[i] = self.vb[i] + s * self.va[i];
                    }
                }
                limiting
            }
            Scale::Infeasible => self.most_violated(lo, hi),
        }
    }

    /// Fixes `joint` at `bound`, the p-th saturated: its column moved to the front of the
    /// free ones (permuted), or the free columns reflected so that only the first of them
    /// moves it. False when the free space cannot move the joint at all.
    fn fix(
        &mut self,
        joint: usize,
        bound: f64,
        p: usize,
        r: usize,
        m: usize,
        permuted: bool,
    ) -> bool {
        if permuted {
            let (c, other) = (self.col_of[joint], self.joint_at[p]);
            for l in 0..m {
                let row = self.a.row_mut(l);
                row.swap(c, p);
            }
            self.joint_at.swap(c, p);
            self.col_of[joint] = p;
            self.col_of[other] = c;
        } else {
            let f = r - p;
            self.hh[..f].copy_from_slice(&self.z.row(joint)[p..r]);
            let (beta, alpha) = make_householder(&mut self.hh[..f]);
            if alpha.abs() <= PIVOT_TOLERANCE {
                return false;
            }
            reflect_columns(&mut self.z, p, &self.hh[..f], beta);
            reflect_columns(&mut self.a, p, &self.hh[..f], beta);
            self.z[(joint, p)] = alpha;
            for t in p + 1..r {
                self.z[(joint, t)] = 0.0;
            }
        }
        self.sat_joint.push(joint);
        self.sat_value.push(bound);
        self.is_sat[joint] = true;
        true
    }
}
