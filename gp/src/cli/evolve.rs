//! `servogp evolve`: one GP run, started, resumed after an interruption, or
//! continued for more generations; its report sets the champion beside the PID.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::eval::Backend;
use gp::json_float::number_or_null;
use gp::runs::run::{
    DEFAULT_CHECKPOINT_EVERY, DirState, RunError, RunOptions, RunRecord, dir_state, execute,
    extend, resume,
};
use gp::sim::pid::{PAPER_J, PAPER_TS, SweepPoint};

use super::output::{print_json, warn_pointless};
use super::progress::RunProgress;
use super::servo_args::{SensorArg, SettingsArgs, flag_overrides};

#[derive(Debug, Args)]
pub struct EvolveArgs {
    /// Built-in configuration (F01 … NAVC03, F01a … NA03b; default: the config file's
    /// `name`, else NA02); see `servogp config`.
    #[arg(long, value_name = "NAME")]
    config: Option<String>,
    /// Seed: the run is fully determined by configuration and seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    settings: SettingsArgs,
    /// Sensor scenario (overrides the configuration's).
    #[arg(long, value_enum)]
    sensor: Option<SensorArg>,
    /// Worker threads for fitness evaluation (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    /// Run directory (default: runs/CONFIG-seedSEED).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace an earlier run in the run directory.
    #[arg(long)]
    force: bool,
    /// Controller back end for fitness evaluation.
    // The flag keeps its name `--engine` (scripts use it); the code calls it the back end.
    #[arg(long = "engine", value_name = "ENGINE", value_enum, default_value_t = Backend::default())]
    backend: Backend,
    /// Write a checkpoint every N generations into the run directory (0: only when
    /// interrupted).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_CHECKPOINT_EVERY)]
    checkpoint_every: usize,
    /// Continue the run in DIR: an interrupted one from its checkpoint, or a finished one
    /// for more generations with `--gens G` (into `--out NEW_DIR`, or in place with
    /// `--force`). Configuration and seed come from the run.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = ["config", "seed", "config_file", "overrides", "pop", "sensor"]
    )]
    resume: Option<PathBuf>,
    /// When stderr is not a terminal, print a progress line at most every SECS seconds.
    #[arg(long, value_name = "SECS", default_value_t = 10.0)]
    progress_every: f64,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

/// Where `evolve` runs: a new run, an interrupted one, or a finished one to extend.
enum Plan {
    Start(Box<gp::runs::config::RunConfig>),
    Resume(PathBuf),
    Extend { source: PathBuf, generations: usize },
}

fn plan(a: &EvolveArgs) -> anyhow::Result<Plan> {
    let Some(dir) = &a.resume else {
        let config = a
            .settings
            .load(a.config.as_deref(), &flag_overrides(a.sensor, None)?)?;
        return Ok(Plan::Start(Box::new(config)));
    };
    gp::runs::run::check_is_directory(dir)?;
    match (dir_state(dir), a.settings.gens) {
        (DirState::Finished, Some(generations)) => Ok(Plan::Extend {
            source: dir.clone(),
            generations,
        }),
        (DirState::Finished, None) => {
            let done = gp::runs::run::read_run(dir)
                .map(|r| r.generations.to_string())
                .unwrap_or_else(|_| "its".into());
            anyhow::bail!(
                "{} holds a finished run ({done} generations); continue it for more with \
                 `servogp evolve --resume {} --gens G` and --out NEW_DIR (or --force to replace it)",
                dir.display(),
                dir.display()
            )
        }
        (_, Some(_)) => anyhow::bail!(
            "--gens with --resume continues a finished run; {} holds an unfinished one: \
             finish it with `servogp evolve --resume {}` first",
            dir.display(),
            dir.display()
        ),
        (_, None) if a.out.is_some() || a.force => anyhow::bail!(
            "--out and --force with --resume apply to continuing a finished run (with --gens)"
        ),
        (_, None) => Ok(Plan::Resume(dir.clone())),
    }
}

