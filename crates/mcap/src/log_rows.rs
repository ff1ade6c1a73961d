//! log.csv read back into [`PeriodRow`]s, for recording a run that is already on disk
//! (`pivot export`): the columns found by their header names, every number parsed as
//! written (Rust's shortest round-trip form, so the doubles are the run's own).

use pivot_sns::TaskStatus;
use pivot_twin::record::log::{MEASURED, TWIST};

use crate::row::PeriodRow;

/// Where each quantity sits in a log's rows.
#[derive(Clone, Debug)]
pub struct LogColumns {
    q_cmd: Vec<usize>,
    dq_cmd: Vec<usize>,
    box_lo: Vec<usize>,
    box_hi: Vec<usize>,
    q_meas: Vec<usize>,
    dq_meas: Vec<usize>,
    twist_cmd: Vec<usize>,
    twist_ach: Vec<usize>,
    /// t_s, scale.rcm, status.rcm, scale.tip, status.tip, saturated, rcm_error_m,
    /// insertion_depth_m, deviation_rad, estop, held, rcm_lost, insertion_limited.
    single: [usize; 13],
    /// rcm_measured_m, port_depth_m, contact_force_n, trocar_displacement_m.
    port: Option<[usize; 4]>,
}

const SINGLE: [&str; 13] = [
    "t_s",
    "scale.rcm",
    "status.rcm",
    "scale.tip",
    "status.tip",
    "saturated",
    "rcm_error_m",
    "insertion_depth_m",
    "deviation_rad",
    "estop",
    "held",
    "rcm_lost",
    "insertion_limited",
];

impl LogColumns {
    /// The columns of `header` for the chain's `joints`, or which one is missing.
    pub fn new(header: &str, joints: &[String]) -> Result<LogColumns, String> {
        let names: Vec<&str> = header.trim_end().split(',').collect();
        let find = |name: &str| {
            names
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| format!("log.csv has no column {name}"))
        };
        let per_joint = |prefix: &str| -> Result<Vec<usize>, String> {
            joints
                .iter()
                .map(|j| find(&format!("{prefix}.{j}")))
                .collect()
        };
        let either = |a: &str, b: &str| per_joint(a).or_else(|_| per_joint(b));
        let twist = |w: &str| -> Result<Vec<usize>, String> {
            TWIST
                .iter()
                .map(|c| find(&format!("tip_{w}.{c}")))
                .collect()
        };
        let mut single = [0; 13];
        for (slot, name) in single.iter_mut().zip(SINGLE) {
            *slot = find(name)?;
        }
        let measured = names.iter().any(|n| n.starts_with("q_meas."));
        let port = match measured {
            true => {
                let mut p = [0; 4];
                for (slot, name) in p.iter_mut().zip(MEASURED) {
                    *slot = find(name)?;
                }
                Some(p)
            }
            false => None,
        };
        Ok(LogColumns {
            q_cmd: per_joint("q_cmd")?,
            dq_cmd: per_joint("dq_cmd")?,
            box_lo: either("dq_lo", "ddq_lo")?,
            box_hi: either("dq_hi", "ddq_hi")?,
            q_meas: if measured {
                per_joint("q_meas")?
            } else {
                Vec::new()
            },
            dq_meas: if measured {
                per_joint("dq_meas")?
            } else {
                Vec::new()
            },
            twist_cmd: twist("cmd")?,
            twist_ach: twist("ach")?,
            single,
            port,
        })
    }

    /// One data line into `row` (its cannula unknown: the log does not hold it).
    pub fn fill(
        &self,
        line: &str,
        row: &mut PeriodRow,
        cells: &mut Vec<usize>,
    ) -> Result<(), String> {
        cells.clear();
        cells.push(0);
        cells.extend(line.match_indices(',').map(|(i, _)| i + 1));
        let cell = |c: usize| -> &str {
            // A short line (cut mid-write) has no cell here: empty, refused as a number.
            let Some(&start) = cells.get(c) else {
                return "";
            };
            let end = cells.get(c + 1).map_or(line.len(), |e| e - 1);
            line.get(start..end).unwrap_or("").trim_end()
        };
        let number = |c: usize| -> Result<f64, String> {
            cell(c)
                .parse()
                .map_err(|_| format!("column {}: {:?} is not a number", c + 1, cell(c)))
        };
        let numbers = |to: &mut Vec<f64>, columns: &[usize]| -> Result<(), String> {
            to.clear();
            for &c in columns {
                to.push(number(c)?);
            }
            Ok(())
        };
        let s = &self.single;
        row.t_s = number(s[0])?;
        numbers(&mut row.q_cmd, &self.q_cmd)?;
        numbers(&mut row.dq_cmd, &self.dq_cmd)?;
        numbers(&mut row.box_lo, &self.box_lo)?;
        numbers(&mut row.box_hi, &self.box_hi)?;
        numbers(&mut row.q_meas, &self.q_meas)?;
        numbers(&mut row.dq_meas, &self.dq_meas)?;
        for (i, &c) in self.twist_cmd.iter().enumerate() {
            row.twist_cmd[i] = number(c)?;
        }
        for (i, &c) in self.twist_ach.iter().enumerate() {
            row.twist_ach[i] = number(c)?;
        }
        for (t, (scale, status)) in [(s[1], s[2]), (s[3], s[4])].into_iter().enumerate() {
            row.scale[t] = number(scale)?;
            row.status[t] = status_named(cell(status), row.scale[t])?;
        }
        row.saturated = 0;
        for j in cell(s[5]).split(';').filter(|j| !j.is_empty()) {
            let j: u32 = j.parse().map_err(|_| format!("saturated: {j:?}"))?;
            row.saturated |= 1u64.checked_shl(j).unwrap_or(0);
        }
        row.rcm_error_m = number(s[6])?;
        row.insertion_depth_m = number(s[7])?;
        row.deviation_rad = number(s[8])?;
        let flag = |c: usize| match cell(c) {
            "1" => Ok(true),
            "0" => Ok(false),
            other => Err(format!(
                "column {}: {other:?} is not a flag (0 or 1)",
                c + 1
            )),
        };
        (row.estop, row.held, row.rcm_lost, row.insertion_limited) =
            (flag(s[9])?, flag(s[10])?, flag(s[11])?, flag(s[12])?);
        row.port = match &self.port {
            Some(p) => Some(pivot_physics::PortMeasurement {
                lateral_offset_m: number(p[0])?,
                insertion_depth_m: number(p[1])?,
                contact_force_n: number(p[2])?,
                trocar_displacement_m: number(p[3])?,
                // log.csv does not hold the body wall's wrench.
                ..Default::default()
            }),
            None => None,
        };
        row.wall_wrench = None;
        row.cannula = None;
        Ok(())
    }
}

