//! `servogp experiment`: configurations × repetitions, resumable and shardable.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::eval::Backend;
use gp::runs::config::preset_names;
use gp::runs::experiment::{
    Action, Definition, Experiment, ExperimentError, SUMMARY_FILE, Selection,
};
use gp::runs::run::{DEFAULT_CHECKPOINT_EVERY, DirState, RunError, RunOptions, dir_state};
use gp::runs::shards::slurm_array;

use super::output::{print_json, warn_pointless};
use super::progress::{ExperimentPosition, RunProgress};
use super::servo_args::SettingsArgs;

#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// Comma-separated configurations (default: all 27 presets), e.g. `NA02,NA02a`.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    configs: Vec<String>,
    /// Repetitions per configuration (may be raised on an existing experiment).
    #[arg(long, value_name = "N", default_value_t = 100)]
    reps: u32,
    /// Experiment seed; run seeds are derived from it, the configuration name and the repetition.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The experiment directory (holds experiment.json, runs/, summary.json).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Laid over every configuration of the experiment.
    #[command(flatten)]
    settings: SettingsArgs,
    /// Carry out only run I (0-based; runs are numbered configuration-major), e.g. a job-array task.
    #[arg(long, value_name = "I", conflicts_with = "shard")]
    only_index: Option<usize>,
    /// Carry out only shard K of N (0 ≤ K < N), the shards balanced by expected cost
    /// (`servogp shards` lists them). Default inside a Slurm job array: the task's shard.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Worker threads for fitness evaluation (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    /// Controller back end for fitness evaluation.
    // The flag keeps its name `--engine` (scripts use it); the code calls it the back end.
    #[arg(long = "engine", value_name = "ENGINE", value_enum, default_value_t = Backend::default())]
    backend: Backend,
    /// Write each run's checkpoint every N generations (0: only when interrupted).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_CHECKPOINT_EVERY)]
    checkpoint_every: usize,
    /// When stderr is not a terminal, print a progress line at most every SECS seconds.
    #[arg(long, value_name = "SECS", default_value_t = 10.0)]
    progress_every: f64,
    /// Print one JSON object (the summary) instead of a report.
    #[arg(long)]
    json: bool,
}

fn parse_shard(text: &str) -> anyhow::Result<Selection> {
    let bad = || format!("--shard {text:?}: expected K/N with 0 ≤ K < N, e.g. 3/10");
    let (k, n) = text.split_once('/').with_context(bad)?;
    let k: usize = k.trim().parse().ok().with_context(bad)?;
    let n: usize = n.trim().parse().ok().with_context(bad)?;
    anyhow::ensure!(n >= 1 && k < n, bad());
    Ok(Selection::Shard { k, n })
}

