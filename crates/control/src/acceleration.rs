//! The acceleration-level controller of the paper's Section III (docs/SNS.md §4–5): the
//! acceleration box (original or extended) at the commanded state, the RCM and tip tasks
//! as time derivatives of the velocity tasks (with their −J̇ q̇ bias), SNS at acceleration
//! level, the software e-stop when the RCM task is infeasible, and exact integration of
//! the command.

use nalgebra::{DMatrix, DVector, Point3, Vector6};
use pivot_kinematics::Chain;
use pivot_sns::synchronized;
use pivot_sns::{
    acceleration_box, AccelerationBoxConfig, AccelerationBoxKind, JointLimits, SolverConfig, Task,
    TaskReport, TaskStatus, TriggerPoints,
};
use pivot_tasks::{RcmAccelerationGains, RcmState};

/// The longest tip lag 1/K_a counted ahead along the shaft (s).
const MAX_LAG_S: f64 = 1e3;
/// How far (m/s) the insertion speed may pass the range's envelope, while the tasks fall
/// short, before it counts as a runaway: the tip's lag behind its command, not a drive.
const RUNAWAY_SLACK_M_S: f64 = 0.01;

pub use crate::acceleration_policy::{EstopKind, VelocityFeedback};
use crate::braking::{abandoned, on_path_stop_box};
use crate::controller::{check_finite, check_inputs, shape_insertion, start_within, TipInfeasible};
use crate::period_solve::{Form, InsertionHold};
use crate::stack::{rest_weights, Frames, TaskStack, INSERTION_WEIGHT};
use crate::tip_stop::{restated, StopCap};
use crate::{ControllerError, InsertionRange, RcmOutlook};

/// Acceleration-level settings (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct AccelerationConfig {
    /// Control period T (s).
    pub period_s: f64,
    /// RCM task: ẍ = K_p [i m]ᵀ e − K_d J q̇.
    pub rcm: RcmAccelerationGains,
    /// K'_p: input twist to tip twist, eq. (4).
    pub tip_gain: f64,
    /// K_a (1/s): the commanded tip acceleration is K'_p d(input)/dt plus K_a times the
    /// twist gap K'_p input − J q̇.
    pub tip_accel_gain: f64,
    pub translation_only: bool,
    /// See [`crate::ControllerConfig::tip_angular_weight_m`].
    pub tip_angular_weight_m: f64,
    /// See [`crate::ControllerConfig::tip_stop_distance_m`] (with the synchronized stop).
    pub tip_stop_distance_m: f64,
    pub box_kind: AccelerationBoxKind,
    /// Look-ahead window m (periods; 0 = off): before a period's command is accepted, the
    /// controller is run m periods ahead on a copy of its state with the input held; if
    /// that foresees an e-stop or a tip scale dropping and recovering, the robot is held
    /// (braked to rest) this period instead (paper Sec. III-D).
    pub look_ahead: usize,
    /// How the software e-stop (and a look-ahead hold) brakes.
    pub estop: EstopKind,
    /// Keep the motion stoppable with every joint braking together before any position
    /// limit (the synchronized stop), so the tip is scaled down early instead of single
    /// joints reaching their trigger points alone.
    pub synchronized_stop: bool,
    /// What the tip does when its full command cannot be realized.
    pub tip_infeasible: TipInfeasible,
    /// Which joint velocity q̇ the tasks' feedback reads (the tip's twist gap, the RCM's
    /// damping).
    pub velocity_feedback: VelocityFeedback,
    /// See [`crate::ControllerConfig::null_space_damping_per_s`].
    pub null_space_damping_per_s: f64,
    pub solver: SolverConfig,
    /// Keep the port on the shaft: limits on the insertion depth (`None`: unlimited).
    pub insertion: Option<InsertionRange>,
    pub shaft_start: String,
    pub shaft_end: String,
    pub tip: String,
}

