//! Argument parsing and dispatch to the subcommands.

mod campaign;
mod junit;
mod kinematics;
mod live_view;
mod numbers;
mod recording;
mod replay;
#[cfg(feature = "render")]
mod replay_log;
mod scene;
mod schema;
mod solve;
mod teleop;
mod video;
#[cfg(not(feature = "render"))]
mod without_render;

use std::fmt;
use std::path::Path;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "pivot",
    version,
    about = "Digital twin of an SNS-controlled surgical robot (Kinova Gen3 + instrument through a trocar)"
)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Forward kinematics and the point Jacobian of a URDF chain, as JSON.
    Kinematics(kinematics::KinematicsArgs),
    /// Solve a batch of SNS problems from a JSON file, one JSON line per problem.
    Solve(solve::SolveArgs),
    /// Run a scene: log.csv, summary.json and figures in the output directory.
    Run(scene::RunArgs),
    /// Run scenes headless and check their assertions (exit 1 if any fails).
    Check(scene::CheckArgs),
    /// Drive a scene live from a hand controller over UDP, paced to the wall clock.
    Teleop(teleop::TeleopArgs),
    /// Run seeded random variations of a scene in parallel, with statistics and
    /// assertions over them; shards for clusters and their merge.
    Campaign(campaign::CampaignArgs),
    /// Record a run already on disk (its log.csv and summary.json) as MCAP.
    Export(recording::ExportArgs),
    /// Write replay.html for a run already on disk (its log.csv and summary.json).
    Replay(replay::ReplayArgs),
    /// Print the JSON Schema of the scene format (for editors: scenes/README.md).
    Schema(schema::SchemaArgs),
}

/// A failure that ends the program, with the exit code it maps to.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a file, a field or an argument. Exit code 2.
    Input(String),
    /// Scene assertions failed (one line each). Exit code 1.
    Failed(Vec<String>),
    /// A run could not write its outputs or its controller could not start. Exit code 3.
    Run(String),
    /// Stopped by a signal (SIGINT, SIGTERM, SIGHUP) after flushing what was written.
    /// Exit code 128 + the signal's number: 130, 143, 129.
    Interrupted(i32),
    /// A run met a non-finite value and stopped there (outputs so far are written).
    /// Exit code 4.
    NonFinite(String),
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Failed(_) => 1,
            CliError::Run(_) => 3,
            CliError::Interrupted(signal) => (128 + signal).clamp(0, 255) as u8,
            CliError::NonFinite(_) => 4,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Run(m) => f.write_str(m),
            CliError::NonFinite(m) => write!(f, "stopped on a non-finite value: {m}"),
            CliError::Failed(lines) => {
                write!(f, "{} assertion(s) failed:", lines.len())?;
                for l in lines {
                    write!(f, "\n  {l}")?;
                }
                Ok(())
            }
            CliError::Interrupted(signal) => write!(
                f,
                "interrupted by {}; outputs so far are flushed",
                signal_name(*signal)
            ),
        }
    }
}

/// The conventional name of a stop signal.
fn signal_name(signal: i32) -> String {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    match signal {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        SIGHUP => "SIGHUP".into(),
        other => format!("signal {other}"),
    }
}

pub fn input_error(message: impl Into<String>) -> CliError {
    CliError::Input(message.into())
}

pub fn run(args: Args) -> Result<(), CliError> {
    match args.command {
        Command::Kinematics(a) => kinematics::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Run(a) => scene::run(a),
        Command::Check(a) => scene::check(a),
        Command::Teleop(a) => teleop::run(a),
        Command::Campaign(a) => campaign::run(a),
        Command::Export(a) => recording::export(a),
        Command::Replay(a) => replay::replay(a),
        Command::Schema(a) => schema::run(a),
    }
}

/// Reads a whole input file under the one text policy (UTF-8, a BOM skipped), naming the
/// file, and the line of a bad byte, on failure.
pub fn read_input(path: &Path) -> Result<String, CliError> {
    pivot_twin::text::read_text(path).map_err(|e| input_error(e.to_string()))
}
