//! The controller: one type for both levels. A constant model (limits, settings, the
//! triggers of the acceleration box), a workspace (the task stack and its solver), and the
//! state between periods (the last report, whose command is where the next starts), as
//! Pinocchio keeps a model beside its data. The phases both levels share are in
//! `phases.rs`; what differs is in `velocity.rs` and `acceleration.rs`.

use nalgebra::{Point3, Vector6};
use pivot_kinematics::Chain;
use pivot_sns::{JointLimits, TriggerPoints};

use crate::error::{check_inputs, check_limits};
use crate::phases::{Model, Readings, State};
use crate::report::StepReport;
use crate::stack::{rest_weights, TaskStack};
use crate::{ControllerConfig, ControllerError, Level};

/// The SNS controller of the instrument: RCM first, the tool tip second, every joint
/// within its position, velocity and acceleration limits, at the level its config names.
#[derive(Debug)]
pub struct Controller {
    model: Model,
    ws: TaskStack,
    state: State,
    /// The acceleration level's look-ahead (`config.look_ahead` > 0): its own state,
    /// stepped in the same workspace before each period.
    look: Option<LookAhead>,
}

#[derive(Debug)]
struct LookAhead {
    state: State,
    /// The readings it is fed: measured = commanded.
    q: Vec<f64>,
    dq: Vec<f64>,
}

impl Controller {
    /// `limits` in chain order: the limits in force (URDF ones or a scene's overrides).
    /// The config is checked ([`ControllerConfig::validate`]) and every buffer a period
    /// needs is sized here.
    pub fn new(
        chain: Chain,
        limits: Vec<JointLimits>,
        config: ControllerConfig,
    ) -> Result<Self, ControllerError> {
        check_limits(&chain, &limits)?;
        config.validate()?;
        let n = chain.dof();
        let solver = config.tip_infeasible.apply(config.solver());
        let mut ws = TaskStack::new(chain, &config, solver)?;
        if config.null_space_damping_per_s > 0.0 {
            ws.damp_null_space(match config.level {
                Level::Velocity => rest_weights(&limits, |l| l.velocity_max),
                Level::Acceleration => rest_weights(&limits, |l| l.acceleration_max),
            });
        }
        let look =
            (config.level == Level::Acceleration && config.look_ahead > 0).then(|| LookAhead {
                state: State::new(n),
                q: vec![0.0; n],
                dq: vec![0.0; n],
            });
        let model = Model {
            triggers: limits
                .iter()
                .map(|l| TriggerPoints::new(l, config.period_s))
                .collect(),
            limits,
            config,
        };
        Ok(Self {
            model,
            ws,
            state: State::new(n),
            look,
        })
    }

    pub fn chain(&self) -> &Chain {
        &self.ws.chain
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.model.config
    }

    /// The last period's report (at rest before the first).
    pub fn report(&self) -> &StepReport {
        &self.state.report
    }

    /// Restarts the command from `q` (rad), at rest, brought within the position limits.
    /// Start from where the plant really is (a scene's start pose), not from a noisy
    /// reading: the box is formed from this command.
    pub fn reset(&mut self, q: &[f64]) {
        self.state.reset(&self.model.limits, q);
    }

    /// Brakes to rest from the next period on. At acceleration level as the e-stop does
    /// (`config.estop`: with "on-path" every joint together along its direction, the RCM
    /// first, no joint sped up): scaling the tip command to zero is not enough there, as a
    /// task the box cannot meet saturates joints at their acceleration bounds, which can
    /// drive the arm on. At velocity level a zero input is enough: the caller sends it.
    pub fn brake_to_rest(&mut self) {
        self.state.stopping = true;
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
    ) -> Result<&StepReport, ControllerError> {
        check_inputs(q_measured, dq_measured, trocar, input_twist)?;
        if !self.state.started {
            self.reset(q_measured);
        }
        let held = !self.state.stopping && self.foresees_oscillation(trocar, input_twist)?;
        let readings = Readings {
            q: q_measured,
            dq: dq_measured,
            trocar,
            input: input_twist,
        };
        period(&self.model, &mut self.ws, &mut self.state, &readings, held)?;
        Ok(&self.state.report)
    }

    /// Runs the look-ahead m periods ahead with the input held (measured = commanded):
    /// true if it meets an e-stop, or the tip scale drops (≤ 0.1) after being high (≥ 0.9)
    /// and recovers (≥ 0.9) inside the window.
    fn foresees_oscillation(
        &mut self,
        trocar: &Point3<f64>,
        input: &Vector6<f64>,
    ) -> Result<bool, ControllerError> {
        let Some(look) = self.look.as_mut() else {
            return Ok(false);
        };
        look.state.follow(&self.state);
        let (mut was_high, mut dropped) = (false, false);
        for _ in 0..self.model.config.look_ahead {
            look.q.copy_from_slice(&look.state.report.q_command);
            look.dq.copy_from_slice(&look.state.report.dq_command);
            check_inputs(&look.q, &look.dq, trocar, input)?;
            let readings = Readings {
                q: &look.q,
                dq: &look.dq,
                trocar,
                input,
            };
            period(&self.model, &mut self.ws, &mut look.state, &readings, false)?;
            let r = &look.state.report;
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

/// One period at the level the config names.
fn period(
    m: &Model,
    ws: &mut TaskStack,
    s: &mut State,
    r: &Readings,
    held: bool,
) -> Result<(), ControllerError> {
    match m.config.level {
        Level::Velocity => crate::velocity::period(m, ws, s, r),
        Level::Acceleration => crate::acceleration::period(m, ws, s, r, held),
    }
}