/// What one period decided; borrowed from the controller until the next step.
#[derive(Debug)]
pub struct AccelerationStepReport<'a> {
    /// Commanded acceleration (rad/s²), and the velocity and position it integrates into.
    pub ddq: &'a [f64],
    pub dq: &'a [f64],
    pub q_command: &'a [f64],
    /// The acceleration box in force.
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    pub crossed: usize,
    pub tasks: &'a [TaskReport],
    pub saturated: &'a [usize],
    pub rcm: RcmState,
    /// The RCM task was infeasible: every joint brakes as hard as its box allows.
    pub estop: bool,
    /// The look-ahead foresaw scale oscillation: the robot is held (braked to rest).
    pub held: bool,
    /// The twist asked of the tip: K'_p × the input, before the insertion range shapes
    /// it; angular part zero when only the translation is tracked (base frame).
    pub tip_command: Vector6<f64>,
    /// The twist the command gives the tip, J_tip(q measured) q̇ command, with q̇ command
    /// the velocity this period's acceleration reaches (base frame): the same meaning as
    /// at velocity level.
    pub tip_twist: Vector6<f64>,
    /// The insertion range held back the insertion part of the input this period.
    pub insertion_limited: bool,
    /// The RCM task's shortfall (m/s²) and the error it could lead to within a stop.
    pub rcm_outlook: RcmOutlook,
}

#[derive(Debug)]
pub struct AccelerationController {
    stack: TaskStack,
    limits: Vec<JointLimits>,
    triggers: Vec<TriggerPoints>,
    config: AccelerationConfig,
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
    /// The previous period's input, for the feed-forward of its rate of change.
    input_prev: Vector6<f64>,
    started: bool,
    /// Asked from outside (an RCM loss): brake to rest every period from now on.
    stopping: bool,
    /// The look-ahead's copy (allocated at set-up; it never looks ahead itself), and the
    /// readings it is fed.
    shadow: Option<Box<AccelerationController>>,
    look_q: Vec<f64>,
    look_dq: Vec<f64>,
    /// The tip task slides when it cannot be met ([`TipInfeasible::Closest`]).
    slide: bool,
    /// The on-path stop as a task: J = I, target −r q̇.
    j_stop: DMatrix<f64>,
    x_stop: DVector<f64>,
    /// The task reports of what was sent (the stop's RCM report during an e-stop).
    reports: Vec<TaskReport>,
}

impl AccelerationController {
    pub fn new(
        chain: Chain,
        limits: Vec<JointLimits>,
        config: AccelerationConfig,
    ) -> Result<Self, ControllerError> {
        let n = chain.dof();
        crate::controller::check_limits(&chain, &limits)?;
        config.validate()?;
        let frames = Frames {
            shaft_start: &config.shaft_start,
            shaft_end: &config.shaft_end,
            tip: &config.tip,
        };
        // The velocity-level RCM gains are not used here: the acceleration ones are in
        // `config`.
        let (solver, slide) = config.tip_infeasible.apply(config.solver);
        let mut stack = TaskStack::new(
            chain.clone(),
            frames,
            (0.0, 0.0),
            config.translation_only,
            config.tip_gain,
            config.tip_angular_weight_m,
            solver,
        )?;
        if config.null_space_damping_per_s > 0.0 {
            stack.damp_null_space(rest_weights(&limits, |l| l.acceleration_max));
        }
        let triggers = limits
            .iter()
            .map(|l| TriggerPoints::new(l, config.period_s))
            .collect();
        let shadow = if config.look_ahead > 0 {
            let inner = AccelerationConfig {
                look_ahead: 0,
                ..config.clone()
            };
            Some(Box::new(Self::new(chain, limits.clone(), inner)?))
        } else {
            None
        };
        Ok(Self {
            stack,
            shadow,
            look_q: vec![0.0; n],
            look_dq: vec![0.0; n],
            q: vec![0.0; n],
            dq: vec![0.0; n],
            ddq: vec![0.0; n],
            input_prev: Vector6::zeros(),
            started: false,
            stopping: false,
            slide,
            j_stop: DMatrix::identity(n, n),
            x_stop: DVector::zeros(n),
            reports: Vec::with_capacity(2),
            limits,
            triggers,
            config,
        })
    }

