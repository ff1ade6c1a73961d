//! One level of the stack: the SNS saturation sequence for a task in the null space of
//! those above, its scale, and the fallbacks when it ends short.

use super::workspace::Workspace;
use super::{
    Outcome, Scale, SolverConfig, Task, LEVEL_RANK_TOLERANCE, PIVOT_TOLERANCE,
    ROUNDING_BEFORE_CLAMP, SCALE_TOLERANCE, STILL_DIRECTION,
};
use crate::dense::{dot, make_householder, reflect_columns};
use crate::lsq::Damping;

/// A level as prepared: its rows m, free directions r, whether its working basis is a
/// permutation (the primary task), the damping of its factorization, and (after the
/// saturation sequence) whether it has full row rank in the free space.
#[derive(Clone, Copy)]
pub(super) struct Level {
    pub m: usize,
    pub r: usize,
    permuted: bool,
    damping: Damping,
    pub full_rank: bool,
    /// The closest command to the task's ray is already in `closest`, at this scale.
    pub closest_s: Option<f64>,
    /// The last task of the stack (no rest level below): its directions need no lock.
    last: bool,
}

/// Where the saturation sequence ended: an answer inside the box at full scale, else the
/// best scale met (−1: none), and the task's rank at the start.
struct Saturation {
    accepted: bool,
    best_s: f64,
    rank0: Option<usize>,
}

impl Workspace {
    /// One level of the stack, in four steps: prepare, saturate, make the scale exact,
    /// commit. `last`: no task or rest level follows.
    pub(super) fn solve_task(
        &mut self,
        config: &SolverConfig,
        task: &Task,
        lo: &[f64],
        hi: &[f64],
        last: bool,
    ) -> Outcome {
        let mut level = self.prepare(config, task);
        level.last = last;
        let sat = self.saturate(&level, lo, hi);
        level.full_rank = sat.rank0 == Some(level.m) && level.m <= level.r;
        let n = self.n;
        let scale = if sat.accepted {
            Some(1.0)
        } else if sat.best_s >= 0.0 {
            self.trial[..n].copy_from_slice(&self.best[..n]);
            Some(sat.best_s)
        } else {
            None
        };
        let proven = scale.is_none() && self.closest_off_the_ray(config, task, &mut level, lo, hi);
        let outcome = if proven {
            Outcome::PROVEN_DROPPED
        } else {
            self.make_exact(config, &level, scale, lo, hi)
        };
        self.commit(config, task, &level, outcome, lo, hi)
    }

