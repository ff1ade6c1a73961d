use nalgebra::{Point3, Vector6};
use pivot_kinematics::Chain;
use pivot_sns::synchronized;
use pivot_sns::{velocity_box, JointLimits, SolverConfig, TaskReport, VelocityBoxConfig};
use pivot_tasks::RcmState;

use crate::insertion::InsertionRange;
use crate::period_solve::{Form, InsertionHold};
use crate::stack::{rest_weights, Frames, TaskStack, INSERTION_WEIGHT};
use crate::tip_stop::{restated, StopCap};
use crate::RcmOutlook;

/// What the tip does when its full command cannot be realized.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TipInfeasible {
    /// Scale the command down along its direction (SNS); when not even rest fits, the
    /// command closest to the tip at rest (bounded least squares, RCM first).
    #[default]
    Stop,
    /// Follow the part of the full command the limits allow (bounded least squares to the
    /// full command, RCM first): the tip slides instead of freezing, off its direction.
    Closest,
    /// The paper's SNS: an infeasible tip task is dropped and the RCM-only command sent.
    Release,
}

impl TipInfeasible {
    /// The solver settings and the tip task's sliding flag for this policy.
    pub(crate) fn apply(self, solver: SolverConfig) -> (SolverConfig, bool) {
        let closest = self != TipInfeasible::Release && solver.closest_when_infeasible;
        (
            SolverConfig {
                closest_when_infeasible: closest,
                ..solver
            },
            self == TipInfeasible::Closest,
        )
    }
}

/// Controller settings (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Control period T (s).
    pub period_s: f64,
    /// RCM gains K_p (1/s) and K_v (1), paper eq. (2).
    pub rcm_kp: f64,
    pub rcm_kv: f64,
    /// Time constant (s) of a first-order filter on the RCM error the K_p term feeds back
    /// (0: none, the paper's). Encoder noise enters the task through that error alone; at
    /// K_p = 10/s a 1e-4 rad noise asks the joints for a new correction every period,
    /// more than a small acceleration window can give (issue 13).
    pub rcm_error_filter_s: f64,
    /// K'_p: input twist to tip twist, eq. (4).
    pub tip_gain: f64,
    /// Track only the linear part of the input.
    pub translation_only: bool,
    /// Length (m) by which the tip's angular rows are weighed when the command closest to
    /// an unrealizable tip task is chosen: 1 rad/s of angular error counts as this many
    /// m/s of linear error. In plain rad/s a 0.3 rad/s turn outweighs a 20 mm/s motion
    /// and the tip leaves its direction to keep turning (issue 13).
    pub tip_angular_weight_m: f64,
    /// With the synchronized stop: the farthest (m) the tip may need to stop along its
    /// path (0: no cap). The stop's horizon is held to 2 × this / the tip's speed, so the
    /// tip is slowed before it needs further: a command turning or reversing then costs at
    /// most about this much drift off its new direction, even on small acceleration limits.
    pub tip_stop_distance_m: f64,
    /// Braking terms in the velocity box (docs/SNS.md §1).
    pub braking: bool,
    /// Also keep each joint's commanded acceleration within its limit (docs/SNS.md §1, the
    /// acceleration-aware window around the previous command).
    pub acceleration_window: bool,
    /// With the acceleration window: keep the motion stoppable along its own direction
    /// (every joint braking together) before any position limit, so the tip task is scaled
    /// down early instead of one joint braking alone (docs/STOPPING.md, rules 1–2).
    pub synchronized_stop: bool,
    /// What the tip does when its full command cannot be realized.
    pub tip_infeasible: TipInfeasible,
    /// The null-space damping level below the tip (0: off, the paper's): at velocity level
    /// the freedom the tasks leave takes the least joint speed, each joint's speed counted
    /// as a share of its limit; at acceleration level that freedom brakes the joints'
    /// speed at this rate (1/s), each acceleration counted as a share of its limit. Motion
    /// no task asks for then decays instead of running into a position limit; no task's
    /// answer changes.
    pub null_space_damping_per_s: f64,
    pub solver: SolverConfig,
    /// Keep the port on the shaft: limits on the insertion depth (`None`: unlimited).
    pub insertion: Option<InsertionRange>,
    /// Link names: shaft start and end (the RCM task) and the tool tip.
    pub shaft_start: String,
    pub shaft_end: String,
    pub tip: String,
}

