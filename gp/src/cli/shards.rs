//! `servogp shards`: how an experiment divides into N shards (the tasks of a
//! job array) and how far each shard has got, or only the unfinished ones,
//! as the `--array` list that resubmits them.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::runs::experiment::Experiment;

use super::output::print_json;

#[derive(Debug, Args)]
pub struct ShardsArgs {
    /// The experiment directory (written by `servogp experiment`).
    #[arg(value_name = "EXPDIR")]
    dir: PathBuf,
    /// The number of shards N the experiment was divided into (e.g. the job array's size).
    #[arg(long, value_name = "N")]
    count: usize,
    /// Print only the shards with unfinished runs, comma-separated (for `sbatch --array=`).
    #[arg(long, conflicts_with = "json")]
    unfinished: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: ShardsArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(a.count >= 1, "--count must be at least 1, got 0");
    let experiment = Experiment::read(&a.dir)?;
    let status = experiment.shard_status(a.count);
    let unfinished: Vec<usize> = status
        .iter()
        .filter(|s| s.finished < s.runs.len())
        .map(|s| s.shard)
        .collect();
    let list = unfinished
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(",");
    if a.unfinished {
        if !unfinished.is_empty() {
            println!("{list}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    if a.json {
        print_json(&json!({
            "experiment": a.dir,
            "count": a.count,
            "unfinished": unfinished,
            "shards": status,
        }));
        return Ok(ExitCode::SUCCESS);
    }
    println!("shard   runs  finished  in-flight  pending  cost share");
    for s in &status {
        println!(
            "{:<6} {:>5}  {:>8}  {:>9}  {:>7}  {:>9.2} %",
            s.shard,
            s.runs.len(),
            s.finished,
            s.in_flight,
            s.pending,
            100.0 * s.cost_share
        );
    }
    let runs: usize = status.iter().map(|s| s.runs.len()).sum();
    let finished: usize = status.iter().map(|s| s.finished).sum();
    println!("finished       {finished} of {runs} runs");
    if unfinished.is_empty() {
        println!("unfinished     none");
    } else {
        println!("unfinished     shards {list}");
    }
    Ok(ExitCode::SUCCESS)
}
