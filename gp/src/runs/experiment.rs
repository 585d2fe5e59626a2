//! Experiments: a set of configurations × repetitions, each run in its own directory.
//!
//! An experiment directory holds `experiment.json` (the definition: seed,
//! repetitions and every configuration in full), `runs/NAME-rREP/` (one
//! ordinary run directory per run, see [`crate::runs::run`], named like
//! `NA02-r000`: the repetition in at least three digits) and `summary.json`
//! (best J of every run). Run `i` is repetition `i % reps` of configuration
//! `i / reps`, with seed [`repetition_seed`]`(seed, NAME, rep)`, so a run is
//! fully determined by the definition and its index and writes only its own
//! directory. Starting an experiment again skips finished runs, resumes
//! in-flight ones from their checkpoints (after checking that they belong to
//! the same configuration and seed) and starts the rest; a definition that
//! differs from the stored one is an error that names what differs, never a
//! silent mix. Only the repetitions may be raised: a repetition's seed and
//! directory do not depend on how many there are, so the new ones are the
//! runs a larger experiment would have had.
//!
//! Several processes, on one machine or on the nodes of a cluster sharing
//! the directory, may work on the same experiment at once (the tasks of a job
//! array, each with its own [`Selection::Shard`], balanced by expected cost in
//! [`crate::runs::shards`]). No two of them ever write the same file: a run is
//! carried out only under its lock (`.locks/NAME-rREP.lock`, see
//! [`crate::runs::lock`]), so a run that another process holds is left to it
//! ([`Action::Busy`]); the manifest and `summary.json` are written only under
//! the experiment's lock, and each process writes the summary of whatever is
//! finished when it stops, so the last one to finish leaves the complete
//! summary.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::engine::Observer;
use crate::json_float::number_or_null;
use crate::median::median;
use crate::runs::atomic_file::{naming_path, write_atomic};
use crate::runs::config::{RunConfig, repetition_seed, setting_differences};
use crate::runs::lock::{lock, try_lock};
use crate::runs::run::{DirState, RunError, RunOptions, dir_state, execute, read_run, resume};
use crate::runs::shards::{expected_cost, plan};

/// The file holding the experiment's definition.
pub const MANIFEST_FILE: &str = "experiment.json";
/// The file holding the summary of all finished runs.
pub const SUMMARY_FILE: &str = "summary.json";
/// The directory holding the run directories.
pub const RUNS_DIR: &str = "runs";
/// The lock taken to write the manifest or the summary.
const EXPERIMENT_LOCK: &str = "experiment";

/// What determines an experiment: every run follows from it and the run's index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Definition {
    /// The experiment seed, from which every run's seed is derived.
    pub seed: u64,
    /// Repetitions per configuration.
    pub reps: u32,
    /// The configurations, in order.
    pub configs: Vec<RunConfig>,
}

/// Why an experiment could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The definition itself is unusable (no configurations, duplicate names, …).
    #[error("experiment: {0}")]
    Definition(String),
    /// `experiment.json` exists but cannot be read or differs from the request.
    #[error("{}: {message}", path.display())]
    Manifest { path: PathBuf, message: String },
    /// A finished run directory belongs to another configuration or seed.
    #[error("{}: {message}", path.display())]
    Foreign { path: PathBuf, message: String },
    /// The selection (`--only-index`, `--shard`) is out of range.
    #[error("{0}")]
    Selection(String),
    /// A run failed.
    #[error("run {index} ({}): {source}", dir.display())]
    Run {
        index: usize,
        dir: PathBuf,
        source: RunError,
    },
    /// A file could not be written (the message names it).
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// One run of an experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct Slot {
    /// Its index, `config_index * reps + rep`.
    pub index: usize,
    /// Index of its configuration in the definition.
    pub config_index: usize,
    /// Its repetition, from 0.
    pub rep: u32,
    /// Its seed.
    pub seed: u64,
    /// Its run directory.
    pub dir: PathBuf,
}

/// Which runs one process carries out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    /// Every run.
    All,
    /// The run with this index.
    Index(usize),
    /// Shard `k` of `n`, balanced by expected cost (see `Experiment::shard_plan`).
    Shard { k: usize, n: usize },
}

