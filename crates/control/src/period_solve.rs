//! How a period's stack is solved, at either level: the RCM first, the insertion range
//! held like a joint limit, the tip in what is left.
//!
//! 1. The stack (RCM, tip) in the box narrowed by the synchronized stop.
//! 2. Where the narrowed bounds leave the RCM task short, again in the hard box with the
//!    tip's commanded part at zero: the synchronized stop exists to keep the tip on its
//!    path and must never be what makes the RCM short, so the tip gives way (scale 0: at
//!    velocity level it is brought to rest, at acceleration level braked at its gain)
//!    and every joint stays free to hold the port.
//! 3. When the answer moves the insertion depth faster than its braking envelope allows
//!    (`InsertionHold`), once more with the insertion rate pinned to the envelope's edge
//!    as a level between the RCM and the tip. The tip rows do not hold the depth on their
//!    own: with a wristed instrument the tip can stay still while the shaft slides, and
//!    a scaled-down tip task leaves the joints that slide it to saturation and the null
//!    space.

use nalgebra::Vector3;
use pivot_sns::{Rest, SnsError, Task, TaskReport, TaskStatus};
use pivot_tasks::RcmState;

use crate::stack::TaskStack;
use crate::InsertionRange;

/// The insertion rate the answer must keep: g·x within [lo, hi], with x the solved
/// variable (q̇ in m/s, or q̈ in m/s² at acceleration level) and g the insertion row along
/// `axis` (the unit shaft axis, base frame).
#[derive(Clone, Copy, Debug)]
pub(crate) struct InsertionHold {
    pub axis: Vector3<f64>,
    pub lo: f64,
    pub hi: f64,
}

impl InsertionHold {
    /// At velocity level: q̇ keeps the insertion rate inside `range`'s envelope at the
    /// depth of `rcm`.
    pub fn velocity(range: &InsertionRange, rcm: &RcmState, period_s: f64) -> Self {
        let (lo, hi) = range.rate_bounds(rcm.depth, period_s);
        Self {
            axis: rcm.axis,
            lo,
            hi,
        }
    }

    /// At acceleration level: q̈ brings the insertion rate `rate_m_s` (of the commanded
    /// velocity) inside the envelope by the period's end.
    pub fn acceleration(
        range: &InsertionRange,
        rcm: &RcmState,
        period_s: f64,
        rate_m_s: f64,
    ) -> Self {
        let (lo, hi) = range.rate_bounds(rcm.depth, period_s);
        Self {
            axis: rcm.axis,
            lo: (lo - rate_m_s) / period_s,
            hi: (hi - rate_m_s) / period_s,
        }
    }
}

/// What the solve had to do beyond the plain stack.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Solved {
    /// Step 2: the tip gave way to the RCM.
    pub tip_gave_way: bool,
    /// Step 3: the insertion rate was pinned to its envelope.
    pub insertion_held: bool,
}

impl Solved {
    /// The factor the tip's report is restated with: the stopping cap's `command_factor`,
    /// or 0 when the tip gave way (its commanded part was zero).
    pub fn tip_factor(&self, command_factor: f64) -> f64 {
        if self.tip_gave_way {
            0.0
        } else {
            command_factor
        }
    }
}

/// How far (in the solved variable's unit) g·x may pass the hold before it is pinned.
const HOLD_SLACK: f64 = 1e-12;

/// Which form the tasks take: biased (acceleration level, J q̈ = s ẍ + b) or not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Form {
    Velocity,
    Acceleration,
}

impl TaskStack {
    /// Solves the period in `self.boxes` (the hard box), narrowed by `narrow` when given,
    /// as the module says. Writes the RCM's and the tip's reports (in that order) into
    /// `reports`; the answer is `self.solver.last().dq`.
    pub(crate) fn solve_period(
        &mut self,
        form: Form,
        slide: bool,
        narrow: Option<impl FnOnce(&mut [f64], &mut [f64])>,
        hold: Option<InsertionHold>,
        reports: &mut Vec<TaskReport>,
    ) -> Result<Solved, SnsError> {
        let mut solved = Solved::default();
        let narrowed = narrow.is_some();
        self.boxes.keep_hard();
        if let Some(narrow) = narrow {
            narrow(&mut self.boxes.lo, &mut self.boxes.hi);
        }
        self.solve_levels(form, slide, false)?;
        if narrowed && self.solver.last().tasks[0].status != TaskStatus::Met {
            self.boxes.restore_hard();
            self.x_tip.fill(0.0);
            self.solve_levels(form, slide, false)?;
            solved.tip_gave_way = true;
        }
        if let Some(h) = hold {
            self.rcm.insertion_row(&h.axis, &mut self.j_ins);
            let rate = self
                .rcm
                .insertion_rate(&h.axis, self.solver.last().dq.as_slice());
            if rate > h.hi + HOLD_SLACK || rate < h.lo - HOLD_SLACK {
                self.x_ins[0] = rate.clamp(h.lo, h.hi.max(h.lo));
                self.solve_levels(form, slide, true)?;
                solved.insertion_held = true;
            }
        }
        let tasks = &self.solver.last().tasks;
        reports.clear();
        reports.push(tasks[0]);
        reports.push(tasks[tasks.len() - 1]);
        Ok(solved)
    }

    /// One solve of (RCM, [insertion,] tip) in the current box.
    fn solve_levels(&mut self, form: Form, slide: bool, insertion: bool) -> Result<(), SnsError> {
        let biased = |j, x, b| match form {
            Form::Velocity => Task::new(j, x),
            Form::Acceleration => Task::with_bias(j, x, b),
        };
        let rcm = biased(&self.j_rcm, &self.x_rcm, &self.b_rcm);
        let tip = biased(&self.j_tip, &self.x_tip, &self.b_tip)
            .weighed(&self.w_tip)
            .sliding(slide);
        let (lo, hi) = (&self.boxes.lo, &self.boxes.hi);
        let rest = self
            .rest_target
            .as_ref()
            .map(|d| Rest::new(d, &self.rest_weights));
        if insertion {
            let ins = Task::new(&self.j_ins, &self.x_ins);
            self.solver
                .solve_resting(&[rcm, ins, tip], rest.as_ref(), lo, hi)?;
        } else {
            self.solver
                .solve_resting(&[rcm, tip], rest.as_ref(), lo, hi)?;
        }
        Ok(())
    }

    /// The RCM task's shortfall from its full target for the answer `x` (m/s, or m/s² at
    /// acceleration level): |J x − b − ẋ|, the rate at which the lateral error can grow
    /// beyond what the task asks while it stays short.
    pub(crate) fn rcm_shortfall(&self, x: &[f64]) -> f64 {
        (0..self.j_rcm.nrows())
            .map(|r| {
                let jx: f64 = (0..x.len()).map(|c| self.j_rcm[(r, c)] * x[c]).sum();
                (jx - self.b_rcm[r] - self.x_rcm[r]).powi(2)
            })
            .sum::<f64>()
            .sqrt()
    }
}
