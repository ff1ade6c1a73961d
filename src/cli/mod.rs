//! Argument parsing and dispatch to the subcommands.

mod kinematics;
mod numbers;
mod solve;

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
}

/// A failure that ends the program, with the exit code it maps to.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a file, a field or an argument. Exit code 2.
    Input(String),
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) => f.write_str(m),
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
    }
}

/// Reads a whole input file, naming it on failure.
pub fn read_input(path: &PathBuf) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|e| input_error(format!("{}: cannot read: {e}", path.display())))
}
