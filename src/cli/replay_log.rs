//! A log.csv on disk fed to a replay period by period: the columns found by their header
//! names (as `pivot export` reads them), the cannula at rest (the log does not hold its
//! pose), and no crossing marks (the log does not judge limits; summary.json counts them).

use std::path::Path;

use pivot_mcap::log_file::LogFile;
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
    let located = |e: pivot_mcap::RecordingError| CliError::Input(e.to_string());
    let mut log = LogFile::open(&run_dir.join("log.csv"), &scene.joint_names()).map_err(located)?;
    let mut row = PeriodRow::new(scene.chain.dof());
    let mut cells = Vec::new();
    let mut periods = 0;
    while let Some(line) = log.next_line() {
        let (n, line) = line.map_err(located)?;
        if let Err(m) = log.columns.fill(&line, &mut row, &mut cells) {
            // A run killed outright can leave half a last line: the page shows the rest.
            if log.at_end() && periods > 0 {
                eprintln!("warning: {}; the page ends before it", log.error(n, m));
                break;
            }
            return Err(located(log.error(n, m)));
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
