//! Argument parsing and dispatch to the subcommands.

mod kinematics;
mod numbers;
mod scene;
mod solve;
mod video;

use std::fmt;
use std::path::PathBuf;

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
    /// Stopped by Ctrl-C after flushing what was written. Exit code 130.
    Interrupted,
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
            CliError::Interrupted => 130,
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
            CliError::Interrupted => f.write_str("interrupted; outputs so far are flushed"),
        }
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
    }
}

/// Reads a whole input file, naming it on failure.
pub fn read_input(path: &PathBuf) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|e| input_error(format!("{}: cannot read: {e}", path.display())))
}
