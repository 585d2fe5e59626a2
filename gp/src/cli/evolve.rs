//! `servogp evolve` (one GP run) and `servogp config` (the built-in configurations).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use gp::engine::{GenerationStats, Individual, Observer};
use gp::eval::Backend;
use gp::json_float::number_or_null;
use gp::runs::config::{DEFAULT_PRESET, preset_names};
use gp::runs::run::{DEFAULT_CHECKPOINT_EVERY, RunOptions, execute, resume};

use super::report::print_json;
use super::servo_args::{SensorArg, SettingsArgs, apply};

#[derive(Debug, Args)]
pub struct EvolveArgs {
    /// Built-in configuration (F01 … NAVC03, F01a … NA03b); see `servogp config`.
    #[arg(long, value_name = "NAME", default_value = DEFAULT_PRESET)]
    config: String,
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
    /// Write a checkpoint every N generations into the run directory (0: never).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_CHECKPOINT_EVERY)]
    checkpoint_every: usize,
    /// Continue the interrupted run in DIR from its checkpoint (configuration and seed
    /// come from the checkpoint).
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = ["config", "seed", "config_file", "overrides", "pop", "gens", "sensor", "out", "force"]
    )]
    resume: Option<PathBuf>,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

impl Default for EvolveArgs {
    fn default() -> Self {
        EvolveArgs {
            config: DEFAULT_PRESET.to_string(),
            seed: 1,
            settings: SettingsArgs::default(),
            sensor: None,
            threads: None,
            out: None,
            force: false,
            backend: Backend::default(),
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            resume: None,
            json: false,
        }
    }
}

/// Shows generation, best J and evaluation speed on a progress bar (stderr, terminals only).
struct Progress {
    bar: ProgressBar,
    start: Instant,
    evaluations: u64,
}

impl Progress {
    fn new(generations: u64) -> Progress {
        let bar = ProgressBar::new(generations);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} gen {pos}/{len} [{bar:30}] {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        Progress {
            bar,
            start: Instant::now(),
            evaluations: 0,
        }
    }
}

impl Observer for Progress {
    fn generation(&mut self, stats: &GenerationStats, best: &Individual) {
        self.evaluations += stats.evaluations;
        let rate = self.evaluations as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_position(stats.generation as u64 + 1);
        self.bar.set_message(format!(
            "best J {:.3e}  gen best {:.3e}  mean size {:.0}  {:.0} evals/s",
            best.fitness, stats.best_j, stats.mean_size, rate
        ));
    }
}

pub fn run(a: EvolveArgs) -> anyhow::Result<ExitCode> {
    super::threads::use_threads(a.threads)?;
    let (record, out_dir, progress) = match &a.resume {
        Some(dir) => {
            let options = RunOptions {
                out_dir: dir.clone(),
                backend: a.backend,
                force: false,
                checkpoint_every: a.checkpoint_every,
            };
            // The total is not known before the checkpoint is read; the bar learns it then.
            let mut progress = Progress::new(0);
            let record = resume(&options, None, &mut progress)?;
            (record, dir.clone(), progress)
        }
        None => {
            let mut config = a.settings.load(&a.config)?;
            apply(&mut config.servo, a.sensor, None)?;
            config.validate()?;
            let out_dir = a.out.clone().unwrap_or_else(|| {
                PathBuf::from("runs").join(format!("{}-seed{}", config.name, a.seed))
            });
            let options = RunOptions {
                out_dir: out_dir.clone(),
                backend: a.backend,
                force: a.force,
                checkpoint_every: a.checkpoint_every,
            };
            let mut progress = Progress::new(config.gp.generations as u64);
            let record = execute(&config, a.seed, &options, &mut progress)?;
            (record, out_dir, progress)
        }
    };
    progress.bar.finish_and_clear();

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
        }));
    } else {
        println!(
            "configuration  {} (seed {})",
            record.config.name, record.seed
        );
        println!(
            "best J         {:.6e} (generation {})",
            record.best.j, record.best.generation
        );
        println!("zero crossings {}", record.best.zero_crossings);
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
            record.evaluations,
            record.timing.wall_s,
            record.timing.evals_per_s,
            record.timing.threads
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
    Ok(ExitCode::SUCCESS)
}

#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// Print this configuration as TOML (a starting point for --config-file).
    #[arg(long, value_name = "NAME")]
    show: Option<String>,
}

pub fn config(a: ConfigArgs) -> anyhow::Result<ExitCode> {
    match a.show {
        Some(name) => print!("{}", gp::runs::config::preset(&name)?.to_toml()),
        None => {
            for name in preset_names() {
                let c = gp::runs::config::preset(&name)?;
                let terminals: Vec<&str> = c.gp.terminals.iter().map(|s| s.name()).collect();
                println!(
                    "{name:<7} terminals {:<10} mutation {:.1}  sensor {:?}",
                    terminals.join(" "),
                    c.gp.mutation_prob,
                    c.servo.sensor.kind
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