    /// Copies the task in, and expresses it in the level's working basis (A = J Z) with
    /// its unscaled right-hand side t0 = bias − J q̇_prev.
    fn prepare(&mut self, config: &SolverConfig, task: &Task) -> Level {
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
            self.weight[l] = task.row_weight(l);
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
            threshold: config.damping_threshold,
            max: config.damping_max,
            rank_tol: LEVEL_RANK_TOLERANCE * jscale,
        };
        Level {
            m,
            r,
            permuted,
            damping,
            full_rank: false,
            closest_s: None,
            last: false,
        }
    }

    /// The SNS saturation sequence: solve in the free directions, and while the answer
    /// leaves the box, fix the joint that limits its scale (or the one furthest out) at
    /// its bound. Leaves an accepted answer in `trial`, the best scaled one in `best`.
    fn saturate(&mut self, level: &Level, lo: &[f64], hi: &[f64]) -> Saturation {
        let Level {
            m,
            r,
            permuted,
            damping,
            ..
        } = *level;
        let n = self.n;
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
            if alpha.abs() <= PIVOT_TOLERANCE {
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
        Saturation {
            accepted,
            best_s,
            rank0,
        }
    }

    /// Makes a short scale exact: kept when the KKT certificate proves it the largest,
    /// else the LP decides (and its answer, polished, replaces `trial` when it scales
    /// further).
    fn make_exact(
        &mut self,
        config: &SolverConfig,
        level: &Level,
        mut scale: Option<f64>,
        lo: &[f64],
        hi: &[f64],
    ) -> Outcome {
        let (n, m, r) = (self.n, level.m, level.r);
        let full_rank = level.full_rank;
        let mut fallback = false;
        let mut lp_solved = false;
        let certified = match scale {
            Some(s) if s < 1.0 && full_rank => self.certified_optimal(m, r, lo, hi),
            _ => false,
        };
        // Every level's scale is made exact. A task the greedy sequence drops goes to the
        // LP too, lower ones included: the sequence saturates the joint that limits the
        // scale first, which can leave the free joints unable to meet the task at any
        // scale where another set could (paper-velocity's tip, 42 periods "infeasible"
        // with joint 7 held at its acceleration window; `optimal_scale.rs`). An
        // uncertified scaled answer goes to the LP as well.
        let needs_lp = match scale {
            None => true,
            Some(s) => s < 1.0 && !certified,
        };
        if config.exact_scale && full_rank && needs_lp {
            lp_solved = true;
            if let Some(s_lp) = self.exact_scale(m, lo, hi) {
                let gains = scale.is_none_or(|s| s_lp > s + SCALE_TOLERANCE);
                if gains && self.lp_answer_is_well_conditioned(config, m, s_lp) {
                    for i in 0..n {
                        self.trial[i] = self.lp.x[i];
                    }
                    self.polish_lp(s_lp, lo, hi);
                    scale = Some(s_lp.min(1.0));
                    fallback = true;
                }
            }
        }
        Outcome {
            scale,
            lp_solved,
            lp_won: fallback,
        }
    }

    /// Commits the level's answer to the command: the closest command when the task
    /// slides or fits at no scale, else `trial` (clamped off its rounding); then locks
    /// the task's directions for the tasks below. Returns the outcome reported.
    fn commit(
        &mut self,
        config: &SolverConfig,
        task: &Task,
        level: &Level,
        outcome: Outcome,
        lo: &[f64],
        hi: &[f64],
    ) -> Outcome {
        let (n, m, r, damping, last) = (self.n, level.m, level.r, level.damping, level.last);
        let mut scale = outcome.scale;
        let reported = |scale| Outcome { scale, ..outcome };
        let slide = task.slide && scale.is_none_or(|s| s < 1.0);
        if slide || (scale.is_none() && config.closest_when_infeasible) {
            // Closest to the full target (sliding) or to the task's ray (perhaps already
            // solved for the proof that no scale fits).
            let s = match level.closest_s {
                Some(s) if !slide => s,
                _ => self.closest_command(m, r, slide, lo, hi),
            };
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
                return reported(Some(1.0));
            }
            let (worst, dx_max) = self.ray_residual(m, s, |i| self.dq[i]);
            let on_ray = worst <= config.residual_tolerance * dx_max.max(1.0);
            return reported(on_ray.then_some(s));
        }
        if let Some(s) = scale {
            for i in 0..n {
                let clamped = self.trial[i].clamp(lo[i], hi[i]);
                debug_assert!(
                    !self.trial[i].is_finite()
                        || (clamped - self.trial[i]).abs()
                            <= ROUNDING_BEFORE_CLAMP * (hi[i] - lo[i]).abs().max(1.0),
                    "level answer for joint {i}: {} outside [{}, {}] (scale {s})",
                    self.trial[i],
                    lo[i],
                    hi[i]
                );
                self.dq[i] = clamped;
            }
            if s >= 1.0 - SCALE_TOLERANCE {
                scale = Some(1.0);
            }
            if !last {
                self.lock(m, r, damping.rank_tol);
            }
        }
        reported(scale)
    }

    /// Largest s in [0, 1] keeping every free joint of b + s·a in its box.
    pub(super) fn scale(&self, lo: &[f64], hi: &[f64]) -> Scale {
        let mut s_max = 1.0f64;
        let mut s_min = 0.0f64;
        let mut limiting = None;
        for i in 0..self.n {
            if self.is_sat[i] {
                continue;
            }
            let (a, b) = (self.va[i], self.vb[i]);
            if a.abs() <= STILL_DIRECTION {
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
        if s_max < s_min - SCALE_TOLERANCE || s_max < -SCALE_TOLERANCE {
            return Scale::Infeasible;
        }
        let s = s_max.clamp(0.0, 1.0);
        // The window's tolerance is in units of scale: along a huge direction (a large
        // target through a near-singular task) it is far wider than the box's tolerance,
        // and an s inside it could leave a joint well outside its box (found by the
        // robustness test: 0.075 for a box [0.1, 0.2]). The answer must be in the box.
        let outside = (0..self.n).any(|i| {
            let x = self.vb[i] + s * self.va[i];
            !self.is_sat[i] && (x < lo[i] - self.tol[i] || x > hi[i] + self.tol[i])
        });
        if outside {
            return Scale::Infeasible;
        }
        Scale::Feasible { s, limiting }
    }

    /// The free joint of b furthest outside its box, with the bound it crosses.
    pub(super) fn most_violated(&self, lo: &[f64], hi: &[f64]) -> Option<(usize, f64)> {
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

    /// Locks the task's directions for the tasks below: N ← N Q with A0ᵀ P = Q R.
    pub(super) fn lock(&mut self, m: usize, r: usize, rank_tol: f64) {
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
