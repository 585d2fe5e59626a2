//! `servogp eval`: one controller expression in the closed loop.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use codegen::Interpreter;
use gp::sim::{simulate_traced, write_trace_csv};

use super::servo_args::ServoArgs;
use super::{num, print_json};

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The controller as an s-expression, e.g. "(- (* 600 (- R P)) (* 40 V))".
    #[arg(long, value_name = "SEXP", required_unless_present = "expr_file")]
    expr: Option<String>,
    /// Read the controller's s-expression from FILE (for trees too long for a command line).
    #[arg(long, value_name = "FILE", conflicts_with = "expr")]
    expr_file: Option<PathBuf>,
    #[command(flatten)]
    servo: ServoArgs,
    /// Simulate the tree exactly as written instead of its simplified form (the form
    /// whose J is the GP fitness); the two agree up to floating-point rounding.
    #[arg(long)]
    raw: bool,
    /// Write t, reference, position, measured position, error and control per cycle to this CSV file.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

pub fn run(a: EvalArgs) -> anyhow::Result<ExitCode> {
    let tree = super::load::expr_or_file(a.expr.as_deref(), a.expr_file.as_deref())?;
    let scenario = a.servo.scenario()?;
    let simulated = if a.raw {
        tree.clone()
    } else {
        gp::evaluate::fitness_tree(&tree)
    };
    let mut controller = Interpreter::new(&simulated);
    let (outcome, rows) = simulate_traced(&scenario, &mut controller);
    if let Some(path) = &a.trace {
        let mut buf = Vec::new();
        write_trace_csv(&rows, &mut buf)?;
        gp::atomic_file::write_atomic(path, &buf)?;
    }
    if a.json {
        print_json(&json!({
            "j": num(outcome.j),
            "mse": num(outcome.mse),
            "zero_crossings": outcome.zero_crossings,
            "penalized": outcome.penalized,
            "valid": outcome.valid,
            "nodes": tree.len(),
            "depth": tree.depth(),
        }));
    } else {
        println!("controller     {tree}");
        println!("nodes, depth   {}, {}", tree.len(), tree.depth());
        println!(
            "J              {:.6e}{}",
            outcome.j,
            if outcome.penalized {
                "  (penalized)"
            } else {
                ""
            }
        );
        println!("MSE            {:.6e}", outcome.mse);
        println!("zero crossings {}", outcome.zero_crossings);
        if !outcome.valid {
            println!("invalid        the controller produced a non-finite control; J = +inf");
        }
        if let Some(path) = &a.trace {
            println!("trace          {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