/// What happened to a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// It was finished before; nothing was done.
    Skipped,
    /// It was continued from its checkpoint.
    Resumed,
    /// It was run from the start.
    Started,
    /// Another process is carrying it out; it was left alone.
    Busy,
}

/// The state of one shard's runs, as `servogp shards` shows it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShardStatus {
    /// The shard number K.
    pub shard: usize,
    /// Indices of its runs.
    pub runs: Vec<usize>,
    /// How many of them are finished.
    pub finished: usize,
    /// How many have a checkpoint (running now, or stopped before the end).
    pub in_flight: usize,
    /// How many have not started.
    pub pending: usize,
    /// Its share of the experiment's expected cost, 0 … 1.
    pub cost_share: f64,
}

/// An experiment directory with its definition.
#[derive(Debug)]
pub struct Experiment {
    root: PathBuf,
    definition: Definition,
}

impl Definition {
    /// Checks the definition: at least one configuration and repetition, each valid, names distinct.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        if self.configs.is_empty() {
            return Err(ExperimentError::Definition(
                "no configurations given".into(),
            ));
        }
        if self.reps == 0 {
            return Err(ExperimentError::Definition(
                "--reps must be at least 1".into(),
            ));
        }
        for (i, c) in self.configs.iter().enumerate() {
            c.validate().map_err(|e| {
                ExperimentError::Definition(format!("configuration {}: {e}", c.name))
            })?;
            if self.configs[..i].iter().any(|o| o.name == c.name) {
                return Err(ExperimentError::Definition(format!(
                    "configuration {} appears twice (run directories are named after configurations)",
                    c.name
                )));
            }
        }
        Ok(())
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.configs.len() * self.reps as usize
    }

    /// Whether there are no runs (never true for a validated definition).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Experiment {
    /// Opens (creating if needed) the experiment in `root` for `definition`:
    /// writes `experiment.json` if absent, or checks that the stored one is the same.
    pub fn open(root: &Path, definition: Definition) -> Result<Experiment, ExperimentError> {
        definition.validate()?;
        // Tasks of a job array start together: one of them writes the
        // manifest, the others then read and check it.
        let _lock = lock(root, EXPERIMENT_LOCK)?;
        let path = root.join(MANIFEST_FILE);
        let manifest_err = |message: String| ExperimentError::Manifest {
            path: path.clone(),
            message,
        };
        match std::fs::read(&path) {
            Ok(bytes) => {
                let stored = decode_manifest(&bytes).map_err(manifest_err)?;
                let same_but_reps = Definition {
                    reps: definition.reps,
                    ..stored.clone()
                };
                if let Some(diff) = describe_difference(&same_but_reps, &definition) {
                    return Err(manifest_err(format!(
                        "this directory holds another experiment ({diff}); choose another --out"
                    )));
                }
                if definition.reps < stored.reps {
                    return Err(manifest_err(format!(
                        "the experiment has {} repetitions, {} requested; repetitions can be \
                         raised but not lowered (select runs with --only-index or --shard instead)",
                        stored.reps, definition.reps
                    )));
                }
                if definition.reps > stored.reps {
                    // The new repetitions get the seeds and directories they would have had.
                    write_atomic(&path, encode_manifest(&definition).as_bytes())?;
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(root.join(RUNS_DIR))
                    .map_err(|e| naming_path(e, "create", root))?;
                write_atomic(&path, encode_manifest(&definition).as_bytes())?;
            }
            Err(e) => return Err(manifest_err(format!("cannot read: {e}"))),
        }
        Ok(Experiment {
            root: root.to_path_buf(),
            definition,
        })
    }

    /// Reads the experiment in `root` as it is, changing nothing (for
    /// reports on finished or running experiments); a directory without
    /// `experiment.json` is an error naming it.
    pub fn read(root: &Path) -> Result<Experiment, ExperimentError> {
        let path = root.join(MANIFEST_FILE);
        let manifest_err = |message: String| ExperimentError::Manifest {
            path: path.clone(),
            message,
        };
        if !root.is_dir() {
            return Err(ExperimentError::Manifest {
                path: root.to_path_buf(),
                message: "no such directory: not an experiment".into(),
            });
        }
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(manifest_err(
                    "not found: this directory holds no experiment (written by `servogp experiment`)"
                        .into(),
                ));
            }
            Err(e) => return Err(manifest_err(format!("cannot read: {e}"))),
        };
        let definition = decode_manifest(&bytes).map_err(manifest_err)?;
        definition.validate()?;
        Ok(Experiment {
            root: root.to_path_buf(),
            definition,
        })
    }

    /// The definition.
    pub fn definition(&self) -> &Definition {
        &self.definition
    }

    /// Every run, in index order.
    pub fn slots(&self) -> Vec<Slot> {
        let d = &self.definition;
        let mut slots = Vec::with_capacity(d.len());
        for (ci, c) in d.configs.iter().enumerate() {
            for rep in 0..d.reps {
                slots.push(Slot {
                    index: slots.len(),
                    config_index: ci,
                    rep,
                    seed: repetition_seed(d.seed, &c.name, rep),
                    dir: self
                        .root
                        .join(RUNS_DIR)
                        .join(format!("{}-r{rep:03}", c.name)),
                });
            }
        }
        slots
    }

    /// The runs `selection` picks.
    pub fn select(&self, selection: Selection) -> Result<Vec<Slot>, ExperimentError> {
        let all = self.slots();
        let n_runs = all.len();
        Ok(match selection {
            Selection::All => all,
            Selection::Index(i) if i < n_runs => vec![all[i].clone()],
            Selection::Index(i) => {
                return Err(ExperimentError::Selection(format!(
                    "--only-index {i} is out of range: the experiment has {n_runs} runs (0 … {})",
                    n_runs - 1
                )));
            }
            Selection::Shard { k, n } if n > 0 && k < n => {
                let shard_of = self.shard_plan(n);
                all.into_iter().filter(|s| shard_of[s.index] == k).collect()
            }
            Selection::Shard { k, n } => {
                return Err(ExperimentError::Selection(format!(
                    "--shard {k}/{n}: need N ≥ 1 and 0 ≤ K < N"
                )));
            }
        })
    }

    /// The shard (0 … n−1) of every run when the experiment is divided into
    /// `n` shards: balanced by each run's expected cost (a configuration's
    /// population × generations × simulated steps), so equal-cost runs go
    /// round-robin and one configuration's repetitions spread across shards.
    fn shard_plan(&self, n: usize) -> Vec<usize> {
        plan(&self.run_costs(), n.max(1))
    }

    /// The expected cost of every run, in index order.
    fn run_costs(&self) -> Vec<u64> {
        let per_config: Vec<u64> = self.definition.configs.iter().map(expected_cost).collect();
        self.slots()
            .iter()
            .map(|s| per_config[s.config_index])
            .collect()
    }

    /// Each of `n` shards with the state of its runs on disk now.
    pub fn shard_status(&self, n: usize) -> Vec<ShardStatus> {
        let n = n.max(1);
        let costs = self.run_costs();
        let shard_of = plan(&costs, n);
        let mut status: Vec<ShardStatus> = (0..n)
            .map(|shard| ShardStatus {
                shard,
                runs: Vec::new(),
                finished: 0,
                in_flight: 0,
                pending: 0,
                cost_share: 0.0,
            })
            .collect();
        let mut total_cost = 0.0;
        for slot in self.slots() {
            let s = &mut status[shard_of[slot.index]];
            s.runs.push(slot.index);
            match dir_state(&slot.dir) {
                DirState::Finished => s.finished += 1,
                DirState::InFlight => s.in_flight += 1,
                DirState::Empty => s.pending += 1,
            }
            let cost = costs[slot.index] as f64;
            s.cost_share += cost;
            total_cost += cost;
        }
        if total_cost > 0.0 {
            for s in &mut status {
                s.cost_share /= total_cost;
            }
        }
        status
    }

    /// Carries out one run: leaves it if another process holds it, skips it
    /// if finished, resumes it if in flight, starts it otherwise. `how` gives the back end, the checkpoint interval
    /// and the stop flag; the run directory is the slot's, and nothing is
    /// forced or kept beyond the run's results.
    pub fn run_slot(
        &self,
        slot: &Slot,
        how: &RunOptions,
        observer: &mut dyn Observer,
    ) -> Result<Action, ExperimentError> {
        let config = &self.definition.configs[slot.config_index];
        let run_err = |source: RunError| ExperimentError::Run {
            index: slot.index,
            dir: slot.dir.clone(),
            source,
        };
        let options = RunOptions {
            out_dir: slot.dir.clone(),
            force: false,
            keep_final_state: false,
            ..how.clone()
        };
        let name = slot
            .dir
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        // Held until the run is done or stopped; the system drops it if the process dies.
        let Some(_lock) = try_lock(&self.root, &name)? else {
            return Ok(Action::Busy);
        };
        match dir_state(&slot.dir) {
            DirState::Finished => {
                let record = read_run(&slot.dir).map_err(|message| ExperimentError::Foreign {
                    path: slot.dir.clone(),
                    message,
                })?;
                if record.seed != slot.seed || record.config != *config {
                    return Err(ExperimentError::Foreign {
                        path: slot.dir.clone(),
                        message: format!(
                            "holds a run of {} seed {}, expected {} seed {}",
                            record.config.name, record.seed, config.name, slot.seed
                        ),
                    });
                }
                Ok(Action::Skipped)
            }
            DirState::InFlight => {
                resume(&options, Some((config, slot.seed)), observer).map_err(run_err)?;
                Ok(Action::Resumed)
            }
            DirState::Empty => {
                execute(config, slot.seed, &options, observer).map_err(run_err)?;
                Ok(Action::Started)
            }
        }
    }

    /// Writes `summary.json` (atomically, under the experiment's lock) from
    /// the run directories as they are now, and returns it. Finished runs
    /// never change, so the summary written last holds every run finished
    /// by then.
    pub fn write_summary(&self) -> Result<serde_json::Value, ExperimentError> {
        let _lock = lock(&self.root, EXPERIMENT_LOCK)?;
        let d = &self.definition;
        let slots = self.slots();
        let mut runs = Vec::with_capacity(slots.len());
        let mut per_config = serde_json::Map::new();
        let mut pids: Vec<(&crate::sim::params::ServoParams, serde_json::Value)> = Vec::new();
        for (ci, c) in d.configs.iter().enumerate() {
            let mut js = Vec::new();
            for slot in slots.iter().filter(|s| s.config_index == ci) {
                let dir = relative(&slot.dir, &self.root);
                let state = dir_state(&slot.dir);
                let mut entry = json!({
                    "index": slot.index,
                    "config": c.name,
                    "rep": slot.rep,
                    "seed": slot.seed,
                    "dir": dir,
                    "state": match state {
                        DirState::Finished => "finished",
                        DirState::InFlight => "in-flight",
                        DirState::Empty => "pending",
                    },
                });
                if state == DirState::Finished {
                    let r = read_run(&slot.dir).map_err(|message| ExperimentError::Foreign {
                        path: slot.dir.clone(),
                        message,
                    })?;
                    js.push(r.best.j);
                    let fields = entry.as_object_mut().expect("an object");
                    fields.insert("best_j".into(), number_or_null(r.best.j));
                    fields.insert("best_expr".into(), r.best.expr.into());
                    fields.insert("best_generation".into(), r.best.generation.into());
                    fields.insert("generations".into(), r.generations.into());
                    fields.insert("evaluations".into(), r.evaluations.into());
                    fields.insert("ideal_found".into(), r.ideal_found.into());
                }
                runs.push(entry);
            }
            js.sort_by(f64::total_cmp);
            let pid = match pids.iter().find(|(servo, _)| **servo == c.servo) {
                Some((_, pid)) => pid.clone(),
                None => {
                    let pid = pid_json(&c.servo);
                    pids.push((&c.servo, pid.clone()));
                    pid
                }
            };
            per_config.insert(
                c.name.clone(),
                json!({
                    "finished": js.len(),
                    "best_j": js.first().map_or(serde_json::Value::Null, |&j| number_or_null(j)),
                    "median_j": median(&js).map_or(serde_json::Value::Null, number_or_null),
                    "pid": pid,
                }),
            );
        }
        let finished = runs.iter().filter(|r| r["state"] == "finished").count();
        let summary = json!({
            "tool": crate::runs::tool_version(),
            "seed": d.seed,
            "reps": d.reps,
            "configs": d.configs.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
            "runs_total": runs.len(),
            "runs_finished": finished,
            "paper_pid": crate::sim::pid::PAPER_PID,
            "per_config": per_config,
            "runs": runs,
        });
        let mut text = serde_json::to_string_pretty(&summary).map_err(std::io::Error::other)?;
        text.push('\n');
        write_atomic(&self.root.join(SUMMARY_FILE), text.as_bytes())?;
        Ok(summary)
    }
}

