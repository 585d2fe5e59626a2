//! `servogp report`: the tables, figures and HTML page of an experiment
//! directory, from whatever runs have finished ([`gp::report`]).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::report::{CycleData, DEFAULT_LEARNING, Options, write};

use super::output::print_json;

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The experiment directory (written by `servogp experiment`).
    #[arg(value_name = "EXPDIR")]
    dir: PathBuf,
    /// Folder of the report (default: EXPDIR/report).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Configurations whose learning curves are drawn (those present).
    #[arg(long, value_name = "NAME,...", value_delimiter = ',',
          default_values_t = DEFAULT_LEARNING.map(String::from))]
    learning: Vec<String>,
    /// Skip the champion section (tracking, sensitivity, explain, trees of the best runs).
    #[arg(long)]
    no_champions: bool,
    /// Do not keep the champions' per-cycle CSVs (megabytes each); the page
    /// then links only the files that remain and says how to get the rest.
    #[arg(long)]
    no_cycle_data: bool,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

pub fn run(a: ReportArgs) -> anyhow::Result<ExitCode> {
    let options = Options {
        out: a.out.clone().unwrap_or_else(|| a.dir.join("report")),
        learning: a.learning.clone(),
        champions: !a.no_champions,
        cycle_data: if a.no_cycle_data {
            CycleData::Drop
        } else {
            CycleData::Keep
        },
    };
    let quiet = a.json;
    let written = write(&a.dir, &options, &|stage| {
        if !quiet {
            eprintln!("servogp: report: {stage}");
        }
    })?;
    if a.json {
        print_json(&json!({
            "experiment": a.dir,
            "out": written.out,
            "html": written.html,
            "runs_finished": written.finished,
            "runs_total": written.total,
            "runs_missing": written.total - written.finished,
            "tables": written.tables,
            "figures": written.figures.iter().map(|f| json!({"id": f.id, "svg": f.svg})).collect::<Vec<_>>(),
            "champions": written.champions,
        }));
    } else {
        println!(
            "runs           {} of {} finished ({} missing)",
            written.finished,
            written.total,
            written.total - written.finished
        );
        for [md, _, _] in &written.tables {
            println!("table          {} (and .csv, .json)", md.display());
        }
        println!(
            "figures        {} in {} ({} champions)",
            written.figures.len(),
            written.out.display(),
            written.champions
        );
        println!("page           {}", written.html.display());
    }
    Ok(ExitCode::SUCCESS)
}
