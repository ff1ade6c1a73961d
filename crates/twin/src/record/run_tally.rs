//! The summary's figures kept period by period as the trace records them: what lets a
//! summary be written without every row in memory (see `summary.rs` for each figure's
//! meaning, `tally.rs` for the accumulators).

use nalgebra::Vector6;
use pivot_physics::PortMeasurement;
use pivot_sns::TaskStatus;

use crate::record::path_summary::PathKeeping;
use crate::record::tally::{
    Episodes, Histogram, Oscillations, Peak, SquareSum, StatusFlips, OSCILLATION_WINDOW_S,
};

/// The summary's figures, accumulated period by period (see `summary.rs` for their
/// meaning): what lets a summary be written without every row in memory.
#[derive(Clone, Debug)]
pub struct RunTally {
    pub periods: usize,
    pub rcm: Peak,
    pub rcm_square: SquareSum,
    pub rcm_after_settling_max_m: f64,
    pub deviation: Peak,
    pub deviation_square: SquareSum,
    pub commanded_path_m: f64,
    pub achieved_path_m: f64,
    pub path: PathKeeping,
    pub min_scale: [Peak; 2],
    pub scaled_periods: [usize; 2],
    pub infeasible_periods: [usize; 2],
    pub conflict_periods: [usize; 2],
    pub periods_with_saturation: usize,
    pub saturated_per_joint: Vec<usize>,
    /// E-stop and RCM-loss episodes, each with its largest model RCM error.
    pub estop: Episodes,
    pub rcm_lost: Episodes,
    /// Periods whose RCM task was short without being a loss, and the largest error one
    /// of them predicted within a stop (m).
    pub rcm_short_periods: usize,
    pub rcm_short_worst_predicted_m: f64,
    pub held_periods: usize,
    /// Insertion depth: smallest, largest, and periods held at the range.
    pub insertion_min_m: f64,
    pub insertion_max_m: f64,
    pub insertion_limited_periods: usize,
    pub oscillations: [Oscillations; 2],
    pub status_flips: [StatusFlips; 2],
    /// Controller step wall times (µs).
    pub solve_us: Histogram,
    /// Physics plant: the measured port offset, contact force and cannula displacement.
    pub offset: Peak,
    pub offset_square: SquareSum,
    pub force: Peak,
    pub displacement: Peak,
    period_s: f64,
    settling_s: f64,
    cos_off_direction: f64,
}

/// One period as the tally counts it.
pub(crate) struct TallyRow<'a> {
    /// The period's start time (s).
    pub t: f64,
    /// Task scales and statuses: RCM, tip.
    pub scale: [f64; 2],
    pub status: [TaskStatus; 2],
    /// Bit j set: joint j saturated.
    pub saturated: u64,
    /// The model RCM error and the insertion depth (m).
    pub rcm_m: f64,
    pub depth_m: f64,
    /// Commanded and achieved tip twists (base frame).
    pub twists: (&'a Vector6<f64>, &'a Vector6<f64>),
    /// The angle between them (rad).
    pub deviation: f64,
    /// E-stop, held, RCM lost, insertion limited.
    pub flags: [bool; 4],
    /// The controller's step time (µs).
    pub solve_us: f64,
}

impl RunTally {
    /// Nothing counted yet, for a `joints`-joint robot at period `period_s` (s), the RCM
    /// error counting after `settling_s` (s), and off direction beyond
    /// `off_direction_deg`.
    pub fn new(joints: usize, period_s: f64, settling_s: f64, off_direction_deg: f64) -> Self {
        Self {
            periods: 0,
            rcm: Peak::default(),
            rcm_square: SquareSum::default(),
            rcm_after_settling_max_m: 0.0,
            deviation: Peak::default(),
            deviation_square: SquareSum::default(),
            commanded_path_m: 0.0,
            achieved_path_m: 0.0,
            path: PathKeeping::start(off_direction_deg),
            // Scales start at 1 (a run without periods is unscaled), as a minimum.
            min_scale: [Peak {
                value: -1.0,
                at_s: 0.0,
            }; 2],
            scaled_periods: [0; 2],
            infeasible_periods: [0; 2],
            conflict_periods: [0; 2],
            periods_with_saturation: 0,
            saturated_per_joint: vec![0; joints],
            estop: Episodes::default(),
            rcm_lost: Episodes::default(),
            rcm_short_periods: 0,
            rcm_short_worst_predicted_m: 0.0,
            held_periods: 0,
            insertion_min_m: f64::INFINITY,
            insertion_max_m: 0.0,
            insertion_limited_periods: 0,
            oscillations: [Oscillations::default(); 2],
            status_flips: [StatusFlips::default(); 2],
            solve_us: Histogram::new(),
            offset: Peak::default(),
            offset_square: SquareSum::default(),
            force: Peak::default(),
            displacement: Peak::default(),
            period_s,
            settling_s,
            cos_off_direction: off_direction_deg.to_radians().cos(),
        }
    }

