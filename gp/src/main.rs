//! The `servogp` command line: a thin layer over the `gp` and `codegen` libraries.
//!
//! Each subcommand parses its arguments, calls the library, and prints either
//! a human-readable report or, with `--json`, one JSON object on stdout.
//! Errors go to stderr with exit code 2 (`diff` uses 1 for "different").

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("servogp: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
