//! The command line's and the whole repository's tests, one module per subject in a single
//! test binary (one link step instead of one per file); `common` holds what several of them
//! share. `cargo test --test suite <module>` runs one subject.

mod architecture;
mod campaign;
mod cli;
mod common;
mod junit;
mod mutations;
mod recording;
mod reference;
mod regressions;
mod replay;
mod scenes;
mod schema;
mod signals;
mod stop_on_path;
mod teleop;
mod video;
