//! `servogp diff A B`: compare two controllers by their canonical forms.

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::json_float::number_or_null;

use super::load::load;
use super::report::print_json;

#[derive(Debug, Args)]
pub struct DiffArgs {
    /// First controller: an s-expression, a .sexp file, a run directory or an emitted .rs.
    a: String,
    /// Second controller, in any of the same forms.
    b: String,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

/// Exit code 0 when the canonical forms are equal, 1 when they differ (2 on error, like `diff`).
pub fn run(a: DiffArgs) -> anyhow::Result<ExitCode> {
    let left = load(&a.a)?;
    let right = load(&a.b)?;
    let (ca, cb) = (
        codegen::simplify(&left.tree),
        codegen::simplify(&right.tree),
    );
    let d = codegen::compare::diff::diff(&ca, &cb, &left.label, &right.label);
    if a.json {
        let terms: Vec<_> = d
            .terms
            .iter()
            .map(|t| {
                json!({
                    "signal": t.signal.name(),
                    "delay": t.delay,
                    "a": t.a.map(number_or_null),
                    "b": t.b.map(number_or_null),
                    "difference": number_or_null(t.difference()),
                })
            })
            .collect();
        print_json(&json!({
            "equal": d.equal,
            "constant": [number_or_null(d.constant.0), number_or_null(d.constant.1)],
            "a": ca.to_string(),
            "b": cb.to_string(),
            "linear": terms,
            "nonlinear_equal": d.nonlinear_equal,
            "nonlinear_diff": d.nonlinear_diff,
        }));
    } else {
        print!("{}", d.render());
    }
    Ok(if d.equal {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
