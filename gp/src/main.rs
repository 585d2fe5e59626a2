//! The `servogp` command line: a thin layer over the `gp` and `codegen` libraries.
//!
//! Each subcommand parses its arguments, calls the library, and prints either
//! a human-readable report or, with `--json`, one JSON object on stdout.
//! Errors go to stderr with exit code 2 (`diff` uses 1 for "different").

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    restore_sigpipe();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("servogp: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Lets a closed pipe end the process quietly, as for other Unix tools
/// (`servogp config | head -1`); Rust ignores SIGPIPE, and printing to a
/// closed stdout would then panic.
#[cfg(unix)]
fn restore_sigpipe() {
    // SAFETY: called first thing in `main`, before any other thread exists;
    // setting a signal's disposition to the default touches no Rust state.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn restore_sigpipe() {}