fn status_named(name: &str, scale: f64) -> Result<TaskStatus, String> {
    Ok(match name {
        "met" => TaskStatus::Met,
        "scaled" => TaskStatus::Scaled(scale),
        "conflict" => TaskStatus::Conflict,
        "infeasible" => TaskStatus::Infeasible,
        other => return Err(format!("unknown task status {other:?}")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> String {
        let mut cols = vec!["t_s".to_string()];
        for q in ["q_cmd", "dq_cmd", "dq_lo", "dq_hi"] {
            cols.push(format!("{q}.j1"));
        }
        for t in ["rcm", "tip"] {
            cols.push(format!("scale.{t}"));
            cols.push(format!("status.{t}"));
        }
        cols.extend(["saturated", "rcm_error_m", "insertion_depth_m"].map(String::from));
        for w in ["cmd", "ach"] {
            cols.extend(TWIST.iter().map(|c| format!("tip_{w}.{c}")));
        }
        cols.extend(
            [
                "deviation_rad",
                "estop",
                "held",
                "rcm_lost",
                "insertion_limited",
            ]
            .map(String::from),
        );
        cols.join(",")
    }

    /// A row as the log writes it reads back to the same numbers; a broken one is an
    /// error naming its column, a missing column is named too.
    #[test]
    fn rows_read_back_and_bad_ones_are_located() {
        let joints = vec!["j1".to_string()];
        let columns = LogColumns::new(&header(), &joints).unwrap();
        let line = "0.25,0.1,-0.2,-inf,inf,1,met,0.5,scaled,0,1e-5,0.12,\
                    1,2,3,4,5,6,0.1,0.2,0.3,0.4,0.5,0.6,0.01,0,1,0,1";
        let mut row = PeriodRow::new(1);
        let mut cells = Vec::new();
        columns.fill(line, &mut row, &mut cells).unwrap();
        assert_eq!((row.t_s, row.q_cmd[0], row.dq_cmd[0]), (0.25, 0.1, -0.2));
        assert_eq!(
            (row.box_lo[0], row.box_hi[0]),
            (f64::NEG_INFINITY, f64::INFINITY)
        );
        assert_eq!(row.status, [TaskStatus::Met, TaskStatus::Scaled(0.5)]);
        assert_eq!(row.saturated, 1);
        assert_eq!(row.twist_ach, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
        assert!(!row.estop && row.held && !row.rcm_lost && row.insertion_limited);
        let bad = line.replacen("0.12", "x", 1);
        let e = columns.fill(&bad, &mut row, &mut cells).unwrap_err();
        assert!(e.contains("column 12") && e.contains("\"x\""), "{e}");
        // A line cut short (a run killed mid-write) is refused, wherever the cut falls:
        // the last cell is a one-digit flag, so any cut empties or drops a cell.
        for cut in 1..line.len() {
            let short = &line[..line.len() - cut];
            assert!(
                columns.fill(short, &mut row, &mut cells).is_err(),
                "{short:?} read"
            );
        }
        let e = columns
            .fill(&line[..line.len() - 2], &mut row, &mut cells)
            .unwrap_err();
        assert!(e.contains("column 29"), "{e}");
        let e = LogColumns::new("t_s,q_cmd.j1", &joints).unwrap_err();
        assert!(e.contains("has no column scale.rcm"), "{e}");
    }
}
