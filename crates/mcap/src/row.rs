//! One period's numbers copied out of the run's trace, for the writer thread: a fixed set
//! of buffers, filled in place and handed back and forth, so that recording allocates
//! nothing a period.

use nalgebra::Isometry3;
use pivot_physics::PortMeasurement;
use pivot_sns::TaskStatus;
use pivot_twin::record::trace::Trace;

/// A period as log.csv has it, plus the cannula's pose.
#[derive(Clone, Debug)]
pub struct PeriodRow {
    pub t_s: f64,
    pub q_cmd: Vec<f64>,
    pub dq_cmd: Vec<f64>,
    /// The plant's truth (physics plant); empty on the ideal plant.
    pub q_meas: Vec<f64>,
    pub dq_meas: Vec<f64>,
    /// The box in force (velocity or acceleration bounds).
    pub box_lo: Vec<f64>,
    pub box_hi: Vec<f64>,
    /// Commanded and achieved tip twists, linear then angular (base frame).
    pub twist_cmd: [f64; 6],
    pub twist_ach: [f64; 6],
    pub scale: [f64; 2],
    pub status: [TaskStatus; 2],
    /// Bit j set: joint j saturated.
    pub saturated: u64,
    pub rcm_error_m: f64,
    pub insertion_depth_m: f64,
    pub deviation_rad: f64,
    pub estop: bool,
    pub held: bool,
    pub rcm_lost: bool,
    pub insertion_limited: bool,
    /// Tele-op: the watchdog held the command at zero (no valid datagram in time).
    pub watchdog: bool,
    pub port: Option<PortMeasurement>,
    /// The port's force and torque on the body wall, when the run measured them (a live
    /// physics run; log.csv does not hold them).
    pub wall_wrench: Option<([f64; 3], [f64; 3])>,
    pub cannula: Option<Isometry3<f64>>,
    /// Wall-clock time the period was recorded (ns since the Unix epoch), in a live run.
    pub wall_ns: Option<u64>,
}

impl PeriodRow {
    /// Room for `joints` joints.
    pub fn new(joints: usize) -> PeriodRow {
        let zeros = || Vec::with_capacity(joints);
        PeriodRow {
            t_s: 0.0,
            q_cmd: zeros(),
            dq_cmd: zeros(),
            q_meas: zeros(),
            dq_meas: zeros(),
            box_lo: zeros(),
            box_hi: zeros(),
            twist_cmd: [0.0; 6],
            twist_ach: [0.0; 6],
            scale: [1.0; 2],
            status: [TaskStatus::Met; 2],
            saturated: 0,
            rcm_error_m: 0.0,
            insertion_depth_m: 0.0,
            deviation_rad: 0.0,
            estop: false,
            held: false,
            rcm_lost: false,
            insertion_limited: false,
            watchdog: false,
            port: None,
            wall_wrench: None,
            cannula: None,
            wall_ns: None,
        }
    }

    /// The trace's last row (the period just run) and the cannula's pose.
    pub fn copy_from(&mut self, trace: &Trace, cannula: Option<&Isometry3<f64>>) {
        let k = trace.len() - 1;
        let n = trace.joints;
        let row = k * n..(k + 1) * n;
        let copy = |to: &mut Vec<f64>, from: &[f64]| {
            to.clear();
            to.extend_from_slice(from);
        };
        self.t_s = trace.t_s[k];
        copy(&mut self.q_cmd, &trace.q_cmd[row.clone()]);
        copy(&mut self.dq_cmd, &trace.dq_cmd[row.clone()]);
        copy(&mut self.box_lo, &trace.dq_lo[row.clone()]);
        copy(&mut self.box_hi, &trace.dq_hi[row.clone()]);
        let measured = trace.q_true.len() >= row.end;
        copy(
            &mut self.q_meas,
            if measured {
                &trace.q_true[row.clone()]
            } else {
                &[]
            },
        );
        copy(
            &mut self.dq_meas,
            if measured { &trace.dq_true[row] } else { &[] },
        );
        self.twist_cmd
            .copy_from_slice(trace.twist_cmd[k].as_slice());
        self.twist_ach
            .copy_from_slice(trace.twist_ach[k].as_slice());
        self.scale = trace.scale[k];
        self.status = trace.status[k];
        self.saturated = trace.saturated[k];
        self.rcm_error_m = trace.rcm_error_m[k];
        self.insertion_depth_m = trace.insertion_depth_m[k];
        self.deviation_rad = trace.deviation_rad[k];
        self.estop = trace.estop[k];
        self.held = trace.held[k];
        self.rcm_lost = trace.rcm_lost[k];
        self.insertion_limited = trace.insertion_limited[k];
        self.port = trace.port.get(k).copied();
        self.wall_wrench = self.port.map(|p| (p.wall_force_n, p.wall_torque_n_m));
        self.cannula = cannula.copied();
    }
}
