//! One GP run from configuration and seed to a finished run directory.
//!
//! A run is fully determined by its [`RunConfig`] and seed and writes only its
//! own directory: `run.json` (configuration, seed, best-of-run, per-generation
//! statistics, counts, timing) and the champion as `best.sexp`. Both are
//! written atomically, so a directory never holds a half-written result.
//!
//! While it runs, a run also writes a [`checkpoint`] every
//! `checkpoint_every` generations; [`resume`] continues from it, and the
//! resumed run's `run.json` equals an uninterrupted run's apart from
//! `timing`. When the run finishes, `run.json` is written first and the
//! checkpoint removed afterwards: a directory with `run.json` is finished
//! (whether or not a stale checkpoint survived a crash in between), one with
//! only a checkpoint is in flight.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::engine::{Engine, GenerationStats, Individual, Observer};
use crate::eval::{Backend, CacheStats, SimEvaluator};
use crate::runs::atomic_file::{naming_path, remove_stale_temporaries, write_atomic_all};
use crate::runs::checkpoint::{self, CheckpointError, checkpoint_path};
use crate::runs::config::RunConfig;
use crate::runs::tool_version;
use crate::sim::Scenario;

/// The file holding a run's record.
pub const RUN_FILE: &str = "run.json";
/// The file holding a run's champion as an s-expression.
pub const CHAMPION_FILE: &str = "best.sexp";

/// How a run is executed (none of this changes its result).
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The run directory; created if missing.
    pub out_dir: PathBuf,
    /// The controller back end used for fitness evaluation.
    pub backend: Backend,
    /// Replace the results of an earlier run in `out_dir`.
    pub force: bool,
    /// Write a checkpoint after every this many generations (0: never).
    pub checkpoint_every: usize,
}

/// The default checkpoint interval in generations.
pub const DEFAULT_CHECKPOINT_EVERY: usize = 10;

/// The best-of-run individual with its closed-loop figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestRecord {
    /// The champion as an s-expression.
    pub expr: String,
    /// Its fitness J (with the penalty, if it applied); `null` means +∞.
    pub j: f64,
    /// Its mean squared tracking error over the fitness windows.
    pub mse: f64,
    /// Zero crossings of its control signal.
    pub zero_crossings: u32,
    /// The generation in which it was found.
    pub generation: usize,
    /// Nodes in its tree.
    pub size: usize,
    /// Depth of its tree in levels.
    pub depth: usize,
}

/// Figures that depend on the machine, not on the seed: excluded when runs are compared.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// The back end that evaluated fitness.
    pub engine: String,
    /// Worker threads used for evaluation.
    pub threads: usize,
    /// Wall-clock time of the run in seconds.
    pub wall_s: f64,
    /// Evaluations per second of wall time.
    pub evals_per_s: f64,
    /// What the fitness cache saved (all zero for the reference back end, which has none).
    #[serde(default)]
    pub cache: CacheStats,
    /// The share of evaluations not simulated: found in the cache or duplicated within a generation.
    #[serde(default)]
    pub cache_hit_rate: f64,
}

/// Everything `run.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Program and version that wrote the record.
    pub tool: String,
    /// The configuration run.
    pub config: RunConfig,
    /// The seed.
    pub seed: u64,
    /// The best of run.
    pub best: BestRecord,
    /// Generations evaluated (fewer than configured if an ideal individual stopped the run).
    pub generations: usize,
    /// Controllers simulated in the whole run (copies are not re-simulated).
    pub evaluations: u64,
    /// Whether an individual with J = 0 was found.
    pub ideal_found: bool,
    /// Statistics of every generation.
    pub per_generation: Vec<GenerationStats>,
    /// Machine-dependent figures.
    pub timing: Timing,
}