    pub fn chain(&self) -> &Chain {
        &self.stack.chain
    }

    /// Restarts the command from `q` at rest, brought within the position limits (see
    /// [`VelocityController::reset`](crate::VelocityController::reset)).
    pub fn reset(&mut self, q: &[f64]) {
        start_within(&self.limits, q, &mut self.q);
        self.dq.fill(0.0);
        self.ddq.fill(0.0);
        self.input_prev = Vector6::zeros();
        self.started = true;
    }

    /// Brakes to rest from the next period on, as the e-stop does (`config.estop`: with
    /// "on-path" every joint together along its direction, the RCM first, no joint sped
    /// up). Scaling the tip command to zero is not enough at this level: a task the box
    /// cannot meet saturates joints at their acceleration bounds, which can drive the arm
    /// on (issue 12, case 606: into the port at 0.5 m/s after an RCM loss).
    pub fn brake_to_rest(&mut self) {
        self.stopping = true;
    }

    /// One control period: joint readings in, command out.
    pub fn step(
        &mut self,
        q_measured: &[f64],
        dq_measured: &[f64],
        trocar: &Point3<f64>,
        input_twist: &Vector6<f64>,
    ) -> Result<AccelerationStepReport<'_>, ControllerError> {
        check_inputs(q_measured, dq_measured, trocar, input_twist)?;
        if !self.started {
            self.reset(q_measured);
        }
        let held = !self.stopping && self.foresees_oscillation(trocar, input_twist)?;
        let st = &mut self.stack;
        st.chain.forward_kinematics(q_measured, &mut st.data)?;
        let dq_fb: &[f64] = match self.config.velocity_feedback {
            VelocityFeedback::Command => &self.dq,
            VelocityFeedback::Measured => dq_measured,
        };
        let rcm = st.rcm.evaluate_acceleration(
            &st.chain,
            &st.data,
            trocar,
            dq_fb,
            self.config.rcm,
            &mut st.j_rcm,
            &mut st.x_rcm,
            &mut st.b_rcm,
        )?;
        let t = self.config.period_s;
        st.tip.evaluate_acceleration(
            &st.chain,
            &st.data,
            input_twist,
            dq_fb,
            self.config.tip_accel_gain,
            &mut st.j_tip,
            &mut st.x_tip,
            &mut st.b_tip,
        )?;
        let mut input = *input_twist;
        // The last period's tasks fell short (RCM not met, or the tip fitting at no scale):
        // the shaping of the tip command below may not hold the insertion then.
        let short = self
            .reports
            .first()
            .is_some_and(|r| r.status != TaskStatus::Met)
            || self
                .reports
                .get(1)
                .is_some_and(|r| r.status == TaskStatus::Infeasible);
        let mut runaway = false;
        // Braked no harder than the joints can give (with the synchronized stop, together
        // along their motion); the runaway below is judged against the range's own envelope.
        let sync = self.config.synchronized_stop;
        let shaping_range = self
            .config
            .insertion
            .map(|r| st.insertion_shaping(r, sync, &rcm.axis, &self.dq, &self.limits));
        let insertion_limited = match (self.config.insertion, shaping_range) {
            (Some(range), Some(shaping)) => {
                // The tip follows its command with the lag 1/K_a: what it will still travel
                // along the shaft is counted as travelled, so it stops at the bound, not
                // beyond it. (A lag beyond any run, from a near-zero K_a, is capped so the
                // depth stays finite.)
                let gain = self.config.tip_accel_gain;
                let lag_s = if gain > 0.0 {
                    (1.0 / gain).min(MAX_LAG_S)
                } else {
                    0.0
                };
                let now = st.tip.achieved(dq_fb);
                // Moving along the shaft faster than the range's braking envelope allows
                // while the tasks fall short: an insertion runaway, braked as an e-stop
                // (issue 12, case 606: saturated joints drove the shaft in at 0.5 m/s).
                let speed = now.fixed_rows::<3>(0).dot(&rcm.axis);
                let (lo, hi) = range.rate_bounds(rcm.depth, t);
                let slack = RUNAWAY_SLACK_M_S;
                runaway = short && (speed > hi + slack || speed < lo - slack);
                let ahead = RcmState {
                    depth: rcm.depth + now.fixed_rows::<3>(0).dot(&rcm.axis) * lag_s,
                    ..rcm
                };
                let along = self.config.tip_infeasible == TipInfeasible::Stop;
                let limited =
                    shape_insertion(&shaping, &ahead, self.config.tip_gain, t, along, &mut input);
                // The target is K_a (K'_p input − J q̇): linear in the input.
                for r in 0..st.x_tip.len() {
                    st.x_tip[r] += gain * self.config.tip_gain * (input[r] - input_twist[r]);
                }
                limited
            }
            _ => false,
        };
        // Feed-forward: the input's own rate of change (backward difference), K'_p scaled.
        let rate = (input - self.input_prev) * (self.config.tip_gain / t);
        self.input_prev = input;
        for r in 0..st.x_tip.len() {
            st.x_tip[r] += rate[r];
        }
        if self.config.tip_infeasible != TipInfeasible::Release {
            // Scale the commanded twist, not the acceleration: the gap term −K_a J q̇ moves
            // into the unscaled part, so scale 0 brakes the tip to rest at the rate K_a
            // (the paper's form, kept by "release", coasts at scale 0 instead).
            let now = st.tip.achieved(dq_fb);
            let gain = self.config.tip_accel_gain;
            for r in 0..st.x_tip.len() {
                st.x_tip[r] += gain * now[r];
                st.b_tip[r] -= gain * now[r];
            }
        }
        // The tip's stopping distance, kept with the synchronized stop (x_tip is the
        // commanded part alone only when the gap term is in the bias: not "release").
        let cap = if self.config.synchronized_stop
            && self.config.tip_infeasible != TipInfeasible::Release
        {
            st.cap_tip_stop(
                &self.limits,
                (&self.q, &self.dq),
                t,
                self.config.tip_gain * input.fixed_rows::<3>(0).norm(),
                self.config.tip_stop_distance_m,
            )
        } else {
            StopCap::NONE
        };
        let box_cfg = AccelerationBoxConfig {
            period_s: t,
            kind: self.config.box_kind,
        };
        let crossed = acceleration_box(
            &self.limits,
            &self.triggers,
            &self.q,
            &self.dq,
            &box_cfg,
            &mut st.boxes.lo,
            &mut st.boxes.hi,
        );
        if insertion_limited {
            st.weigh_insertion(&rcm.axis, INSERTION_WEIGHT);
        }
        let rate_m_s = st.rcm.insertion_rate(&rcm.axis, &self.dq);
        let hold = shaping_range.map(|r| InsertionHold::acceleration(&r, &rcm, t, rate_m_s));
        if let Some(rest) = st.rest_target.as_mut() {
            // Internal motion brakes at the damping rate: q̈ = −K q̇.
            let k = self.config.null_space_damping_per_s;
            for (r, v) in rest.iter_mut().zip(&self.dq) {
                *r = -k * v;
            }
            st.weigh_rest(&self.limits, &self.q, &self.dq);
        }
        let (limits, q, dq) = (&self.limits, &self.q, &self.dq);
        let solved = st.solve_period(
            Form::Acceleration,
            self.slide,
            sync.then_some(|lo: &mut [f64], hi: &mut [f64]| {
                synchronized::acceleration_bounds(limits, q, dq, t, cap.horizon_cap_s, lo, hi)
            }),
            hold,
            &mut self.reports,
        )?;
        let estop = self.reports[0].status == TaskStatus::Infeasible || runaway;
        self.reports[1] = restated(self.reports[1], solved.tip_factor(cap.command_factor));
        let braking = estop || held || self.stopping;
        if !braking {
            self.ddq.copy_from_slice(st.solver.last().dq.as_slice());
        } else if self.config.estop == EstopKind::PerJoint {
            // As hard as each joint's box allows, towards rest.
            for i in 0..self.q.len() {
                self.ddq[i] = (-self.dq[i] / t).clamp(st.boxes.lo[i], st.boxes.hi[i]);
            }
        } else {
            on_path_stop_box(
                &self.limits,
                &self.q,
                &self.dq,
                t,
                &mut st.boxes.lo,
                &mut st.boxes.hi,
                &mut self.x_stop,
            );
            let tasks = [
                Task::with_bias(&st.j_rcm, &st.x_rcm, &st.b_rcm),
                Task::new(&self.j_stop, &self.x_stop),
            ];
            let stop = st.solver.solve(&tasks, &st.boxes.lo, &st.boxes.hi)?;
            self.ddq.copy_from_slice(stop.dq.as_slice());
            self.reports[0] = stop.tasks[0];
        }
        if insertion_limited {
            st.weigh_insertion(&rcm.axis, 1.0 / INSERTION_WEIGHT);
        }
        if braking {
            // The tip is not tracked while braking: report what the command does to it.
            self.reports[1] = abandoned(&st.j_tip, &st.b_tip, &self.ddq);
        }
        let shortfall = st.rcm_shortfall(&self.ddq);
        for i in 0..self.q.len() {
            self.q[i] += self.dq[i] * t + 0.5 * self.ddq[i] * t * t;
            self.dq[i] += self.ddq[i] * t;
        }
        let rcm_outlook =
            RcmOutlook::new(&self.limits, &self.dq, t, rcm.error.norm(), shortfall, true);
        check_finite("q_command", self.q.iter().copied())?;
        check_finite("dq_command", self.dq.iter().copied())?;
        Ok(AccelerationStepReport {
            ddq: &self.ddq,
            dq: &self.dq,
            q_command: &self.q,
            lo: &st.boxes.lo,
            hi: &st.boxes.hi,
            crossed,
            tasks: &self.reports,
            saturated: &st.solver.last().saturated,
            rcm,
            estop,
            held,
            tip_command: st.tip.commanded(input_twist),
            tip_twist: st.tip.achieved(&self.dq),
            insertion_limited,
            rcm_outlook,
        })
    }

    /// Runs the shadow copy m periods ahead with the input held (measured = commanded):
    /// true if it meets an e-stop, or the tip scale drops (≤ 0.1) after being high (≥ 0.9)
    /// and recovers (≥ 0.9) inside the window.
    fn foresees_oscillation(
        &mut self,
        trocar: &Point3<f64>,
        input: &Vector6<f64>,
    ) -> Result<bool, ControllerError> {
        let m = self.config.look_ahead;
        let Self {
            shadow,
            look_q,
            look_dq,
            q,
            dq,
            ddq,
            input_prev,
            ..
        } = self;
        let Some(shadow) = shadow.as_mut() else {
            return Ok(false);
        };
        shadow.q.copy_from_slice(q);
        shadow.dq.copy_from_slice(dq);
        shadow.ddq.copy_from_slice(ddq);
        shadow.input_prev = *input_prev;
        shadow.started = true;
        let (mut was_high, mut dropped) = (false, false);
        for _ in 0..m {
            look_q.copy_from_slice(&shadow.q);
            look_dq.copy_from_slice(&shadow.dq);
            let r = shadow.step(look_q, look_dq, trocar, input)?;
            if r.estop {
                return Ok(true);
            }
            let s = r.tasks[1].scale;
            if s >= 0.9 {
                if dropped {
                    return Ok(true);
                }
                was_high = true;
            } else if s <= 0.1 && was_high {
                dropped = true;
            }
        }
        Ok(false)
    }
}
