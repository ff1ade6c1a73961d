//! `pivot`: the command-line front of the digital twin.
//!
//! Exit codes: 0 success, 1 a check failed (scene assertions), 2 bad input or arguments,
//! 3 outputs could not be made (files, rendering), 4 a run stopped on a non-finite value,
//! 130 / 143 / 129 stopped by SIGINT / SIGTERM / SIGHUP (128 + the signal).

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    quiet_headless_vulkan();
    end_quietly_on_a_closed_pipe();
    let args = cli::Args::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pivot: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// `pivot solve ... | head` closes the pipe early. Rust ignores SIGPIPE, so the next print
/// would panic; a command-line tool ends quietly instead, as with the default action. Runs
/// write their files before they print, so nothing is lost.
fn end_quietly_on_a_closed_pipe() {
    // SAFETY: restoring a signal's default action at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Mesa's Vulkan device-select layer asks the display server which GPU to prefer and, on
/// a headless machine (no `XDG_RUNTIME_DIR`), prints an error line for each attempt. With
/// no display there is nothing to prefer: the layer is switched off. Done first thing,
/// while the process has one thread, because setting the environment later is racy.
fn quiet_headless_vulkan() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}
