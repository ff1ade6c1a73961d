//! `pivot schema`: the JSON Schema of the scene format, for editors and CI linters.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::{input_error, CliError};

#[derive(Args, Debug)]
pub struct SchemaArgs {
    /// Write the schema to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: SchemaArgs) -> Result<(), CliError> {
    let schema = pivot_twin::scene::scene_json_schema();
    let mut text = serde_json::to_string_pretty(&schema).expect("a JSON value serializes");
    text.push('\n');
    match args.out {
        Some(path) => {
            std::fs::write(&path, text).map_err(|e| input_error(format!("{}: {e}", path.display())))
        }
        None => {
            // A closed pipe (`pivot schema | head`) is not an error worth a message.
            let _ = std::io::stdout().lock().write_all(text.as_bytes());
            Ok(())
        }
    }
}
