//! One GP run from configuration and seed to a finished run directory.
//!
//! A run is fully determined by its [`RunConfig`] and seed and writes only its
//! own directory: `run.json` (configuration, seed, best-of-run, per-generation
//! statistics, counts, timing) and the champion as `best.sexp`. Both are
//! written atomically, so a directory never holds a half-written result.
//! The champion is the tree of the applied control: under `gp.symmetry =
//! "odd"` the odd part of the evolved tree (docs/model.md §12.2), so every
//! command that reads it simulates what the fitness simulated, while the
//! checkpoints keep the evolved trees.
//!
//! While it runs, a run also writes a [`checkpoint`] every
//! `checkpoint_every` generations; [`resume`] continues from it, and the
//! resumed run's `run.json` equals an uninterrupted run's apart from
//! `timing`. When the run finishes, `run.json` is written first and the
//! checkpoint removed afterwards: a directory with `run.json` is finished
//! (whether or not a stale checkpoint survived a crash in between), one with
//! only a checkpoint is in flight.
//!
//! A run asked to stop (its [`RunOptions::stop`] flag, set by a signal
//! handler) finishes the generation in progress, writes a checkpoint and
//! returns [`RunError::Interrupted`]. A finished run may keep its final
//! state (`final.ckpt`); [`extend`] continues it for more generations, and
//! the result equals a run configured with those generations from the start,
//! because nothing in the engine depends on the number of generations to come.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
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
/// The file holding a finished run's final state, for [`extend`] (a checkpoint).
pub const FINAL_STATE_FILE: &str = "final.ckpt";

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
    /// Keep the final state in [`FINAL_STATE_FILE`] when the run finishes, so
    /// that it can be continued for more generations.
    pub keep_final_state: bool,
    /// When set (by a signal handler, say), the run stops after the current
    /// generation, writes a checkpoint and returns [`RunError::Interrupted`].
    pub stop: Option<Arc<AtomicBool>>,
}

impl RunOptions {
    /// Options for a run in `out_dir`: the default back end, no `force`,
    /// the default checkpoint interval, no final state, no stop flag.
    pub fn new(out_dir: PathBuf) -> RunOptions {
        RunOptions {
            out_dir,
            backend: Backend::default(),
            force: false,
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            keep_final_state: false,
            stop: None,
        }
    }

    fn stop_requested(&self) -> bool {
        self.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst))
    }
}

/// The default checkpoint interval in generations.
pub const DEFAULT_CHECKPOINT_EVERY: usize = 10;

/// The best-of-run individual with its closed-loop figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestRecord {
    /// The champion as an s-expression: the tree of the applied control (under
    /// `gp.symmetry = "odd"` the odd part of the evolved tree).
    pub expr: String,
    /// Its fitness J (with the penalty, if it applied); `null` means +∞.
    #[serde(deserialize_with = "crate::json_float::null_as_infinity")]
    pub j: f64,
    /// Its mean squared tracking error over the fitness windows (`null`: +∞).
    #[serde(deserialize_with = "crate::json_float::null_as_infinity")]
    pub mse: f64,
    /// Zero crossings of its control signal.
    pub zero_crossings: u32,
    /// Direction changes of its control signal within the fitness windows,
    /// recorded only when the penalty counts them
    /// ([`crate::sim::params::FitnessParams::recorded_direction_changes`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_changes: Option<u32>,
    /// The generation in which it was found.
    pub generation: usize,
    /// Nodes in its tree.
    pub size: usize,
    /// Depth of its tree in levels.
    pub depth: usize,
}

impl BestRecord {
    /// Whether the penalty was added to its J. The record holds J and the
    /// MSE it was made of: J is the MSE exactly when no penalty was added
    /// (on several training trajectories both are means over them), and
    /// more by the penalty (or its share) when one was, whatever the
    /// penalty was set to. A non-finite J is not penalized but invalid.
    pub fn penalized(&self) -> bool {
        self.j.is_finite() && self.j > self.mse
    }
}

