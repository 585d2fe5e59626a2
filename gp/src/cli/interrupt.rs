//! Ctrl-C and SIGTERM for the long commands (`evolve`, `experiment`): the
//! first signal asks the run to stop after the generation in progress, with
//! a checkpoint; a second one ends the process at once.
//!
//! A watcher thread receives the signals (signal-hook's iterator), so the
//! message can be printed right away instead of from a signal handler. The
//! exit code of an interrupted command is 128 + the signal's number, as a
//! shell reports a process killed by it: 130 for SIGINT, 143 for SIGTERM.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

/// The stop request shared with the runs, and which signal made it.
#[derive(Clone, Debug)]
pub struct Interrupt {
    stop: Arc<AtomicBool>,
    signal: Arc<AtomicI32>,
}

impl Interrupt {
    /// The flag a run polls after every generation.
    pub fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// The exit code for a command stopped by the signal received.
    pub fn exit_code(&self) -> ExitCode {
        let signal = self.signal.load(Ordering::SeqCst);
        ExitCode::from(u8::try_from(128 + signal).unwrap_or(130))
    }
}

/// Starts watching SIGINT and SIGTERM.
#[cfg(unix)]
pub fn install() -> anyhow::Result<Interrupt> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::iterator::Signals;

    let interrupt = Interrupt {
        stop: Arc::new(AtomicBool::new(false)),
        signal: Arc::new(AtomicI32::new(SIGINT)),
    };
    let mut signals = Signals::new([SIGINT, SIGTERM])
        .map_err(|e| anyhow::anyhow!("cannot watch SIGINT and SIGTERM: {e}"))?;
    let shared = interrupt.clone();
    std::thread::Builder::new()
        .name("servogp-signals".into())
        .spawn(move || {
            for signal in signals.forever() {
                if shared.stop.swap(true, Ordering::SeqCst) {
                    eprintln!("\nservogp: second signal, quitting at once (no checkpoint)");
                    std::process::exit(128 + signal);
                }
                shared.signal.store(signal, Ordering::SeqCst);
                let name = if signal == SIGTERM {
                    "SIGTERM"
                } else {
                    "interrupted (Ctrl-C)"
                };
                eprintln!(
                    "\nservogp: {name}: finishing the current generation, then writing a checkpoint; \
                     press Ctrl-C again to quit at once"
                );
            }
        })
        .map_err(|e| anyhow::anyhow!("cannot start the signal watcher: {e}"))?;
    Ok(interrupt)
}

/// Without Unix signals the commands simply end when killed.
#[cfg(not(unix))]
pub fn install() -> anyhow::Result<Interrupt> {
    Ok(Interrupt {
        stop: Arc::new(AtomicBool::new(false)),
        signal: Arc::new(AtomicI32::new(2)),
    })
}
