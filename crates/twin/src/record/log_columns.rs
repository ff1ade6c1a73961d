//! log.csv by column instead of by row: each of its columns as one array over the trace's
//! rows, named as in its header, for callers that want arrays (the Python package) rather
//! than text. The values are the ones the CSV prints, unrounded.

use crate::record::log::header;
use crate::record::trace::{Trace, TASK_NAMES};

/// One column's values, one per row of the trace.
#[derive(Clone, Debug, PartialEq)]
pub enum ColumnValues {
    /// Numbers (SI units, as the column's name says).
    Real(Vec<f64>),
    /// 0/1 flags (`estop`, `held`, `rcm_lost`, `insertion_limited`).
    Flag(Vec<bool>),
    /// A task's status (`met`, `scaled`, …).
    Status(Vec<&'static str>),
    /// The saturated joints as a bit mask, joint j at bit j (the CSV lists them `0;3`).
    Mask(Vec<u64>),
}

/// A named column of log.csv.
#[derive(Clone, Debug, PartialEq)]
pub struct LogColumn {
    pub name: String,
    pub values: ColumnValues,
}

/// Every column of the log the trace's run would write, in the header's order.
pub fn columns(trace: &Trace, joint_names: &[String], acceleration: bool) -> Vec<LogColumn> {
    let mut values = Vec::new();
    values.push(ColumnValues::Real(trace.t_s.clone()));
    for series in [&trace.q_cmd, &trace.dq_cmd, &trace.dq_lo, &trace.dq_hi] {
        per_joint(&mut values, series, trace.joints);
    }
    for t in 0..TASK_NAMES.len() {
        values.push(ColumnValues::Real(
            trace.scale.iter().map(|s| s[t]).collect(),
        ));
        let names = trace.status.iter().map(|s| s[t].name()).collect();
        values.push(ColumnValues::Status(names));
    }
    values.push(ColumnValues::Mask(trace.saturated.clone()));
    values.push(ColumnValues::Real(trace.rcm_error_m.clone()));
    values.push(ColumnValues::Real(trace.insertion_depth_m.clone()));
    for twists in [&trace.twist_cmd, &trace.twist_ach] {
        for c in 0..6 {
            values.push(ColumnValues::Real(twists.iter().map(|w| w[c]).collect()));
        }
    }
    values.push(ColumnValues::Real(trace.deviation_rad.clone()));
    for flags in [
        &trace.estop,
        &trace.held,
        &trace.rcm_lost,
        &trace.insertion_limited,
    ] {
        values.push(ColumnValues::Flag(flags.clone()));
    }
    if trace.measured() {
        for series in [&trace.q_true, &trace.dq_true] {
            per_joint(&mut values, series, trace.joints);
        }
        let port = |f: fn(&pivot_physics::PortMeasurement) -> f64| {
            ColumnValues::Real(trace.port.iter().map(f).collect())
        };
        values.push(port(|p| p.lateral_offset_m));
        values.push(port(|p| p.insertion_depth_m));
        values.push(port(|p| p.contact_force_n));
        values.push(port(|p| p.trocar_displacement_m));
    }
    let head = header(joint_names, trace.measured(), acceleration);
    let names: Vec<&str> = head.split(',').collect();
    assert_eq!(
        names.len(),
        values.len(),
        "log columns follow log.csv's header"
    );
    names
        .into_iter()
        .zip(values)
        .map(|(name, values)| LogColumn {
            name: name.to_string(),
            values,
        })
        .collect()
}

/// A row-major per-joint series (`rows × joints`) as one column per joint.
fn per_joint(values: &mut Vec<ColumnValues>, series: &[f64], joints: usize) {
    for j in 0..joints {
        let column = series.iter().skip(j).step_by(joints.max(1)).copied();
        values.push(ColumnValues::Real(column.collect()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{run, RunOptions, Scene};

    /// Each column, printed as log.csv prints it, is that column of the CSV file.
    #[test]
    fn columns_print_as_the_csv() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes/paper-velocity.toml");
        let sets = ["duration_s=1.2".to_string()];
        let scene = Scene::load(&file, &sets).unwrap();
        let result = run(&scene, RunOptions::default()).unwrap();
        let trace = &result.trace;
        let cols = columns(trace, &scene.joint_names(), false);
        let mut csv = Vec::new();
        for k in 0..trace.len() {
            crate::record::log::write_row(&mut csv, trace, k).unwrap();
        }
        let csv = String::from_utf8(csv).unwrap();
        for (k, line) in csv.lines().enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), cols.len());
            for (cell, col) in cells.iter().zip(&cols) {
                let printed = match &col.values {
                    ColumnValues::Real(v) => v[k].to_string(),
                    ColumnValues::Flag(v) => u8::from(v[k]).to_string(),
                    ColumnValues::Status(v) => v[k].to_string(),
                    ColumnValues::Mask(v) => (0..64)
                        .filter(|j| (v[k] >> j) & 1 == 1)
                        .map(|j| j.to_string())
                        .collect::<Vec<_>>()
                        .join(";"),
                };
                assert_eq!(*cell, printed, "{} at row {k}", col.name);
            }
        }
    }
}