/// Figures that depend on the machine and the binary, not on the seed:
/// excluded when runs are compared.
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
    /// The commit the binary that wrote the record was built from
    /// ([`crate::runs::provenance::build_commit`]); absent in records
    /// written before it was recorded, or by a binary built outside git.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commit: Option<String>,
    /// The CPU of the machine that wrote the record, as `lscpu` names it
    /// ([`crate::runs::provenance::cpu`]); absent as `commit` is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu: Option<String>,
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
    /// Closed-loop evaluations spent on constant tuning (`gp.tune_every`),
    /// beside `evaluations`; written only when tuning ran.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tuning_evaluations: u64,
    /// Whether an individual with J = 0 was found.
    pub ideal_found: bool,
    /// Statistics of every generation.
    pub per_generation: Vec<GenerationStats>,
    /// Machine-dependent figures.
    pub timing: Timing,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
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
    /// `--resume` was asked for a path where nothing exists.
    #[error("{}: no such directory, so no run to resume (give the run directory that holds {})", .0.display(), checkpoint::CHECKPOINT_FILE)]
    NoSuchDirectory(PathBuf),
    /// `--resume` was asked for a file, not a run directory.
    #[error("{} is a file, not a run directory (give the directory that holds {})", .0.display(), checkpoint::CHECKPOINT_FILE)]
    NotADirectory(PathBuf),
    /// `--resume` was asked for a directory without a checkpoint.
    #[error("{} has no checkpoint ({}) to resume from", .0.display(), checkpoint::CHECKPOINT_FILE)]
    NoCheckpoint(PathBuf),
    /// The run was asked to stop; its state after `done` generations is in the checkpoint.
    #[error(
        "interrupted after {done} of {total} generations; the checkpoint {} holds them",
        checkpoint.display()
    )]
    Interrupted {
        /// The checkpoint written (in the run directory).
        checkpoint: PathBuf,
        /// Generations evaluated.
        done: usize,
        /// Generations configured.
        total: usize,
    },
    /// `extend` was asked for a run without a kept final state.
    #[error(
        "{} holds no final state ({FINAL_STATE_FILE}) to continue from: runs started by \
         `servogp evolve` keep one, experiment runs do not; run again with the larger --gens",
        .0.display()
    )]
    NoFinalState(PathBuf),
    /// `extend` was asked for a number of generations the run cannot grow to.
    #[error("{}: {message}", dir.display())]
    CannotExtend { dir: PathBuf, message: String },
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
    let evaluator = evaluator_for(config, options.backend)?;
    let engine = Engine::new(config.gp.clone(), seed)
        .map_err(|e| crate::runs::config::ConfigError::Invalid(e.to_string()))?;
    drive(config, seed, engine, 0.0, &evaluator, options, observer)
}