/// Why a run could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] crate::runs::config::ConfigError),
    /// The servo scenario could not be built (e.g. a bad trajectory file).
    #[error(transparent)]
    Scenario(#[from] crate::sim::SimError),
    /// The run directory already holds a finished run.
    #[error("{} already holds a run; choose another --out or pass --force to replace it", .0.display())]
    Exists(PathBuf),
    /// The run directory holds an unfinished run (a checkpoint) that a new run would overwrite.
    #[error("{} holds an unfinished run ({}); continue it with `servogp evolve --resume {}` or pass --force to start over", .0.display(), checkpoint::CHECKPOINT_FILE, .0.display())]
    InFlight(PathBuf),
    /// `--resume` was asked for a run that has already finished.
    #[error("{} holds a finished run (run.json exists); there is nothing to resume", .0.display())]
    AlreadyFinished(PathBuf),
    /// `--resume` was asked for a directory without a checkpoint.
    #[error("{} has no checkpoint ({}) to resume from", .0.display(), checkpoint::CHECKPOINT_FILE)]
    NoCheckpoint(PathBuf),
    /// The checkpoint could not be written, read or trusted.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Writing the results failed (the message names the file).
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Runs the GP for `config` and `seed`, writes the run directory, and returns the record.
pub fn execute(
    config: &RunConfig,
    seed: u64,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunRecord, RunError> {
    config.validate()?;
    let run_file = options.out_dir.join(RUN_FILE);
    if run_file.exists() && !options.force {
        return Err(RunError::Exists(options.out_dir.clone()));
    }
    if checkpoint_path(&options.out_dir).exists() && !options.force {
        return Err(RunError::InFlight(options.out_dir.clone()));
    }
    std::fs::create_dir_all(&options.out_dir)
        .map_err(|e| naming_path(e, "create", &options.out_dir))?;
    let scenario = Scenario::new(&config.servo)?;
    let evaluator = SimEvaluator::new(scenario, options.backend);
    let engine = Engine::new(config.gp.clone(), seed)
        .map_err(|e| crate::runs::config::ConfigError::Invalid(e.to_string()))?;
    drive(config, seed, engine, 0.0, &evaluator, options, observer)
}

/// The state of a run directory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DirState {
    /// No result and no checkpoint: a run has not started (or wrote nothing yet).
    Empty,
    /// A checkpoint and no `run.json`: a run was interrupted.
    InFlight,
    /// `run.json` exists: the run is finished.
    Finished,
}

/// Classifies a run directory by the files it holds.
pub fn dir_state(dir: &Path) -> DirState {
    if dir.join(RUN_FILE).exists() {
        DirState::Finished
    } else if checkpoint_path(dir).exists() {
        DirState::InFlight
    } else {
        DirState::Empty
    }
}

/// Reads the checkpoint in `options.out_dir` and continues its run to the end.
/// `expected`, when given, is the configuration and seed the checkpoint must
/// belong to. The record equals that of an uninterrupted run except `timing`.
pub fn resume(
    options: &RunOptions,
    expected: Option<(&RunConfig, u64)>,
    observer: &mut dyn Observer,
) -> Result<RunRecord, RunError> {
    let dir = &options.out_dir;
    match dir_state(dir) {
        DirState::Finished => return Err(RunError::AlreadyFinished(dir.clone())),
        DirState::Empty => return Err(RunError::NoCheckpoint(dir.clone())),
        DirState::InFlight => {}
    }
    let path = checkpoint_path(dir);
    let ckpt = checkpoint::read(&path)?;
    if let Some((config, seed)) = expected {
        checkpoint::check_matches(&ckpt, config, seed, &path)?;
    }
    let scenario = Scenario::new(&ckpt.config.servo)?;
    let evaluator = SimEvaluator::new(scenario, options.backend);
    // Replay the progress of the generations already done, so observers see the whole run.
    if let Some((best, _)) = ckpt.engine.best() {
        for stats in ckpt.engine.stats() {
            observer.generation(stats, best);
        }
    }
    drive(
        &ckpt.config,
        ckpt.seed,
        ckpt.engine,
        ckpt.elapsed_s,
        &evaluator,
        options,
        observer,
    )
}

/// Steps `engine` to the end, checkpointing as configured, then writes the
/// run directory and removes the checkpoint.
fn drive(
    config: &RunConfig,
    seed: u64,
    mut engine: Engine,
    elapsed_before: f64,
    evaluator: &SimEvaluator,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunRecord, RunError> {
    remove_stale_temporaries(&options.out_dir);
    let start = Instant::now();
    let evaluations_before = engine.evaluations();
    while !engine.is_finished() {
        engine.step(evaluator, observer);
        let every = options.checkpoint_every;
        if every > 0 && !engine.is_finished() && engine.generation().is_multiple_of(every) {
            let elapsed = elapsed_before + start.elapsed().as_secs_f64();
            checkpoint::write(&options.out_dir, config, seed, &engine, elapsed)?;
        }
    }
    let summary = engine
        .summary()
        .expect("a finished run has evaluated at least one generation");
    let session_s = start.elapsed().as_secs_f64();
    let wall_s = elapsed_before + session_s;
    let cache = evaluator.cache_stats();

    let record = RunRecord {
        tool: tool_version(),
        config: config.clone(),
        seed,
        best: best_record(evaluator, &summary.best, summary.best_generation),
        generations: summary.generations,
        evaluations: summary.evaluations,
        ideal_found: summary.ideal_found,
        per_generation: summary.stats,
        timing: Timing {
            engine: options.backend.name().to_string(),
            threads: rayon::current_num_threads(),
            wall_s,
            evals_per_s: (summary.evaluations - evaluations_before) as f64 / session_s.max(1e-9),
            cache,
            cache_hit_rate: cache.hit_rate(),
        },
    };
    write_run_dir(&options.out_dir, &record)?;
    // The finished run.json is what counts; a checkpoint left by a crash here is stale but harmless.
    match std::fs::remove_file(checkpoint_path(&options.out_dir)) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => {
            return Err(RunError::Io(naming_path(
                e,
                "remove",
                &checkpoint_path(&options.out_dir),
            )));
        }
    }
    Ok(record)
}

fn best_record(evaluator: &SimEvaluator, best: &Individual, generation: usize) -> BestRecord {
    let outcome = evaluator.outcome(&best.tree);
    BestRecord {
        expr: best.tree.to_string(),
        j: best.fitness,
        mse: outcome.mse,
        zero_crossings: outcome.zero_crossings,
        generation,
        size: best.tree.len(),
        depth: best.tree.depth(),
    }
}

/// Writes `run.json` and `best.sexp` into `dir`, each atomically.
pub fn write_run_dir(dir: &Path, record: &RunRecord) -> std::io::Result<()> {
    let mut json = serde_json::to_string_pretty(record).map_err(std::io::Error::other)?;
    json.push('\n');
    let champion = format!("{}\n", record.best.expr);
    write_atomic_all(&[
        (&dir.join(CHAMPION_FILE), champion.as_bytes()),
        (&dir.join(RUN_FILE), json.as_bytes()),
    ])
}

/// Reads a run directory's record.
pub fn read_run(dir: &Path) -> Result<RunRecord, String> {
    let path = dir.join(RUN_FILE);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}
