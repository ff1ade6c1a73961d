//! One level of the stack: the SNS saturation sequence for a task in the null space of
//! those above, its scale, and the fallbacks when it ends short.

use super::workspace::Workspace;
use super::{
    Outcome, Scale, SolverConfig, Task, LEVEL_RANK_TOLERANCE, ROUNDING_BEFORE_CLAMP,
    SCALE_TOLERANCE, STILL_DIRECTION,
};
use crate::dense::dot;
use crate::lsq::Damping;

/// A level as prepared: its rows m, free directions r, whether its working basis is a
/// permutation (the primary task), the damping of its factorization, and (after the
/// saturation sequence) whether it has full row rank in the free space.
#[derive(Clone, Copy)]
pub(super) struct Level {
    pub m: usize,
    pub r: usize,
    pub permuted: bool,
    pub damping: Damping,
    pub full_rank: bool,
    /// The closest command to the task's ray is already in `closest`, at this scale.
    pub closest_s: Option<f64>,
    /// The last task of the stack (no rest level below): its directions need no lock.
    last: bool,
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