/// The PID at the paper's t_s under a configuration's servo, or `error`
/// when the scenario cannot be built. Its outcome holds `direction_changes`
/// only when the penalty counts them
/// ([`crate::sim::params::FitnessParams::recorded_direction_changes`]).
fn pid_json(servo: &crate::sim::params::ServoParams) -> serde_json::Value {
    match crate::sim::pid::beside_run(servo) {
        Ok(at) => {
            let mut value = json!({ "at_paper_ts": at });
            let recorded = servo
                .fitness
                .recorded_direction_changes(at.outcome.direction_changes);
            if recorded.is_none()
                && let Some(outcome) = value["at_paper_ts"]["outcome"].as_object_mut()
            {
                outcome.remove("direction_changes");
            }
            value
        }
        Err(e) => json!({ "error": e.to_string() }),
    }
}

/// The manifest's text: the definition with the configurations as TOML
/// (whose float syntax reads back to the same bits).
fn encode_manifest(d: &Definition) -> String {
    let configs: Vec<String> = d.configs.iter().map(RunConfig::to_toml).collect();
    let mut text = serde_json::to_string_pretty(&json!({
        "tool": crate::runs::tool_version(),
        "seed": d.seed,
        "reps": d.reps,
        "configs_toml": configs,
    }))
    .expect("a JSON value serializes");
    text.push('\n');
    text
}

