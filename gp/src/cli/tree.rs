//! `servogp tree`: figures of a controller's raw parse tree and of its
//! simplified form (SVG, PNG and Graphviz DOT), drawn by
//! [`gp::figures::tree`]; this file parses the options and reports.

use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::figures::tree::{FormReport, TreeOptions, write_figures};

use super::controller_args::{ControllerArgs, OutputArgs};
use super::report::print_json;

/// The deepest `--max-depth`: more rows than this are not legible anyway.
const MAX_DEPTH_LIMIT: u64 = 100;

#[derive(Debug, Args)]
pub struct TreeArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    /// Fold every subtree starting at this depth (the root is depth 1) into one box.
    #[arg(long, value_name = "N", default_value_t = TreeOptions::default().max_depth as u64,
          value_parser = clap::value_parser!(u64).range(1..=MAX_DEPTH_LIMIT))]
    max_depth: u64,
    /// Draw a repeated subtree of at least N nodes once, as S1, S2, …, and refer to it where it occurs.
    #[arg(long, value_name = "N", default_value_t = TreeOptions::default().share_min as u64,
          value_parser = clap::value_parser!(u64).range(2..))]
    share_min: u64,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(a: TreeArgs) -> anyhow::Result<ExitCode> {
    let chosen = a.controller.load()?;
    let dir = a.output.create()?;
    let options = TreeOptions {
        // Both are bounded by their parsers; a share minimum beyond memory is "never".
        max_depth: a.max_depth as usize,
        share_min: usize::try_from(a.share_min).unwrap_or(usize::MAX),
    };
    let report = write_figures(&chosen.tree, &chosen.label, options, dir)
        .with_context(|| format!("cannot write the tree figures in {}", dir.display()))?;
    if a.output.json {
        print_json(&json!({
            "controller": chosen.label,
            "max_depth": options.max_depth,
            "share_min": options.share_min,
            "raw": form_json(&report.raw),
            "simplified": form_json(&report.simplified),
            "linear_terms": report.linear_terms,
            "nonlinear_nodes": report.nonlinear_nodes,
        }));
    } else {
        println!("controller     {}", chosen.label);
        print_form("raw", &report.raw);
        print_form("simplified", &report.simplified);
        println!(
            "simplified     {} linear terms, nonlinear part of {} nodes",
            report.linear_terms, report.nonlinear_nodes
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// One form's files and counts as JSON (paths as text, so any path prints).
fn form_json(form: &FormReport) -> serde_json::Value {
    let c = &form.counts;
    json!({
        "svg": form.svg.display().to_string(),
        "png": form.png.display().to_string(),
        "dot": form.dot.display().to_string(),
        "nodes": form.nodes,
        "depth": form.depth,
        "boxes": c.boxes,
        "shared": c.shared,
        "references": c.references,
        "folded": c.folded,
        "folded_nodes": c.folded_nodes,
    })
}

/// The report lines of one form: its files, size and what its figure folds.
fn print_form(name: &str, form: &FormReport) {
    let c = &form.counts;
    println!("{name}");
    println!("  nodes, depth {}, {}", form.nodes, form.depth);
    println!(
        "  drawn        {} boxes; {} shared subtrees referenced {} times; {} folded boxes hiding {} nodes",
        c.boxes, c.shared, c.references, c.folded, c.folded_nodes
    );
    for path in [&form.svg, &form.png, &form.dot] {
        println!("  wrote        {}", path.display());
    }
}
