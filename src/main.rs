//! `pivot`: the command-line front of the digital twin.
//!
//! Exit codes: 0 success, 1 a check failed (scene assertions), 2 bad input or arguments.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Args::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pivot: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
