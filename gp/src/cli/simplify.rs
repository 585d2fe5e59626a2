//! `servogp simplify`: a controller's canonical form, linear part plus
//! nonlinear remainder (of an expression, a file, or a run's champion or
//! Pareto front member).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::json_float::number_or_null;

use super::controller_args::{MemberArgs, load_controller};
use super::output::print_json;

#[derive(Debug, Args)]
// One group, so that a missing controller names all three ways to give it.
#[command(group(
    clap::ArgGroup::new("controller")
        .args(["expr", "expr_file", "run"])
        .required(true)
        .multiple(false)
))]
pub struct SimplifyArgs {
    /// The controller as an s-expression.
    #[arg(long, value_name = "SEXP")]
    expr: Option<String>,
    /// Read the controller from FILE: an s-expression, or an emitted `.rs` module
    /// (for trees too long for a command line).
    #[arg(long, value_name = "FILE")]
    expr_file: Option<PathBuf>,
    /// A run directory: its best of run, or a member of its Pareto front.
    #[arg(long, value_name = "DIR")]
    run: Option<PathBuf>,
    #[command(flatten)]
    member: MemberArgs,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

pub fn run(a: SimplifyArgs) -> anyhow::Result<ExitCode> {
    let tree = load_controller(
        a.expr.as_deref(),
        a.expr_file.as_deref(),
        a.run.as_deref(),
        &a.member,
    )?
    .tree;
    let canon = codegen::simplify(&tree);
    if a.json {
        let linear: Vec<_> = canon
            .linear
            .iter()
            .map(|t| json!({"signal": t.signal.name(), "delay": t.delay, "coef": number_or_null(t.coef)}))
            .collect();
        print_json(&json!({
            "constant": number_or_null(canon.constant),
            "linear": linear,
            "nonlinear": canon.nonlinear.as_ref().map(|n| n.to_string()),
            "simplified": canon.to_string(),
            "nodes_before": tree.len(),
            "nodes_after": canon.node_count(),
        }));
    } else {
        println!("linear part");
        println!("{}", canon.linear_table().trim_end());
        println!();
        println!("difference equation");
        println!("{}", canon.difference_equation().trim_end());
        println!();
        match &canon.nonlinear {
            Some(n) => println!("nonlinear part\n{n}"),
            None => println!("nonlinear part\nnone (the controller is affine)"),
        }
        println!();
        println!("simplified     {canon}");
        println!(
            "nodes          {} before, {} after",
            tree.len(),
            canon.node_count()
        );
    }
    Ok(ExitCode::SUCCESS)
}
