//! A log.csv on disk fed to a replay period by period: the columns found by their header
//! names (as `pivot export` reads them), the cannula at rest (the log does not hold its
//! pose), and no crossing marks (the log does not judge limits; summary.json counts them).

use std::io::{BufRead, BufReader};
use std::path::Path;

use pivot_mcap::log_rows::LogColumns;
use pivot_mcap::row::PeriodRow;
use pivot_twin::Scene;
use pivot_view::period::flag;
use pivot_view::{Replay, ViewPeriod};

use super::CliError;

/// Every row of `run_dir`'s log.csv pushed into `replay`; the replay and the rows read.
pub fn read(
    run_dir: &Path,
    scene: &Scene,
    mut replay: Replay,
) -> Result<(Replay, usize), CliError> {
    let path = run_dir.join("log.csv");
    let at = |line: usize, message: String| match line {
        0 => CliError::Input(format!("{}: {message}", path.display())),
        n => CliError::Input(format!("{}:{n}: {message}", path.display())),
    };
    let file = std::fs::File::open(&path).map_err(|e| at(0, e.to_string()))?;
    let mut lines = BufReader::new(file).lines();
    let header = match lines.next() {
        Some(Ok(h)) => h,
        _ => return Err(at(1, "no header line".into())),
    };
    let columns = LogColumns::new(&header, &scene.joint_names()).map_err(|m| at(1, m))?;
    let mut row = PeriodRow::new(scene.chain.dof());
    let mut cells = Vec::new();
    let mut periods = 0;
    let mut lines = lines.enumerate().peekable();
    while let Some((i, line)) = lines.next() {
        let line = line.map_err(|e| at(i + 2, e.to_string()))?;
        if let Err(m) = columns.fill(&line, &mut row, &mut cells) {
            // A run killed outright can leave half a last line: the page shows the rest.
            if lines.peek().is_none() && periods > 0 {
                eprintln!(
                    "warning: {}:{}: {m}; the page ends before it",
                    path.display(),
                    i + 2
                );
                break;
            }
            return Err(at(i + 2, m));
        }
        replay.push(&view_period(&row));
        periods += 1;
    }
    Ok((replay, periods))
}

fn view_period(row: &PeriodRow) -> ViewPeriod<'_> {
    let bits = [
        (row.estop, flag::ESTOP),
        (row.held, flag::HELD),
        (row.rcm_lost, flag::RCM_LOST),
        (row.insertion_limited, flag::INSERTION_LIMITED),
    ];
    ViewPeriod {
        t_s: row.t_s,
        q: if row.q_meas.is_empty() {
            &row.q_cmd
        } else {
            &row.q_meas
        },
        q_cmd: &row.q_cmd,
        cannula: None,
        scale: row.scale,
        status: row.status,
        saturated: row.saturated,
        rcm_error_m: row.rcm_error_m,
        rcm_measured_m: row.port.map(|p| p.lateral_offset_m),
        insertion_depth_m: row.insertion_depth_m,
        deviation_rad: row.deviation_rad,
        flags: bits.iter().filter(|b| b.0).fold(0, |a, b| a | b.1),
    }
}
