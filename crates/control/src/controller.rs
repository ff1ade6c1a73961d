use nalgebra::{DMatrix, DVector, Point3, Vector6};
use pivot_kinematics::{Chain, ChainData};
use pivot_sns::{
    velocity_box, JointLimits, Solver, SolverConfig, Task, TaskReport, VelocityBoxConfig,
};
use pivot_tasks::{RcmState, RcmTask, TipTask};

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
    chain: Chain,
    data: ChainData,
    limits: Vec<JointLimits>,
    config: ControllerConfig,
    rcm: RcmTask,
    tip: TipTask,
    solver: Solver,
    j_rcm: DMatrix<f64>,
    dx_rcm: DVector<f64>,
    j_tip: DMatrix<f64>,
    dx_tip: DVector<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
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
        let rcm = RcmTask::new(
            &chain,
            &config.shaft_start,
            &config.shaft_end,
            config.rcm_kp,
            config.rcm_kv,
        )?;
        let tip = TipTask::new(
            &chain,
            &config.tip,
            config.translation_only,
            config.tip_gain,
        )?;
        let rows = tip.rows();
        Ok(Self {
            data: chain.new_data(),
            solver: Solver::with_capacity(config.solver, n, 2, rows),
            j_rcm: DMatrix::zeros(2, n),
            dx_rcm: DVector::zeros(2),
            j_tip: DMatrix::zeros(rows, n),
            dx_tip: DVector::zeros(rows),
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            q_command: vec![0.0; n],
            dq_command: vec![0.0; n],
            started: false,
            chain,
            limits,
            config,
            rcm,
            tip,
        })
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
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
        self.chain.forward_kinematics(q_measured, &mut self.data)?;
        let rcm = self.rcm.evaluate(
            &self.chain,
            &self.data,
            trocar,
            dq_measured,
            &mut self.j_rcm,
            &mut self.dx_rcm,
        );
        self.tip.evaluate(
            &self.chain,
            &self.data,
            input_twist,
            &mut self.j_tip,
            &mut self.dx_tip,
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
            &mut self.lo,
            &mut self.hi,
        );
        let tasks = [
            Task::new(&self.j_rcm, &self.dx_rcm),
            Task::new(&self.j_tip, &self.dx_tip),
        ];
        let solution = self.solver.solve(&tasks, &self.lo, &self.hi)?;
        let t = self.config.period_s;
        for i in 0..self.q_command.len() {
            self.dq_command[i] = solution.dq[i];
            self.q_command[i] += solution.dq[i] * t;
        }
        Ok(StepReport {
            dq: &self.dq_command,
            q_command: &self.q_command,
            lo: &self.lo,
            hi: &self.hi,
            crossed,
            tasks: &solution.tasks,
            saturated: &solution.saturated,
            rcm,
            tip_twist: self.tip.achieved(&self.dq_command),
        })
    }

    /// The tip twist J_tip q̇ the last command achieves at the last measured q.
    pub fn achieved_tip_twist(&self) -> Vector6<f64> {
        self.tip.achieved(&self.dq_command)
    }
}
