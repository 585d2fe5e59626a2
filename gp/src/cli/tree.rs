//! `servogp tree`: figures of a controller's raw parse tree and of its
//! simplified form (SVG, PNG and Graphviz DOT), drawn by
//! [`gp::figures::tree`]; this file parses the options and reports.

use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::figures::tree::{FormReport, TreeOptions, write_figures};

use super::controller_args::{ControllerArgs, OutputArgs};
use super::output::print_json;

/// The deepest `--max-depth`: more rows than this are not legible anyway.
const MAX_DEPTH_LIMIT: usize = 100;

#[derive(Debug, Args)]
pub struct TreeArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    /// Fold every subtree starting at this depth (the root is depth 1) into one box.
    #[arg(long, value_name = "N", default_value_t = TreeOptions::default().max_depth,
          value_parser = parse_max_depth)]
    max_depth: usize,
    /// Draw a repeated subtree of at least N nodes once, as S1, S2, …, and refer to it where it occurs.
    #[arg(long, value_name = "N", default_value_t = TreeOptions::default().share_min,
          value_parser = parse_share_min)]
    share_min: usize,
    #[command(flatten)]
    output: OutputArgs,
}

fn parse_max_depth(text: &str) -> Result<usize, String> {
    match text.parse() {
        Ok(depth) if (1..=MAX_DEPTH_LIMIT).contains(&depth) => Ok(depth),
        _ => Err(format!(
            "give a depth from 1 to {MAX_DEPTH_LIMIT} (the root is depth 1)"
        )),
    }
}

fn parse_share_min(text: &str) -> Result<usize, String> {
    match text.parse() {
        Ok(nodes) if nodes >= 2 => Ok(nodes),
        _ => Err("give a number of nodes, 2 or more".to_string()),
    }
}

pub fn run(a: TreeArgs) -> anyhow::Result<ExitCode> {
    let chosen = a.controller.load()?;
    let dir = a.output.create()?;
    let options = TreeOptions {
        max_depth: a.max_depth,
        share_min: a.share_min,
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