pub fn run(a: EvolveArgs) -> anyhow::Result<ExitCode> {
    super::threads::use_threads(a.threads)?;
    anyhow::ensure!(
        a.progress_every.is_finite() && a.progress_every >= 0.0,
        "--progress-every must be a number of seconds ≥ 0, got {}",
        a.progress_every
    );
    let plan = plan(&a)?;
    let interrupt = super::interrupt::install()?;
    let mut options = RunOptions {
        backend: a.backend,
        force: a.force,
        checkpoint_every: a.checkpoint_every,
        keep_final_state: true,
        stop: Some(interrupt.flag()),
        ..RunOptions::new(PathBuf::new())
    };
    let every = Duration::from_secs_f64(a.progress_every);
    let (result, progress) = match plan {
        Plan::Start(config) => {
            warn_pointless(&config.servo);
            options.out_dir = a.out.clone().unwrap_or_else(|| {
                PathBuf::from("runs").join(format!("{}-seed{}", config.name, a.seed))
            });
            let label = format!("{} seed {}", config.name, a.seed);
            let mut progress = RunProgress::new(label, every);
            (execute(&config, a.seed, &options, &mut progress), progress)
        }
        Plan::Resume(dir) => {
            options.out_dir = dir.clone();
            let mut progress = RunProgress::new(dir.display().to_string(), every);
            (resume(&options, None, &mut progress), progress)
        }
        Plan::Extend {
            source,
            generations,
        } => {
            options.out_dir = a.out.clone().unwrap_or_else(|| source.clone());
            let mut progress = RunProgress::new(options.out_dir.display().to_string(), every);
            (
                extend(&source, generations, &options, &mut progress),
                progress,
            )
        }
    };
    progress.finish();
    let out_dir = options.out_dir;
    let record = match result {
        Ok(record) => record,
        Err(RunError::Interrupted { done, total, .. }) => {
            eprintln!(
                "servogp: stopped after {done} of {total} generations; checkpoint written.\n\
                 Continue with: servogp evolve --resume {}",
                out_dir.display()
            );
            return Ok(interrupt.exit_code());
        }
        Err(e) => return Err(e.into()),
    };
    let pid = gp::sim::pid::beside_run(&record.config.servo)
        .context("cannot set up the run's scenario")?;
    report(&a, &record, &pid, &out_dir);
    Ok(ExitCode::SUCCESS)
}

fn report(a: &EvolveArgs, record: &RunRecord, pid: &SweepPoint, out_dir: &Path) {
    if a.json {
        print_json(&json!({
            "best_j": number_or_null(record.best.j),
            "best_expr": record.best.expr,
            "best_generation": record.best.generation,
            "generations": record.generations,
            "evaluations": record.evaluations,
            "wall_s": record.timing.wall_s,
            "evals_per_s": record.timing.evals_per_s,
            "engine": record.timing.engine,
            "cache_hit_rate": record.timing.cache_hit_rate,
            "config": record.config.name,
            "seed": record.seed,
            "run_dir": out_dir.display().to_string(),
            "pid": pid_json(pid),
        }));
        return;
    }
    println!(
        "configuration  {} (seed {}, sensor {})",
        record.config.name,
        record.seed,
        record.config.servo.sensor.kind.name()
    );
    println!(
        "best J         {:.6e} (found in generation {} of 0 … {})",
        record.best.j,
        record.best.generation,
        record.generations.saturating_sub(1)
    );
    println!(
        "PID            {:.6e} at t_s = {PAPER_TS} s, same scenario and rules \
         (`servogp pid --sweep` for other t_s)",
        pid.outcome.j
    );
    println!(
        "paper's PID    {PAPER_J:e} (its J_minPID, under the paper's own model; a reference only)"
    );
    println!("zero crossings {}", record.best.zero_crossings);
    if let Some(d) = record.best.direction_changes {
        println!("dir. changes   {d}");
    }
    println!(
        "best tree      {} nodes, depth {}",
        record.best.size, record.best.depth
    );
    println!("best           {}", record.best.expr);
    println!(
        "generations    {}{}",
        record.generations,
        if record.ideal_found {
            " (ideal found)"
        } else {
            ""
        }
    );
    println!(
        "evaluations    {} in {:.1} s ({:.0}/s, {} threads)",
        record.evaluations, record.timing.wall_s, record.timing.evals_per_s, record.timing.threads
    );
    match a.backend {
        Backend::Interp => println!("engine         interp (the reference, no cache)"),
        Backend::Jit => println!(
            "engine         jit (the fitness cache and duplicates saved {:.1} % of the simulations)",
            100.0 * record.timing.cache_hit_rate
        ),
    }
    println!("run directory  {}", out_dir.display());
}

/// The PID as JSON, with the paper's as a labelled reference.
fn pid_json(pid: &SweepPoint) -> serde_json::Value {
    json!({
        "at_paper_ts": pid,
        "paper": gp::sim::pid::PAPER_PID,
    })
}