fn decode_manifest(bytes: &[u8]) -> Result<Definition, String> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Manifest {
        #[allow(dead_code)]
        tool: String,
        seed: u64,
        reps: u32,
        configs_toml: Vec<String>,
    }
    let m: Manifest = serde_json::from_slice(bytes).map_err(|e| format!("not a manifest: {e}"))?;
    let configs = m
        .configs_toml
        .iter()
        .enumerate()
        .map(|(i, t)| {
            toml::from_str::<RunConfig>(t)
                .map_err(|e| format!("configuration {i}: {}", e.message()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Definition {
        seed: m.seed,
        reps: m.reps,
        configs,
    })
}

/// The first difference between a stored and a requested definition, for
/// the error message; for a configuration, every setting that differs.
fn describe_difference(stored: &Definition, requested: &Definition) -> Option<String> {
    if stored.seed != requested.seed {
        return Some(format!(
            "seed {} there, {} requested",
            stored.seed, requested.seed
        ));
    }
    let names = |d: &Definition| d.configs.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
    if names(stored) != names(requested) {
        return Some(format!(
            "configurations {} there, {} requested",
            names(stored).join(","),
            names(requested).join(",")
        ));
    }
    stored
        .configs
        .iter()
        .zip(&requested.configs)
        .find(|(a, b)| a != b)
        .map(|(a, b)| {
            let settings: Vec<String> = setting_differences(a, b)
                .iter()
                .map(ToString::to_string)
                .collect();
            format!(
                "the settings of {} differ, there / requested: {}",
                a.name,
                settings.join("; ")
            )
        })
}

fn relative(path: &Path, root: &Path) -> String {
    path.strip_prefix(root)
        .unwrap_or(path)
        .display()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn definition(reps: u32) -> Definition {
        Definition {
            seed: 3,
            reps,
            configs: ["NA02", "F01a"]
                .iter()
                .map(|n| crate::runs::config::preset(n).unwrap())
                .collect(),
        }
    }

    #[test]
    fn slots_are_config_major_with_repetition_seeds() {
        let dir = tempfile::tempdir().unwrap();
        let e = Experiment::open(dir.path(), definition(3)).unwrap();
        let slots = e.slots();
        assert_eq!(slots.len(), 6);
        assert_eq!(slots[4].config_index, 1);
        assert_eq!(slots[4].rep, 1);
        assert_eq!(slots[4].seed, repetition_seed(3, "F01a", 1));
        assert!(slots[4].dir.ends_with("runs/F01a-r001"));
        let shard = e.select(Selection::Shard { k: 1, n: 4 }).unwrap();
        assert_eq!(
            shard.iter().map(|s| s.index).collect::<Vec<_>>(),
            vec![1, 5]
        );
        assert!(e.select(Selection::Index(6)).is_err());
        assert!(e.select(Selection::Shard { k: 4, n: 4 }).is_err());
    }

    #[test]
    fn reopening_with_another_definition_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        Experiment::open(dir.path(), definition(2)).unwrap();
        Experiment::open(dir.path(), definition(2)).unwrap();
        let mut other = definition(2);
        other.configs[1].gp.population = 10;
        let e = Experiment::open(dir.path(), other).unwrap_err();
        assert!(
            e.to_string()
                .contains("settings of F01a differ, there / requested: gp.population: 1000 / 10"),
            "{e}"
        );
        let mut other = definition(2);
        other.seed = 4;
        let e = Experiment::open(dir.path(), other).unwrap_err();
        assert!(e.to_string().contains("seed 3 there, 4 requested"), "{e}");
    }

    #[test]
    fn repetitions_can_be_raised_not_lowered() {
        let dir = tempfile::tempdir().unwrap();
        let before = Experiment::open(dir.path(), definition(2)).unwrap().slots();
        let after = Experiment::open(dir.path(), definition(3)).unwrap().slots();
        // Old runs keep seed and directory; the manifest now says 3.
        for old in &before {
            let same = after
                .iter()
                .find(|s| s.dir == old.dir)
                .expect("an old run keeps its directory");
            assert_eq!((same.seed, same.rep), (old.seed, old.rep));
        }
        assert_eq!(after.len(), 6);
        assert!(Experiment::open(dir.path(), definition(3)).is_ok());
        let e = Experiment::open(dir.path(), definition(2)).unwrap_err();
        assert!(e.to_string().contains("raised but not lowered"), "{e}");
    }

    #[test]
    fn a_run_another_process_holds_is_left_to_it() {
        let dir = tempfile::tempdir().unwrap();
        let mut d = definition(1);
        for c in &mut d.configs {
            c.gp.population = 8;
            c.gp.generations = 1;
        }
        let e = Experiment::open(dir.path(), d).unwrap();
        let slot = &e.slots()[0];
        let how = RunOptions::new(PathBuf::new());
        let mut observer = crate::engine::NoObserver;
        let held = try_lock(dir.path(), "NA02-r000").unwrap().expect("free");
        assert_eq!(e.run_slot(slot, &how, &mut observer).unwrap(), Action::Busy);
        assert_eq!(dir_state(&slot.dir), DirState::Empty);
        drop(held);
        assert_eq!(
            e.run_slot(slot, &how, &mut observer).unwrap(),
            Action::Started
        );
        assert_eq!(dir_state(&slot.dir), DirState::Finished);
    }

    #[test]
    fn shards_balance_expected_cost() {
        let dir = tempfile::tempdir().unwrap();
        let mut d = definition(4);
        // F01a's runs cost three times NA02's: 4 × 1 + 4 × 3 = 16, 8 per shard.
        d.configs[1].gp.generations *= 3;
        let e = Experiment::open(dir.path(), d).unwrap();
        let status = e.shard_status(2);
        for s in &status {
            assert_eq!(s.cost_share, 0.5, "{status:?}");
            // Each shard holds two runs of each configuration.
            assert_eq!(s.runs.iter().filter(|&&i| i < 4).count(), 2, "{status:?}");
            assert_eq!(s.pending, 4);
        }
        let mut all: Vec<usize> = status.iter().flat_map(|s| s.runs.clone()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..8).collect::<Vec<_>>());
    }

    #[test]
    fn bad_definitions_are_refused() {
        let mut d = definition(1);
        d.configs.push(d.configs[0].clone());
        assert!(d.validate().unwrap_err().to_string().contains("twice"));
        assert!(definition(0).validate().is_err());
    }
}