    /// The smallest scale of task `i` and when (1 at 0 s when it never dropped below 1).
    pub fn min_scale(&self, i: usize) -> (f64, f64) {
        (-self.min_scale[i].value, self.min_scale[i].at_s)
    }

    /// The smallest insertion depth (0 for a run without periods).
    pub fn insertion_min(&self) -> f64 {
        if self.periods == 0 {
            0.0
        } else {
            self.insertion_min_m
        }
    }

    /// Counts one period.
    pub(crate) fn add(&mut self, row: TallyRow) {
        let TallyRow {
            t,
            scale,
            status,
            saturated,
            rcm_m,
            depth_m,
            twists,
            deviation,
            flags,
            solve_us,
        } = row;
        let [estop, held, rcm_lost, insertion_limited] = flags;
        self.periods += 1;
        self.rcm.add(rcm_m, t);
        self.rcm_square.add(rcm_m);
        if t >= self.settling_s {
            self.rcm_after_settling_max_m = self.rcm_after_settling_max_m.max(rcm_m);
        }
        self.deviation.add(deviation, t);
        self.deviation_square.add(deviation);
        let (cmd, ach) = twists;
        self.commanded_path_m += cmd.fixed_rows::<3>(0).norm() * self.period_s;
        self.achieved_path_m += ach.fixed_rows::<3>(0).norm() * self.period_s;
        self.path
            .add(cmd, ach, t, self.period_s, self.cos_off_direction);
        for task in 0..2 {
            // A minimum kept as the peak of the negated scale (1 → −1 to start).
            self.min_scale[task].add(-scale[task], t);
            match status[task] {
                TaskStatus::Scaled(_) => self.scaled_periods[task] += 1,
                TaskStatus::Infeasible => {
                    self.scaled_periods[task] += 1;
                    self.infeasible_periods[task] += 1;
                }
                TaskStatus::Conflict => self.conflict_periods[task] += 1,
                TaskStatus::Met => {}
            }
            self.oscillations[task].add(scale[task], t, OSCILLATION_WINDOW_S);
            self.status_flips[task].add(status[task]);
        }
        self.periods_with_saturation += usize::from(saturated != 0);
        for (j, c) in self.saturated_per_joint.iter_mut().enumerate() {
            *c += ((saturated >> j) & 1) as usize;
        }
        self.estop.add(estop, t, rcm_m);
        self.rcm_lost.add(rcm_lost, t, rcm_m);
        self.held_periods += usize::from(held);
        self.insertion_min_m = self.insertion_min_m.min(depth_m);
        self.insertion_max_m = self.insertion_max_m.max(depth_m);
        self.insertion_limited_periods += usize::from(insertion_limited);
        self.solve_us.add(solve_us);
    }

    /// Counts a period of the one just added as RCM-short, predicting `predicted_m`.
    pub(crate) fn add_rcm_short(&mut self, predicted_m: f64) {
        self.rcm_short_periods += 1;
        self.rcm_short_worst_predicted_m = self.rcm_short_worst_predicted_m.max(predicted_m);
    }

    /// Counts the physics plant's port measurement of the period just added.
    pub(crate) fn add_port(&mut self, t: f64, port: &PortMeasurement) {
        self.offset.add(port.lateral_offset_m, t);
        self.offset_square.add(port.lateral_offset_m);
        self.force.add(port.contact_force_n, t);
        self.displacement.add(port.trocar_displacement_m, t);
    }
}
