//! log.csv: one row per control period, written as the run goes (buffered; flushed at the
//! end and whenever a run stops early). Numbers print in Rust's shortest round-trip form,
//! so the log of a scene is the same byte for byte on every run. Wall-clock timings are
//! not in it: `timing.csv` holds them, on request.

use std::io::{self, Write};

use crate::record::trace::Trace;
use crate::record::trace::TASK_NAMES;

/// The tip twists' columns are `tip_cmd.<c>` and `tip_ach.<c>` for these components.
pub const TWIST: [&str; 6] = ["vx", "vy", "vz", "wx", "wy", "wz"];
/// The physics plant's port measurement, in its columns' order.
pub const MEASURED: [&str; 4] = [
    "rcm_measured_m",
    "port_depth_m",
    "contact_force_n",
    "trocar_displacement_m",
];

/// The header: per-joint columns are `<quantity>.<joint name>`; `measured` adds the physics
/// plant's truth.
pub fn header(joint_names: &[String], measured: bool, acceleration: bool) -> String {
    let mut cols = vec!["t_s".to_string()];
    let bounds = if acceleration {
        ["ddq_lo", "ddq_hi"]
    } else {
        ["dq_lo", "dq_hi"]
    };
    for q in ["q_cmd", "dq_cmd", bounds[0], bounds[1]] {
        cols.extend(joint_names.iter().map(|j| format!("{q}.{j}")));
    }
    for t in TASK_NAMES {
        cols.push(format!("scale.{t}"));
        cols.push(format!("status.{t}"));
    }
    cols.push("saturated".into());
    cols.push("rcm_error_m".into());
    cols.push("insertion_depth_m".into());
    for w in ["cmd", "ach"] {
        cols.extend(TWIST.iter().map(|c| format!("tip_{w}.{c}")));
    }
    cols.push("deviation_rad".into());
    cols.push("estop".into());
    cols.push("held".into());
    cols.push("rcm_lost".into());
    cols.push("insertion_limited".into());
    if measured {
        for q in ["q_meas", "dq_meas"] {
            cols.extend(joint_names.iter().map(|j| format!("{q}.{j}")));
        }
        for c in MEASURED {
            cols.push(c.into());
        }
    }
    cols.join(",")
}

/// Writes period `k` of the trace as one CSV row.
pub fn write_row(w: &mut impl Write, trace: &Trace, k: usize) -> io::Result<()> {
    let n = trace.joints;
    write!(w, "{}", trace.t_s[k])?;
    for series in [&trace.q_cmd, &trace.dq_cmd, &trace.dq_lo, &trace.dq_hi] {
        for v in &series[k * n..(k + 1) * n] {
            write!(w, ",{v}")?;
        }
    }
    for t in 0..TASK_NAMES.len() {
        write!(w, ",{},{}", trace.scale[k][t], trace.status[k][t].name())?;
    }
    w.write_all(b",")?;
    let mask = trace.saturated[k];
    let mut first = true;
    for j in 0..n {
        if (mask >> j) & 1 == 1 {
            if !first {
                w.write_all(b";")?;
            }
            write!(w, "{j}")?;
            first = false;
        }
    }
    write!(
        w,
        ",{},{}",
        trace.rcm_error_m[k], trace.insertion_depth_m[k]
    )?;
    for tw in [&trace.twist_cmd[k], &trace.twist_ach[k]] {
        for v in tw.iter() {
            write!(w, ",{v}")?;
        }
    }
    write!(
        w,
        ",{},{},{},{},{}",
        trace.deviation_rad[k],
        u8::from(trace.estop[k]),
        u8::from(trace.held[k]),
        u8::from(trace.rcm_lost[k]),
        u8::from(trace.insertion_limited[k]),
    )?;
    if trace.measured() {
        for series in [&trace.q_true, &trace.dq_true] {
            for v in &series[k * n..(k + 1) * n] {
                write!(w, ",{v}")?;
            }
        }
        let p = &trace.port[k];
        write!(
            w,
            ",{},{},{},{}",
            p.lateral_offset_m, p.insertion_depth_m, p.contact_force_n, p.trocar_displacement_m
        )?;
    }
    writeln!(w)
}

/// timing.csv's header: the wall time of each period's controller step (µs), which differs
/// from run to run and so is kept out of log.csv; one row per period, written as it goes.
pub const TIMING_HEADER: &str = "t_s,solve_us";
