//! The physics twin as a [`Plant`]: the Rapier robot and cannula, joint encoders between
//! them and the controller, the body-wall push of a fault scene, and the Parry measurement
//! at the port after every step.

use nalgebra::Vector3;
use pivot_kinematics::RobotDescription;
use pivot_physics::{
    port_geometry, Encoder, EncoderConfig, PlantConfig, PlantError, PortMeasurement, RobotPlant,
    Trocar, TrocarConfig,
};

use crate::run::plant::{Plant, Truth};

/// Everything the physics plant needs (built and checked by the scene, `scene/physics.rs`).
#[derive(Clone, Debug)]
pub struct PhysicsSetup {
    pub plant: PlantConfig,
    pub encoder: EncoderConfig,
    pub trocar: TrocarConfig,
    /// Link indices (in the scene's `RobotDescription`) of the shaft's start and end.
    pub shaft: (usize, usize),
    pub push_n: Vector3<f64>,
    pub push_start_s: f64,
    pub push_duration_s: f64,
    /// Tolerances for counting plant joint values beyond limits: rad, fraction of speed.
    pub position_tolerance_rad: f64,
    pub velocity_tolerance: f64,
}

pub struct PhysicsPlant {
    robot: RobotPlant,
    trocar: Trocar,
    encoder: Encoder,
    shaft: (usize, usize),
    push: (Vector3<f64>, f64, f64),
    period_s: f64,
    /// Periods stepped: the plant's time is k·T, the loop's clock, not a running sum.
    steps: usize,
    q: Vec<f64>,
    dq: Vec<f64>,
    port: PortMeasurement,
}

impl PhysicsPlant {
    /// The plant of `setup` for the robot `model`, at rest at `q0`.
    pub fn new(
        setup: &PhysicsSetup,
        model: &RobotDescription,
        q0: &[f64],
    ) -> Result<Self, PlantError> {
        let mut robot = RobotPlant::new(model, q0, &setup.plant)?;
        robot.compensate_gravity(model)?;
        let trocar = Trocar::insert(&mut robot.world, &setup.trocar);
        let n = robot.dof();
        let mut plant = Self {
            robot,
            trocar,
            encoder: Encoder::new(setup.encoder, n),
            shaft: setup.shaft,
            push: (setup.push_n, setup.push_start_s, setup.push_duration_s),
            period_s: setup.plant.dt_s,
            steps: 0,
            q: vec![0.0; n],
            dq: vec![0.0; n],
            port: PortMeasurement::default(),
        };
        plant.measure();
        Ok(plant)
    }

    fn measure(&mut self) {
        self.robot.joint_state(&mut self.q, &mut self.dq);
        let start = self.robot.link_pose(self.shaft.0).translation.vector.into();
        let end = self.robot.link_pose(self.shaft.1).translation.vector.into();
        let centre = self.trocar.centre(&self.robot.world);
        let (offset, depth) = port_geometry(&start, &end, &centre);
        let (force, torque) = self.trocar.body_wall_wrench(&self.robot.world);
        let into_cannula = self.trocar.pose(&self.robot.world).rotation.inverse();
        let load = |v: Vector3<f64>| (into_cannula * -v).into();
        self.port = PortMeasurement {
            lateral_offset_m: offset,
            insertion_depth_m: depth,
            contact_force_n: self
                .robot
                .own_contact_force_n()
                .unwrap_or_else(|| self.trocar.contact_force(&self.robot.world)),
            trocar_displacement_m: (centre - self.trocar.rest_centre()).norm(),
            wall_force_n: load(force),
            wall_torque_n_m: load(torque),
        };
    }
}

impl Plant for PhysicsPlant {
    fn read(&mut self, q: &mut [f64], dq: &mut [f64]) {
        self.encoder.read(&self.q, &self.dq, q, dq);
    }

    fn command(&mut self, q_command: &[f64], dq_command: &[f64]) {
        self.robot.command(q_command, dq_command);
        let (force, start, duration) = self.push;
        let t_s = self.steps as f64 * self.period_s;
        let pushing = t_s >= start && t_s < start + duration;
        let external = if pushing { force } else { Vector3::zeros() };
        self.trocar
            .apply_body_wall(&mut self.robot.world, &external);
        self.robot.step();
        self.steps += 1;
        self.measure();
    }

    fn truth(&self) -> Option<Truth<'_>> {
        Some(Truth {
            q: &self.q,
            dq: &self.dq,
            port: self.port,
            cannula: self.trocar.pose(&self.robot.world),
        })
    }
}