pub fn run(a: ExperimentArgs) -> anyhow::Result<ExitCode> {
    super::threads::use_threads(a.threads)?;
    anyhow::ensure!(
        a.progress_every.is_finite() && a.progress_every >= 0.0,
        "--progress-every must be a number of seconds ≥ 0, got {}",
        a.progress_every
    );
    let selection = match (&a.shard, a.only_index) {
        (Some(s), _) => parse_shard(s)?,
        (None, Some(i)) => Selection::Index(i),
        (None, None) => {
            match slurm_array(|name| std::env::var(name).ok()).map_err(anyhow::Error::msg)? {
                Some(task) => {
                    eprintln!(
                        "servogp: Slurm array task {} of {}: carrying out shard {}/{}",
                        task.task, task.count, task.task, task.count
                    );
                    Selection::Shard {
                        k: task.task,
                        n: task.count,
                    }
                }
                None => Selection::All,
            }
        }
    };
    let names = if a.configs.is_empty() {
        preset_names()
    } else {
        a.configs.clone()
    };
    let configs = names
        .iter()
        .map(|n| a.settings.load(Some(n.trim()), &[]))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut warned = std::collections::BTreeSet::new();
    for c in &configs {
        if warned.insert(c.servo.warnings()) {
            warn_pointless(&c.servo);
        }
    }
    let definition = Definition {
        seed: a.seed,
        reps: a.reps,
        configs,
    };
    let experiment = Experiment::open(&a.out, definition)?;
    let slots = experiment.select(selection)?;
    let total = experiment.definition().len();
    if let Selection::Shard { k, n } = selection {
        eprintln!(
            "servogp: shard {k}/{n} holds {} of the {total} runs",
            slots.len()
        );
    }
    let generations_of =
        |config_index: usize| experiment.definition().configs[config_index].gp.generations;
    let mut position = ExperimentPosition {
        total_generations: slots
            .iter()
            .filter(|s| dir_state(&s.dir) != DirState::Finished)
            .map(|s| generations_of(s.config_index))
            .sum(),
        done_generations: 0,
        started: Instant::now(),
    };
    let interrupt = super::interrupt::install()?;
    let how = RunOptions {
        backend: a.backend,
        checkpoint_every: a.checkpoint_every,
        stop: Some(interrupt.flag()),
        ..RunOptions::new(PathBuf::new())
    };
    let every = Duration::from_secs_f64(a.progress_every);
    let mut counts = [0usize; 4];
    for slot in &slots {
        let name = &experiment.definition().configs[slot.config_index].name;
        let label = format!("run {} of {total}: {name} rep {}", slot.index + 1, slot.rep);
        let mut progress = RunProgress::new(label, every).within(position);
        let result = experiment.run_slot(slot, &how, &mut progress);
        progress.finish();
        position.done_generations += progress.session_generations();
        let action = match result {
            Ok(action) => action,
            Err(ExperimentError::Run {
                source:
                    RunError::Interrupted {
                        done, total: gens, ..
                    },
                dir,
                ..
            }) => {
                experiment.write_summary()?;
                eprintln!(
                    "servogp: stopped run {} after {done} of {gens} generations; checkpoint written in {}.\n\
                     Continue the experiment with the same command again.",
                    slot.index + 1,
                    dir.display()
                );
                return Ok(interrupt.exit_code());
            }
            Err(e) => return Err(e.into()),
        };
        counts[action as usize] += 1;
        if !a.json {
            let verb = match action {
                Action::Skipped => "already finished",
                Action::Resumed => "resumed and finished",
                Action::Started => "finished",
                Action::Busy => "is being carried out by another process; left to it",
            };
            eprintln!(
                "run {} of {total}: {name} rep {} (seed {}) {verb}",
                slot.index + 1,
                slot.rep,
                slot.seed
            );
        }
    }
    let summary = experiment.write_summary()?;
    if a.json {
        print_json(&json!({
            "busy": counts[Action::Busy as usize],
            "skipped": counts[Action::Skipped as usize],
            "resumed": counts[Action::Resumed as usize],
            "started": counts[Action::Started as usize],
            "summary": summary,
        }));
    } else {
        println!(
            "selected runs  {} of {total}: {} started, {} resumed, {} already finished, \
             {} left to another process",
            slots.len(),
            counts[Action::Started as usize],
            counts[Action::Resumed as usize],
            counts[Action::Skipped as usize],
            counts[Action::Busy as usize]
        );
        println!(
            "finished       {} of {total}",
            summary["runs_finished"].as_u64().unwrap_or(0)
        );
        println!("configuration  finished  best J        median J");
        for config in &experiment.definition().configs {
            let c = &summary["per_config"][&config.name];
            let show =
                |v: &serde_json::Value| v.as_f64().map_or("-".to_string(), |j| format!("{j:.6e}"));
            println!(
                "{:<14} {:>8}  {:<12}  {}",
                config.name,
                c["finished"].as_u64().unwrap_or(0),
                show(&c["best_j"]),
                show(&c["median_j"])
            );
        }
        println!("summary        {}", a.out.join(SUMMARY_FILE).display());
    }
    Ok(ExitCode::SUCCESS)
}