#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    #[error("{0}")]
    Frame(#[from] pivot_tasks::UnknownFrame),
    #[error("{count} joint limits given, the chain has {dof} joints")]
    LimitCount { count: usize, dof: usize },
    #[error("joint {joint} ({name}): {detail}")]
    Limit {
        joint: usize,
        name: String,
        detail: pivot_sns::LimitError,
    },
    #[error("kinematics: {0}")]
    Kinematics(#[from] pivot_kinematics::KinematicsError),
    #[error("solver: {0}")]
    Solver(#[from] pivot_sns::SnsError),
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{0}")]
    Config(#[from] crate::ConfigError),
}

impl ControllerError {
    /// A non-finite value reached or left the controller (a reading, a target, a box,
    /// a command): the period cannot give a trustworthy command.
    pub fn is_non_finite(&self) -> bool {
        use pivot_sns::SnsError as E;
        matches!(
            self,
            ControllerError::NonFinite { .. }
                | ControllerError::Solver(
                    E::NonFiniteBox { .. }
                        | E::NonFiniteJacobian { .. }
                        | E::NonFiniteTarget { .. }
                        | E::NonFiniteBias { .. }
                        | E::NonFiniteSolution { .. }
                        | E::BadRest { .. }
                        | E::NonFiniteResidual { .. }
                )
        )
    }
}

/// Every value must be finite; the error names the first that is not.
pub(crate) fn check_finite(
    what: &'static str,
    values: impl IntoIterator<Item = f64>,
) -> Result<(), ControllerError> {
    match values.into_iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, value)) => Err(ControllerError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

/// What a period reads must be finite: the joint readings, the trocar, the input.
pub(crate) fn check_inputs(
    q_measured: &[f64],
    dq_measured: &[f64],
    trocar: &Point3<f64>,
    input_twist: &Vector6<f64>,
) -> Result<(), ControllerError> {
    check_finite("q_measured", q_measured.iter().copied())?;
    check_finite("dq_measured", dq_measured.iter().copied())?;
    check_finite("trocar", trocar.iter().copied())?;
    check_finite("input_twist", input_twist.iter().copied())
}

/// Starts a command inside the position limits: a reading a little past a bound (an
/// encoder's noise or quantum) starts on the bound, never beyond it.
pub(crate) fn start_within(limits: &[JointLimits], q: &[f64], out: &mut [f64]) {
    for ((o, &qi), l) in out.iter_mut().zip(q).zip(limits) {
        *o = qi.clamp(l.position_min, l.position_max);
    }
}

/// Limits the insertion part of the input twist (scaled by K'_p into the tip twist) to
/// the insertion range at the port's depth this period: `along` the command (the whole
/// twist slowed, [`InsertionRange::shape_along`]) or its insertion part alone.
pub(crate) fn shape_insertion(
    range: &InsertionRange,
    rcm: &RcmState,
    tip_gain: f64,
    period_s: f64,
    along: bool,
    input: &mut Vector6<f64>,
) -> bool {
    if tip_gain <= 0.0 {
        return false;
    }
    let mut tip = *input * tip_gain;
    let limited = if along {
        range.shape_along(rcm.depth, &rcm.axis, period_s, &mut tip)
    } else {
        range.shape(rcm.depth, &rcm.axis, period_s, &mut tip)
    };
    if limited {
        *input = tip / tip_gain;
    }
    limited
}

/// One valid limit set per joint of the chain.
pub(crate) fn check_limits(chain: &Chain, limits: &[JointLimits]) -> Result<(), ControllerError> {
    if limits.len() != chain.dof() {
        return Err(ControllerError::LimitCount {
            count: limits.len(),
            dof: chain.dof(),
        });
    }
    for (joint, l) in limits.iter().enumerate() {
        l.validate().map_err(|detail| ControllerError::Limit {
            joint,
            name: chain.joints()[joint].name.clone(),
            detail,
        })?;
    }
    Ok(())
}

/// What one period decided; borrowed from the controller until the next step.
#[derive(Debug)]
pub struct StepReport<'a> {
    /// The joint velocity command (rad/s) and the position command it integrates into.
    pub dq: &'a [f64],
    pub q_command: &'a [f64],
    /// The velocity box the command had to respect.
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    /// Joints whose limits could not all be met this period (box crossed).
    pub crossed: usize,
    /// Per task (RCM, tip): status, scale, residual. While `insertion_limited`, the tip's
    /// residual is measured with its insertion component weighted by 100 (see
    /// `TaskStack::weigh_insertion`).
    pub tasks: &'a [TaskReport],
    pub saturated: &'a [usize],
    /// Where the shaft met the port, from the controller's model.
    pub rcm: RcmState,
    /// The twist asked of the tip: K'_p × the input, before the insertion range shapes
    /// it; angular part zero when only the translation is tracked (base frame).
    pub tip_command: Vector6<f64>,
    /// The twist the command gives the tip, J_tip(q measured) q̇ command (base frame):
    /// the same meaning at both levels.
    pub tip_twist: Vector6<f64>,
    /// The insertion range held back the insertion part of the input this period.
    pub insertion_limited: bool,
    /// The RCM task's shortfall and the error it could lead to within a stop.
    pub rcm_outlook: RcmOutlook,
}

/// The controller: model, limits, tasks, solver, and the commanded joint state.
#[derive(Debug)]
pub struct VelocityController {
    stack: TaskStack,
    limits: Vec<JointLimits>,
    config: ControllerConfig,
    q_command: Vec<f64>,
    dq_command: Vec<f64>,
    started: bool,
    /// The RCM error the K_p term feeds back, filtered (`rcm_error_filter_s`; base frame).
    rcm_error_filtered: Option<nalgebra::Vector3<f64>>,
    /// The tip task slides when it cannot be met ([`TipInfeasible::Closest`]).
    slide: bool,
    /// The period's task reports, the tip's against its full command (see
    /// [`crate::tip_stop::restated`]).
    tasks: Vec<TaskReport>,
}

impl VelocityController {
    /// `limits` in chain order: the limits in force (URDF ones or a scene's overrides).
    pub fn new(
        chain: Chain,
        limits: Vec<JointLimits>,
        config: ControllerConfig,
    ) -> Result<Self, ControllerError> {
        let n = chain.dof();
        check_limits(&chain, &limits)?;
        config.validate()?;
        let frames = Frames {
            shaft_start: &config.shaft_start,
            shaft_end: &config.shaft_end,
            tip: &config.tip,
        };
        let (solver, slide) = config.tip_infeasible.apply(config.solver);
        let mut stack = TaskStack::new(
            chain,
            frames,
            (config.rcm_kp, config.rcm_kv),
            config.translation_only,
            config.tip_gain,
            config.tip_angular_weight_m,
            solver,
        )?;
        if config.null_space_damping_per_s > 0.0 {
            stack.damp_null_space(rest_weights(&limits, |l| l.velocity_max));
        }
        Ok(Self {
            stack,
            slide,
            q_command: vec![0.0; n],
            dq_command: vec![0.0; n],
            started: false,
            rcm_error_filtered: None,
            tasks: Vec::with_capacity(2),
            limits,
            config,
        })
    }

    pub fn chain(&self) -> &Chain {
        &self.stack.chain
    }

    /// Restarts the position command from `q` (rad), at rest, brought within the
    /// position limits. Start from where the plant really is (a scene's start pose), not
    /// from a noisy reading: the box is formed from this command.
    pub fn reset(&mut self, q: &[f64]) {
        start_within(&self.limits, q, &mut self.q_command);
        self.dq_command.fill(0.0);
        self.started = true;
        self.rcm_error_filtered = None;
    }

    /// One control period: joint readings in, command out. Without a [`reset`](Self::reset)
    /// first, the first step starts the position command at the measured q (within the
    /// limits). A non-finite reading, target, box or command is an error: no command is
    /// sent from it.
    pub fn step(
        &mut self,
        q_measured: &[f64],
        dq_measured: &[f64],
        trocar: &Point3<f64>,
        input_twist: &Vector6<f64>,
    ) -> Result<StepReport<'_>, ControllerError> {
        check_inputs(q_measured, dq_measured, trocar, input_twist)?;
        if !self.started {
            self.reset(q_measured);
        }
        let st = &mut self.stack;
        st.chain.forward_kinematics(q_measured, &mut st.data)?;
        let rcm = st.rcm.evaluate(
            &st.chain,
            &st.data,
            trocar,
            dq_measured,
            &mut st.j_rcm,
            &mut st.x_rcm,
        );
        if self.config.rcm_error_filter_s > 0.0 {
            let t = self.config.period_s;
            let alpha = t / (self.config.rcm_error_filter_s + t);
            let e = self.rcm_error_filtered.get_or_insert(rcm.error);
            *e += (rcm.error - *e) * alpha;
            // The K_p term on the filtered error; the K_v term is unchanged.
            for (row, dir) in [rcm.i, rcm.m].iter().enumerate() {
                st.x_rcm[row] += self.config.rcm_kp * dir.dot(&(*e - rcm.error));
            }
        }
        let mut input = *input_twist;
        // The synchronized stop needs the window (it bounds how the stop time can grow).
        let sync =
            self.config.synchronized_stop && self.config.braking && self.config.acceleration_window;
        // With the synchronized stop, the insertion bound is one more limit the motion
        // stops before; the same envelope shapes the input and holds the answer.
        let range = self
            .config
            .insertion
            .map(|r| st.insertion_shaping(r, sync, &rcm.axis, &self.dq_command, &self.limits));
        let insertion_limited = range.is_some_and(|r| {
            shape_insertion(
                &r,
                &rcm,
                self.config.tip_gain,
                self.config.period_s,
                self.config.tip_infeasible == TipInfeasible::Stop,
                &mut input,
            )
        });
        st.tip
            .evaluate(&st.chain, &st.data, &input, &mut st.j_tip, &mut st.x_tip);
        // The tip's stopping distance, kept with the synchronized stop.
        let cap = if sync {
            st.cap_tip_stop(
                &self.limits,
                (&self.q_command, &self.dq_command),
                self.config.period_s,
                self.config.tip_gain * input.fixed_rows::<3>(0).norm(),
                self.config.tip_stop_distance_m,
            )
        } else {
            StopCap::NONE
        };
        // The box is formed at the commanded state: it is the command that must never
        // pass a limit, whatever the plant does.
        let box_cfg = VelocityBoxConfig {
            period_s: self.config.period_s,
            braking: self.config.braking,
            acceleration_aware: self.config.acceleration_window,
        };
        let crossed = velocity_box(
            &self.limits,
            &self.q_command,
            &self.dq_command,
            &box_cfg,
            &mut st.boxes.lo,
            &mut st.boxes.hi,
        );
        if insertion_limited {
            st.weigh_insertion(&rcm.axis, INSERTION_WEIGHT);
        }
        let hold = range.map(|r| InsertionHold::velocity(&r, &rcm, self.config.period_s));
        let (limits, q, dq) = (&self.limits, &self.q_command, &self.dq_command);
        if st.rest_target.is_some() {
            st.weigh_rest(limits, q, dq);
        }
        let period = self.config.period_s;
        let solved = st.solve_period(
            Form::Velocity,
            self.slide,
            sync.then_some(|lo: &mut [f64], hi: &mut [f64]| {
                synchronized::velocity_bounds(limits, q, dq, period, cap.horizon_cap_s, lo, hi)
            }),
            hold,
            &mut self.tasks,
        )?;
        self.tasks[1] = restated(self.tasks[1], solved.tip_factor(cap.command_factor));
        let solution = st.solver.last();
        let t = self.config.period_s;
        for i in 0..self.q_command.len() {
            self.dq_command[i] = solution.dq[i];
            self.q_command[i] += solution.dq[i] * t;
        }
        check_finite("q_command", self.q_command.iter().copied())?;
        let rcm_outlook = RcmOutlook::new(
            &self.limits,
            &self.dq_command,
            t,
            rcm.error.norm(),
            st.rcm_shortfall(&self.dq_command),
            false,
        );
        Ok(StepReport {
            dq: &self.dq_command,
            q_command: &self.q_command,
            lo: &st.boxes.lo,
            hi: &st.boxes.hi,
            crossed,
            tasks: &self.tasks,
            saturated: &solution.saturated,
            rcm,
            tip_command: st.tip.commanded(input_twist),
            tip_twist: st.tip.achieved(&self.dq_command),
            insertion_limited,
            rcm_outlook,
        })
    }
}
