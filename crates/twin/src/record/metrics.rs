//! The metrics a scene or a campaign can bound, in one table: each metric's name in
//! summary.json, whether only the physics plant measures it, and how to read it off a
//! summary. Adding a metric is adding a row.

use crate::record::summary::Summary;

/// A metric's value and when it was reached: the time of the extreme, or of the first
/// offending period for counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    pub value: f64,
    pub at_s: Option<f64>,
}

/// One row of the table.
pub struct MetricInfo {
    /// The name as in summary.json (`scaling.min_scale.tip` for element 1 of an array).
    pub name: &'static str,
    /// Measured on the physics plant only (NaN, never passing, on the ideal one).
    pub physics: bool,
    /// The value and when it was reached: the time of the extreme, or of the first
    /// offending period for counts.
    pub read: fn(&Summary) -> Reading,
}

fn count(n: usize, first: Option<f64>) -> Reading {
    Reading {
        value: n as f64,
        at_s: first,
    }
}

fn value(value: f64) -> Reading {
    Reading { value, at_s: None }
}

fn peak(value: f64, at_s: f64) -> Reading {
    Reading {
        value,
        at_s: Some(at_s),
    }
}

const NOT_MEASURED: Reading = Reading {
    value: f64::NAN,
    at_s: None,
};

/// Every metric, in the order summaries and error messages list them.
pub static METRICS: [MetricInfo; 32] = [
    MetricInfo {
        name: "rcm.model_max_m",
        physics: false,
        read: |s| peak(s.rcm.model_max_m, s.rcm.model_max_at_s),
    },
    MetricInfo {
        name: "rcm.model_rms_m",
        physics: false,
        read: |s| value(s.rcm.model_rms_m),
    },
    MetricInfo {
        name: "tip.deviation_max_rad",
        physics: false,
        read: |s| peak(s.tip.deviation_max_rad, s.tip.deviation_max_at_s),
    },
    MetricInfo {
        name: "tip.deviation_rms_rad",
        physics: false,
        read: |s| value(s.tip.deviation_rms_rad),
    },
    MetricInfo {
        name: "violations.position",
        physics: false,
        read: |s| count(s.violations.position, s.violations.first_s[0]),
    },
    MetricInfo {
        name: "violations.velocity",
        physics: false,
        read: |s| count(s.violations.velocity, s.violations.first_s[1]),
    },
    MetricInfo {
        name: "violations.acceleration",
        physics: false,
        read: |s| count(s.violations.acceleration, s.violations.first_s[2]),
    },
    MetricInfo {
        name: "scaling.min_scale.rcm",
        physics: false,
        read: |s| peak(s.scaling.min_scale[0], s.scaling.min_scale_at_s[0]),
    },
    MetricInfo {
        name: "scaling.min_scale.tip",
        physics: false,
        read: |s| peak(s.scaling.min_scale[1], s.scaling.min_scale_at_s[1]),
    },
    MetricInfo {
        name: "scaling.scaled_periods.rcm",
        physics: false,
        read: |s| count(s.scaling.scaled_periods[0], None),
    },
    MetricInfo {
        name: "scaling.scaled_periods.tip",
        physics: false,
        read: |s| count(s.scaling.scaled_periods[1], None),
    },
    MetricInfo {
        name: "saturation.periods_with_saturation",
        physics: false,
        read: |s| count(s.saturation.periods_with_saturation, None),
    },
    MetricInfo {
        name: "acceleration_beyond_amax",
        physics: false,
        read: |s| count(s.acceleration_beyond_amax, s.violations.first_s[2]),
    },
    MetricInfo {
        name: "estop.events",
        physics: false,
        read: |s| {
            count(
                s.estop.events.len(),
                s.estop.events.first().map(|e| e.start_s),
            )
        },
    },
    MetricInfo {
        name: "estop.periods",
        physics: false,
        read: |s| count(s.estop.periods, None),
    },
    MetricInfo {
        name: "scale_oscillations",
        physics: false,
        read: |s| count(s.scale_oscillations, None),
    },
    MetricInfo {
        name: "rcm.lost_events",
        physics: false,
        read: |s| count(s.rcm.lost.len(), s.rcm.lost.first().map(|e| e.start_s)),
    },
    MetricInfo {
        name: "rcm.after_settling_max_m",
        physics: false,
        read: |s| value(s.rcm.after_settling_max_m),
    },
    MetricInfo {
        name: "insertion.min_m",
        physics: false,
        read: |s| value(s.insertion.min_m),
    },
    MetricInfo {
        name: "insertion.max_m",
        physics: false,
        read: |s| value(s.insertion.max_m),
    },
    MetricInfo {
        name: "insertion.periods_at_bound",
        physics: false,
        read: |s| count(s.insertion.periods_at_bound, None),
    },
    MetricInfo {
        name: "tip.off_direction_periods",
        physics: false,
        read: |s| count(s.tip.path.off_direction_periods, None),
    },
    MetricInfo {
        name: "tip.max_off_path_m",
        physics: false,
        read: |s| Reading {
            value: s.tip.path.max_off_path_m,
            at_s: s.tip.path.max_off_path_at_s,
        },
    },
    MetricInfo {
        name: "tip.frozen_periods",
        physics: false,
        read: |s| count(s.tip.path.frozen_periods, None),
    },
    MetricInfo {
        name: "estop.rcm_max_m",
        physics: false,
        read: |s| value(s.estop.rcm_max_m),
    },
    MetricInfo {
        name: "rcm.measured_max_m",
        physics: true,
        read: |s| Reading {
            value: s.rcm.measured_max_m.unwrap_or(f64::NAN),
            at_s: s.rcm.measured_max_at_s,
        },
    },
    MetricInfo {
        name: "rcm.measured_rms_m",
        physics: true,
        read: |s| value(s.rcm.measured_rms_m.unwrap_or(f64::NAN)),
    },
    MetricInfo {
        name: "trocar.max_force_n",
        physics: true,
        read: |s| match &s.trocar {
            Some(t) => peak(t.max_force_n, t.max_force_at_s),
            None => NOT_MEASURED,
        },
    },
    MetricInfo {
        name: "trocar.max_displacement_m",
        physics: true,
        read: |s| match &s.trocar {
            Some(t) => peak(t.max_displacement_m, t.max_displacement_at_s),
            None => NOT_MEASURED,
        },
    },
    MetricInfo {
        name: "tracking.max_joint_error_rad",
        physics: true,
        read: |s| match &s.tracking {
            Some(t) => peak(t.max_joint_error_rad, t.max_joint_error_at_s),
            None => NOT_MEASURED,
        },
    },
    MetricInfo {
        name: "measured_violations.position",
        physics: true,
        read: |s| match &s.measured_violations {
            Some(m) => count(m.position, m.first_s[0]),
            None => NOT_MEASURED,
        },
    },
    MetricInfo {
        name: "measured_violations.velocity",
        physics: true,
        read: |s| match &s.measured_violations {
            Some(m) => count(m.velocity, m.first_s[1]),
            None => NOT_MEASURED,
        },
    },
];
