//! `servogp eval`: one controller in the closed loop: an expression, a file,
//! or a run's champion or Pareto front member on the run's own servo.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use super::controller_args::{MemberArgs, load_controller};
use super::output::{
    outcome_json_with, print_json, print_outcome, print_windows, windows_json, write_trace,
};
use super::servo_args::ServoArgs;
use gp::eval::Backend;
use gp::eval::evaluator::{simulate_traced_with, simulate_with};
use gp::sim::{Outcome, Scenario};

/// A trajectory as a user names it: `learning (slope 0.05)`, `composite-a`, a CSV file.
fn trajectory_name(scn: &Scenario) -> String {
    let t = &scn.params().trajectory;
    match (t.kind, &t.csv) {
        (gp::sim::params::TrajectoryKind::Learning, _) => format!("learning (slope {})", t.slope),
        (_, Some(csv)) => csv.display().to_string(),
        (kind, None) => kind.name().to_string(),
    }
}

#[derive(Debug, Args)]
// One group, so that a missing controller names all three ways to give it.
#[command(group(
    clap::ArgGroup::new("controller")
        .args(["expr", "expr_file", "run"])
        .required(true)
        .multiple(false)
))]
pub struct EvalArgs {
    /// The controller as an s-expression, e.g. "(- (* 600 (- R P)) (* 40 V))".
    #[arg(long, value_name = "SEXP")]
    expr: Option<String>,
    /// Read the controller from FILE: an s-expression, or an emitted `.rs` module
    /// (for trees too long for a command line).
    #[arg(long, value_name = "FILE")]
    expr_file: Option<PathBuf>,
    /// A run directory: its best of run (or a member of its Pareto front), on
    /// the run's own servo settings unless --config or --config-file says otherwise.
    #[arg(long, value_name = "DIR")]
    run: Option<PathBuf>,
    #[command(flatten)]
    member: MemberArgs,
    #[command(flatten)]
    servo: ServoArgs,
    /// Simulate the tree exactly as written instead of its simplified form (the form
    /// whose J is the GP fitness); the two agree up to floating-point rounding.
    #[arg(long)]
    raw: bool,
    /// Write t, reference, position, measured position, error and control per cycle to this CSV file.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Controller back end (both give the same result bit for bit).
    // The flag keeps its name `--engine` (scripts use it); the code calls it the back end.
    #[arg(long = "engine", value_name = "ENGINE", value_enum, default_value_t = Backend::default())]
    backend: Backend,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

pub fn run(a: EvalArgs) -> anyhow::Result<ExitCode> {
    let chosen = load_controller(
        a.expr.as_deref(),
        a.expr_file.as_deref(),
        a.run.as_deref(),
        &a.member,
    )?;
    let tree = &chosen.tree;
    let training = a.servo.training_for(&chosen)?;
    let scenario = &training[0];
    let simulated = if a.raw {
        tree.clone()
    } else {
        gp::eval::fitness_tree(tree)
    };
    let first = match &a.trace {
        Some(path) => {
            let (outcome, rows) = simulate_traced_with(scenario, &simulated, a.backend);
            write_trace(path, &rows)?;
            outcome
        }
        None => simulate_with(scenario, &simulated, a.backend),
    };
    // With extra training trajectories, J is the mean over all of them.
    let per_trajectory: Vec<Outcome> = std::iter::once(first)
        .chain(
            training[1..]
                .iter()
                .map(|scn| simulate_with(scn, &simulated, a.backend)),
        )
        .collect();
    let outcome = Outcome::mean(&per_trajectory);
    let trajectories = || {
        training
            .iter()
            .zip(&per_trajectory)
            .map(|(scn, o)| outcome_json_with(o, json!({ "trajectory": trajectory_name(scn) })))
            .collect::<Vec<_>>()
    };
    if a.json {
        let mut report = outcome_json_with(
            &outcome,
            json!({
                "nodes": tree.len(),
                "depth": tree.depth(),
                "windows": windows_json(scenario),
            }),
        );
        if training.len() > 1 {
            report["trajectories"] = trajectories().into();
        }
        print_json(&report);
    } else {
        if chosen.run.is_some() {
            println!("run            {}", chosen.label);
        }
        println!("controller     {tree}");
        println!("nodes, depth   {}, {}", tree.len(), tree.depth());
        print_outcome(&outcome);
        print_windows(scenario);
        if training.len() > 1 {
            println!(
                "training       J is the mean over {} trajectories:",
                training.len()
            );
            for (scn, o) in training.iter().zip(&per_trajectory) {
                let mark = if o.penalized { "  (penalized)" } else { "" };
                println!("  {:<28} J {:.6e}{mark}", trajectory_name(scn), o.j);
            }
        }
        if let Some(path) = &a.trace {
            println!("trace          {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
