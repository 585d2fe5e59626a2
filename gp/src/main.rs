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
            eprintln!("servogp: error: {}", error_chain(&e));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes joined by `: `, leaving out a cause whose text
/// the message already holds (many errors name their source in their own
/// text, and printing it again would repeat the OS error).
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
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
