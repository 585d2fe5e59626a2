//! Argument definitions and dispatch for the `servogp` subcommands.
//!
//! Owns parsing the command line and printing reports (and the timing of
//! `servogp bench`); it must not hold the logic of a simulation, an
//! evaluation, a run or an export: those are calls into `gp` and `codegen`.

mod bench;
mod bench_controllers;
mod compare;
mod config;
mod controller_args;
mod deployable;
mod diff;
mod eval;
mod evolve;
mod experiment;
mod explain;
mod export;
mod interrupt;
mod load;
mod output;
mod pareto;
mod pid;
mod progress;
mod report;
mod sensitivity;
mod servo_args;
mod shards;
mod simplify;
mod threads;
mod track;
mod tree;
mod tune;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Discover stick-slip-resistant servo controllers by genetic programming.
#[derive(Debug, Parser)]
// Without a subcommand the help is printed (exit code 2): the main job is
// `servogp evolve`, named explicitly, not something a bare `servogp` starts.
#[command(name = "servogp", version, long_about = None, arg_required_else_help = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a GP search (default: the paper's NA02 configuration at full scale).
    Evolve(evolve::EvolveArgs),
    /// Run configurations × repetitions into one directory (resumable, shardable).
    Experiment(experiment::ExperimentArgs),
    /// How an experiment divides into N shards (job-array tasks) and how far each has got.
    Shards(shards::ShardsArgs),
    /// Simulate one controller (an expression, a file or a run's) in the closed loop and report J.
    Eval(eval::EvalArgs),
    /// Simulate the PID baseline for one settling time or sweep the settling time.
    Pid(pid::PidArgs),
    /// A run's hall of fame (its Pareto front of J and complexity) as a table and a figure.
    Pareto(pareto::ParetoArgs),
    /// Figures of a controller's tracking and control, beside the PID's, optionally switched with it.
    Track(track::TrackArgs),
    /// Figures of J as each servo parameter is scaled, for a controller and the PID.
    Sensitivity(sensitivity::SensitivityArgs),
    /// Which of some runs' controllers (champions, Pareto members) could go into a drive.
    Deployable(deployable::DeployableArgs),
    /// Figures of a controller's parse tree and its simplified form (SVG, PNG, DOT).
    Tree(tree::TreeArgs),
    /// What a controller does in PID terms: a least-squares fit of its control signal.
    Explain(explain::ExplainArgs),
    /// Simplify a controller into its linear part and nonlinear remainder.
    Simplify(simplify::SimplifyArgs),
    /// Write a controller as a standalone Rust module.
    Export(export::ExportArgs),
    /// Write the `generated/` crate's modules from its manifest.
    Generate(export::GenerateArgs),
    /// Polish a controller's numeric constants by Nelder–Mead on its closed-loop J.
    Tune(tune::TuneArgs),
    /// Compare two controllers by their simplified forms (exit 0 equal, 1 different).
    Diff(diff::DiffArgs),
    /// Measure evaluation speed of every simulation path on the built-in tree corpus.
    Bench(bench::BenchArgs),
    /// List the built-in configurations or print one as TOML.
    Config(config::ConfigArgs),
    /// Tables 4 and 5, Figures 7, 8 and 15, the champions and one HTML page of an experiment.
    Report(report::ReportArgs),
    /// Experiments side by side (a study's variants): figures, tables and one HTML page.
    Compare(compare::CompareArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Evolve(a) => evolve::run(a),
        Command::Experiment(a) => experiment::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Pid(a) => pid::run(a),
        Command::Pareto(a) => pareto::run(a),
        Command::Track(a) => track::run(a),
        Command::Sensitivity(a) => sensitivity::run(a),
        Command::Deployable(a) => deployable::run(a),
        Command::Tree(a) => tree::run(a),
        Command::Explain(a) => explain::run(a),
        Command::Simplify(a) => simplify::run(a),
        Command::Export(a) => export::run(a),
        Command::Tune(a) => tune::run(a),
        Command::Diff(a) => diff::run(a),
        Command::Generate(a) => export::generate(a),
        Command::Bench(a) => bench::run(a),
        Command::Config(a) => config::run(a),
        Command::Shards(a) => shards::run(a),
        Command::Report(a) => report::run(a),
        Command::Compare(a) => compare::run(a),
    }
}