/// The evaluator of a run: its servo scenario and its symmetry constraint
/// (the engine evolves trees, the evaluator simulates their applied trees).
fn evaluator_for(config: &RunConfig, backend: Backend) -> Result<SimEvaluator, RunError> {
    let training = Scenario::training(&config.servo)?;
    Ok(SimEvaluator::for_training(training, backend).with_symmetry(config.gp.symmetry))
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

/// Refuses a path to resume from that does not exist or is a file, before
/// its contents are looked at (a missing directory has no checkpoint, but
/// saying so would hide the typo).
pub fn check_is_directory(dir: &Path) -> Result<(), RunError> {
    if !dir.exists() {
        Err(RunError::NoSuchDirectory(dir.to_path_buf()))
    } else if !dir.is_dir() {
        Err(RunError::NotADirectory(dir.to_path_buf()))
    } else {
        Ok(())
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
    check_is_directory(dir)?;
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
    continue_from(ckpt, options, observer)
}

/// Continues the finished run in `source` until it has evaluated
/// `generations` generations in all, from its kept final state, and writes
/// the result into `options.out_dir` (which may be `source` itself with
/// `options.force`). The record equals that of a run configured with
/// `generations` from the start, apart from `timing`.
pub fn extend(
    source: &Path,
    generations: usize,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunRecord, RunError> {
    let cannot = |message: String| RunError::CannotExtend {
        dir: source.to_path_buf(),
        message,
    };
    if dir_state(source) != DirState::Finished {
        return Err(cannot(format!(
            "holds no finished run ({RUN_FILE}) to continue"
        )));
    }
    let state = source.join(FINAL_STATE_FILE);
    if !state.exists() {
        return Err(RunError::NoFinalState(source.to_path_buf()));
    }
    let mut ckpt = checkpoint::read(&state)?;
    let done = ckpt.engine.generation();
    if generations <= done {
        return Err(cannot(format!(
            "the run has evaluated {done} generations; --gens must be more than that to continue it, got {generations}"
        )));
    }
    if ckpt.engine.stopped_on_ideal() {
        return Err(cannot(
            "the run found an ideal controller (J = 0) and stopped; there is nothing to continue"
                .to_string(),
        ));
    }
    let same_dir = options.out_dir == source;
    if same_dir && !options.force {
        return Err(cannot(
            "continuing a finished run replaces its results: give --out NEW_DIR for a new run \
             directory, or --force to continue it in place"
                .to_string(),
        ));
    }
    if !same_dir {
        if dir_state(&options.out_dir) != DirState::Empty && !options.force {
            return Err(RunError::Exists(options.out_dir.clone()));
        }
        std::fs::create_dir_all(&options.out_dir)
            .map_err(|e| naming_path(e, "create", &options.out_dir))?;
    }
    ckpt.engine
        .extend_generations(generations)
        .map_err(|e| cannot(e.to_string()))?;
    ckpt.config.gp.generations = generations;
    continue_from(ckpt, options, observer)
}

/// Steps the run of a checkpoint (or final state) to its end.
fn continue_from(
    ckpt: checkpoint::Checkpoint,
    options: &RunOptions,
    observer: &mut dyn Observer,
) -> Result<RunRecord, RunError> {
    let evaluator = evaluator_for(&ckpt.config, options.backend)?;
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
/// run directory and removes the checkpoint (keeping the final state if asked).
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
    let total = engine.params().generations;
    observer.started(engine.generation(), total);
    let checkpoint_file = checkpoint_path(&options.out_dir);
    while !engine.is_finished() {
        engine.step(evaluator, observer);
        if engine.is_finished() {
            break;
        }
        let every = options.checkpoint_every;
        let stop = options.stop_requested();
        if stop || (every > 0 && engine.generation().is_multiple_of(every)) {
            let elapsed = elapsed_before + start.elapsed().as_secs_f64();
            checkpoint::write(&checkpoint_file, config, seed, &engine, elapsed)?;
        }
        if stop {
            // An earlier result replaced with --force goes only now, so the
            // directory is in flight and resumable (until here it kept the
            // earlier result, in case this run failed).
            remove_results(&options.out_dir)?;
            return Err(RunError::Interrupted {
                checkpoint: checkpoint_file,
                done: engine.generation(),
                total,
            });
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
        tuning_evaluations: engine.tuning_evaluations(),
        ideal_found: summary.ideal_found,
        per_generation: summary.stats,
        timing: Timing {
            engine: options.backend.name().to_string(),
            threads: rayon::current_num_threads(),
            wall_s,
            evals_per_s: (summary.evaluations - evaluations_before) as f64 / session_s.max(1e-9),
            cache,
            cache_hit_rate: cache.hit_rate(),
            commit: crate::runs::provenance::build_commit().map(str::to_string),
            cpu: crate::runs::provenance::cpu(),
        },
    };
    let final_state = options.out_dir.join(FINAL_STATE_FILE);
    if options.keep_final_state {
        checkpoint::write(&final_state, config, seed, &engine, wall_s)?;
    } else {
        remove_if_present(&final_state)?;
    }
    write_run_dir(&options.out_dir, &record)?;
    crate::runs::pareto::write_front_of(&options.out_dir, evaluator, engine.hall_of_fame())?;
    // The finished run.json is what counts; a checkpoint left by a crash here is stale but harmless.
    remove_if_present(&checkpoint_file)?;
    Ok(record)
}

/// Removes a finished run's files from `dir`: its record, champion, final state and front.
fn remove_results(dir: &Path) -> Result<(), RunError> {
    use crate::runs::pareto::{PARETO_CSV, PARETO_JSON};
    for file in [
        RUN_FILE,
        CHAMPION_FILE,
        FINAL_STATE_FILE,
        PARETO_JSON,
        PARETO_CSV,
    ] {
        remove_if_present(&dir.join(file))?;
    }
    Ok(())
}

fn remove_if_present(path: &Path) -> Result<(), RunError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(RunError::Io(naming_path(e, "remove", path))),
    }
}

/// The record of the best individual: its applied tree (the evolved tree
/// itself without a symmetry constraint), which is what every command that
/// reads `best.sexp` simulates, with that tree's J, size and depth.
fn best_record(evaluator: &SimEvaluator, best: &Individual, generation: usize) -> BestRecord {
    let outcome = evaluator.outcome(&best.tree);
    let applied = evaluator.applied(&best.tree);
    BestRecord {
        expr: applied.to_string(),
        j: best.fitness,
        mse: outcome.mse,
        zero_crossings: outcome.zero_crossings,
        direction_changes: evaluator
            .scenario()
            .params()
            .fitness
            .recorded_direction_changes(outcome.direction_changes),
        generation,
        size: applied.len(),
        depth: applied.depth(),
    }
}

/// Writes `run.json` and `best.sexp` into `dir`, each atomically.
fn write_run_dir(dir: &Path, record: &RunRecord) -> std::io::Result<()> {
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
