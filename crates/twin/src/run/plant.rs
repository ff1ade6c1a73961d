//! The plant behind one small interface: what the controller reads each period and what it
//! commands. The ideal plant is exact; the physics twin (`physics_plant`) measures what
//! really happened as well.

use nalgebra::Isometry3;
use pivot_physics::PortMeasurement;

/// The twin's truth after a period: never shown to the controller.
#[derive(Clone, Copy, Debug)]
pub struct Truth<'a> {
    /// True joint positions and velocities (rad, rad/s).
    pub q: &'a [f64],
    pub dq: &'a [f64],
    pub port: PortMeasurement,
    /// The cannula's actual pose (base frame; z along the port axis).
    pub cannula: Isometry3<f64>,
}

/// A robot the loop can drive with joint position commands.
pub trait Plant: Send {
    /// Joint readings for this period (rad, rad/s), chain order.
    fn read(&mut self, q: &mut [f64], dq: &mut [f64]);
    /// Takes the position command (with its velocity feed-forward) and advances one period.
    fn command(&mut self, q_command: &[f64], dq_command: &[f64]);
    /// What really happened in the last period, if this plant can tell.
    fn truth(&self) -> Option<Truth<'_>> {
        None
    }
}

/// Measured = commanded: the robot reaches each command exactly within the period.
#[derive(Clone, Debug)]
pub struct IdealPlant {
    q: Vec<f64>,
    dq: Vec<f64>,
}

impl IdealPlant {
    /// Starts at rest at `q`.
    pub fn new(q: &[f64]) -> Self {
        Self {
            q: q.to_vec(),
            dq: vec![0.0; q.len()],
        }
    }
}

impl Plant for IdealPlant {
    fn read(&mut self, q: &mut [f64], dq: &mut [f64]) {
        q.copy_from_slice(&self.q);
        dq.copy_from_slice(&self.dq);
    }

    fn command(&mut self, q_command: &[f64], dq_command: &[f64]) {
        self.q.copy_from_slice(q_command);
        self.dq.copy_from_slice(dq_command);
    }
}
