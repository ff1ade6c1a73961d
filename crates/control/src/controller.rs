use nalgebra::{Point3, Vector6};
use pivot_kinematics::Chain;
use pivot_sns::{velocity_box, JointLimits, SolverConfig, Task, TaskReport, VelocityBoxConfig};
use pivot_tasks::RcmState;

use crate::stack::{Frames, TaskStack};

/// Controller settings (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Control period T (s).
    pub period_s: f64,
    /// RCM gains K_p (1/s) and K_v (1), paper eq. (2).
    pub rcm_kp: f64,
    pub rcm_kv: f64,
    /// K'_p: input twist to tip twist, eq. (4).
    pub tip_gain: f64,
    /// Track only the linear part of the input.
    pub translation_only: bool,
    /// Braking terms in the velocity box (SNS.md §1).
    pub braking: bool,
    /// Also keep each joint's commanded acceleration within its limit (SNS.md §1, the
    /// acceleration-aware window around the previous command).
    pub acceleration_window: bool,
    pub solver: SolverConfig,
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
        detail: String,
    },
    #[error("kinematics: {0}")]
    Kinematics(#[from] pivot_kinematics::KinematicsError),
    #[error("solver: {0}")]
    Solver(#[from] pivot_sns::SnsError),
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
    /// Per task (RCM, tip): status, scale, residual.
    pub tasks: &'a [TaskReport],
    pub saturated: &'a [usize],
    /// Where the shaft met the port, from the controller's model.
    pub rcm: RcmState,
    /// The tip twist J_tip q̇ this command achieves at the measured q (base frame).
    pub tip_twist: Vector6<f64>,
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
        let frames = Frames {
            shaft_start: &config.shaft_start,
            shaft_end: &config.shaft_end,
            tip: &config.tip,
        };
        let stack = TaskStack::new(
            chain,
            frames,
            (config.rcm_kp, config.rcm_kv),
            config.translation_only,
            config.tip_gain,
            config.solver,
        )?;
        Ok(Self {
            stack,
            q_command: vec![0.0; n],
            dq_command: vec![0.0; n],
            started: false,
            limits,
            config,
        })
    }

    pub fn chain(&self) -> &Chain {
        &self.stack.chain
    }

    /// Restarts the position command from `q` (rad), at rest.
    pub fn reset(&mut self, q: &[f64]) {
        self.q_command.copy_from_slice(q);
        self.dq_command.fill(0.0);
        self.started = true;
    }

    /// One control period: joint readings in, command out. The first step starts the
    /// position command at the measured q.
    pub fn step(
        &mut self,
        q_measured: &[f64],
        dq_measured: &[f64],
        trocar: &Point3<f64>,
        input_twist: &Vector6<f64>,
    ) -> Result<StepReport<'_>, ControllerError> {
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
        st.tip.evaluate(
            &st.chain,
            &st.data,
            input_twist,
            &mut st.j_tip,
            &mut st.x_tip,
        );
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
            &mut st.lo,
            &mut st.hi,
        );
        let tasks = [
            Task::new(&st.j_rcm, &st.x_rcm),
            Task::new(&st.j_tip, &st.x_tip),
        ];
        let solution = st.solver.solve(&tasks, &st.lo, &st.hi)?;
        let t = self.config.period_s;
        for i in 0..self.q_command.len() {
            self.dq_command[i] = solution.dq[i];
            self.q_command[i] += solution.dq[i] * t;
        }
        Ok(StepReport {
            dq: &self.dq_command,
            q_command: &self.q_command,
            lo: &st.lo,
            hi: &st.hi,
            crossed,
            tasks: &solution.tasks,
            saturated: &solution.saturated,
            rcm,
            tip_twist: st.tip.achieved(&self.dq_command),
        })
    }

    /// The tip twist J_tip q̇ the last command achieves at the last measured q.
    pub fn achieved_tip_twist(&self) -> Vector6<f64> {
        self.stack.tip.achieved(&self.dq_command)
    }
}
