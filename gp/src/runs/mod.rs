//! Runs on disk: from a configuration and a seed to the files a run leaves.
//!
//! Owns the run configuration, its presets and profiles ([`config`],
//! [`profile`]), one run with its
//! `run.json` and champion ([`run`]), its hall of fame ([`pareto`]), the
//! checkpoint of a run in flight ([`checkpoint`]), configurations ×
//! repetitions in one directory ([`experiment`]), its division among the
//! tasks of a job array ([`shards`]), the locks those tasks share ([`lock`]),
//! the atomic writes all of them use ([`atomic_file`]), the reading of a
//! controller from an expression, a file or a run ([`controller`]) and
//! what produced a result, the commit and the CPU ([`provenance`]).
//! It drives the engine and the evaluator as a user would; it must not know
//! how either works inside (no simulation, no compilation, no breeding here).

pub mod atomic_file;
pub mod checkpoint;
pub mod config;
pub mod controller;
pub mod experiment;
pub mod lock;
pub mod pareto;
pub mod profile;
pub mod provenance;
pub mod run;
pub mod shards;

/// The program name and version written into every result file (here, not
/// in [`run`], so that [`checkpoint`], which [`run`] uses, can use it too).
pub fn tool_version() -> String {
    format!("servogp {}", env!("CARGO_PKG_VERSION"))
}
