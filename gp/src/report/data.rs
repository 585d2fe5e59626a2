//! What a report is made of: the experiment's definition, every finished
//! run's record, what is still missing, the PID references per servo, the
//! figures written and where the report was made. The other report modules share these types;
//! this file imports none of them.

use std::path::{Path, PathBuf};

use crate::runs::config::RunConfig;
use crate::runs::experiment::{Definition, Experiment, ExperimentError};
use crate::runs::run::{DirState, RunRecord, dir_state, read_run};
use crate::sim::params::{SensorKind, ServoParams};
use crate::sim::pid::{PAPER_J, at_paper_ts_training, default_sweep_best_training};
use crate::sim::{Scenario, SimError};

/// One finished run.
#[derive(Clone, Debug)]
pub struct FinishedRun {
    pub rep: u32,
    pub dir: PathBuf,
    pub record: RunRecord,
}

/// One configuration with its finished runs and the count of the rest.
#[derive(Clone, Debug)]
pub struct ConfigRuns {
    pub config: RunConfig,
    /// Finished runs, in repetition order.
    pub finished: Vec<FinishedRun>,
    /// Runs with a checkpoint and no `run.json`.
    pub in_flight: usize,
    /// Runs not started.
    pub pending: usize,
}

impl ConfigRuns {
    /// Runs not (yet) finished.
    pub fn missing(&self) -> usize {
        self.in_flight + self.pending
    }

    /// Best-of-run J of every finished run, in repetition order.
    pub fn best_js(&self) -> Vec<f64> {
        self.finished.iter().map(|r| r.record.best.j).collect()
    }

    /// The finished run with the lowest J (the earlier wins ties), if any.
    pub fn best_run(&self) -> Option<&FinishedRun> {
        self.finished
            .iter()
            .min_by(|a, b| a.record.best.j.total_cmp(&b.record.best.j))
    }
}

/// Which of the paper's tables a configuration belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableKind {
    /// Table 4: ideal sensors.
    Ideal,
    /// Table 5: real sensors (scenarios a and b).
    Real,
}

impl TableKind {
    /// Ideal sensors go to Table 4, quantized ones to Table 5.
    pub fn of(servo: &ServoParams) -> TableKind {
        match servo.sensor.kind {
            SensorKind::Ideal => TableKind::Ideal,
            SensorKind::RealA | SensorKind::RealB => TableKind::Real,
        }
    }

    /// The paper's table number.
    pub fn number(self) -> u32 {
        match self {
            TableKind::Ideal => 4,
            TableKind::Real => 5,
        }
    }

    /// The paper's scatter figure of the same runs.
    pub fn figure(self) -> u32 {
        match self {
            TableKind::Ideal => 7,
            TableKind::Real => 15,
        }
    }

    /// A short name for files and classes.
    pub fn slug(self) -> &'static str {
        match self {
            TableKind::Ideal => "ideal",
            TableKind::Real => "real",
        }
    }
}

/// A J a configuration's runs are compared against.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Reference {
    /// A short name for files, columns and classes (`pid_ts057`, …).
    pub key: String,
    /// What it is, for captions and row labels.
    pub label: String,
    /// Its J (+∞ when the scenario could not be set up).
    #[serde(serialize_with = "crate::json_float::finite_or_null")]
    pub j: f64,
    /// The PID's settling time, when it is a PID of ours.
    pub ts: Option<f64>,
}

/// The PID references of one servo: (a) our PID at the paper's t_s, (b)
/// the minimum of our PID sweep, with the penalty off too for quantized
/// sensors (our quantized PID chatters and is always penalized), and (c)
/// the paper's J_minPID.
#[derive(Clone, Debug)]
pub struct References {
    pub servo: ServoParams,
    pub list: Vec<Reference>,
}

impl References {
    /// Simulates the references of `servo` (a PID at t_s = 0.57 s and a
    /// sweep per penalty setting).
    pub fn compute(servo: &ServoParams) -> Result<References, SimError> {
        let mut list = Vec::new();
        let mut variants = vec![(servo.clone(), "")];
        if TableKind::of(servo) == TableKind::Real {
            let mut off = servo.clone();
            off.fitness.penalty_enabled = false;
            variants.push((off, "_nopenalty"));
        }
        for (servo, suffix) in &variants {
            // The training scenarios, as a run's J and summary.json's PID
            // (`crate::sim::pid::beside_run`) have them.
            let training = Scenario::training(servo)?;
            let note = if suffix.is_empty() {
                ""
            } else {
                ", penalty off"
            };
            let at = at_paper_ts_training(&training);
            list.push(Reference {
                key: format!("pid_ts057{suffix}"),
                label: format!("our PID at t_s = {} s{note}", at.ts),
                j: at.outcome.j,
                ts: Some(at.ts),
            });
            let min = default_sweep_best_training(&training, &|| {});
            list.push(Reference {
                key: format!("pid_sweep{suffix}"),
                label: format!("our PID sweep minimum (t_s = {} s){note}", min.ts),
                j: min.outcome.j,
                ts: Some(min.ts),
            });
        }
        list.push(Reference {
            key: "paper_j_min_pid".into(),
            label: format!("the paper's J_minPID = {PAPER_J:e}"),
            j: PAPER_J,
            ts: None,
        });
        Ok(References {
            servo: servo.clone(),
            list,
        })
    }
}

/// One figure on the page.
#[derive(Clone, Debug)]
pub struct PageFigure {
    /// The `id` of its `<figure>`.
    pub id: String,
    pub title: String,
    /// The `.svg` file to inline (the `.png` sits beside it).
    pub svg: PathBuf,
    /// The figure's data, when it has a CSV.
    pub data: Option<PathBuf>,
    pub caption: String,
}

/// The commits the runs were written at (`timing.commit` of each
/// `run.json`), each with its number of runs, and the runs that record none.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RunCommits {
    /// Commit and runs, in the order first met.
    pub commits: Vec<(String, usize)>,
    /// Runs written before commits were recorded, or by a binary built outside git.
    pub unrecorded: usize,
}

impl RunCommits {
    /// The commits of `records`.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a RunRecord>) -> RunCommits {
        let mut out = RunCommits::default();
        for r in records {
            match &r.timing.commit {
                None => out.unrecorded += 1,
                Some(c) => match out.commits.iter_mut().find(|(k, _)| k == c) {
                    Some((_, n)) => *n += 1,
                    None => out.commits.push((c.clone(), 1)),
                },
            }
        }
        out
    }

    /// In words: `abc123 (54 runs)`, every commit if they differ, and the runs that record none.
    pub fn describe(&self) -> String {
        let runs = |n: usize| {
            if n == 1 {
                "1 run".to_string()
            } else {
                format!("{n} runs")
            }
        };
        let mut parts: Vec<String> = self
            .commits
            .iter()
            .map(|(c, n)| format!("{c} ({})", runs(*n)))
            .collect();
        if self.unrecorded > 0 {
            parts.push(format!(
                "not recorded for {} (written before servogp recorded it, or built outside git)",
                runs(self.unrecorded)
            ));
        }
        if parts.is_empty() {
            "no finished run".to_string()
        } else {
            parts.join(", ")
        }
    }
}

/// Where and with what the report was made.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Provenance {
    /// The commit of the git checkout holding the experiment, if any.
    pub commit: Option<String>,
    /// The commits the runs were written at.
    pub run_commits: RunCommits,
    /// This machine's CPU, as `lscpu` names it.
    pub cpu: Option<String>,
    /// Threads available to this process.
    pub threads: Option<usize>,
    /// The tool versions that wrote the finished runs.
    pub tools: Vec<String>,
}

impl Provenance {
    /// Probes the machine and the checkout around `root`; what cannot be found stays `None`.
    pub fn probe(root: &Path, experiment: &Loaded) -> Provenance {
        let records = || {
            experiment
                .configs
                .iter()
                .flat_map(|c| c.finished.iter().map(|r| &r.record))
        };
        let tools = records().map(|r| r.tool.clone()).collect();
        Provenance::probe_with(root, tools, RunCommits::of(records()))
    }

    /// [`Provenance::probe`] with the runs' tool versions (sorted and
    /// deduplicated here) and commits given.
    pub fn probe_with(root: &Path, mut tools: Vec<String>, run_commits: RunCommits) -> Provenance {
        let commit = std::process::Command::new("git")
            .args(["rev-parse", "HEAD"])
            .current_dir(root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .and_then(|o| String::from_utf8(o.stdout).ok())
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty());
        let cpu = crate::runs::provenance::cpu();
        let threads = std::thread::available_parallelism().ok().map(usize::from);
        tools.sort();
        tools.dedup();
        Provenance {
            commit,
            run_commits,
            cpu,
            threads,
            tools,
        }
    }
}

/// An experiment as read for a report.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub root: PathBuf,
    pub definition: Definition,
    /// Every configuration of the definition, in order.
    pub configs: Vec<ConfigRuns>,
}

impl Loaded {
    /// Reads the experiment in `root` and every finished run's record.
    pub fn read(root: &Path) -> Result<Loaded, ExperimentError> {
        let experiment = Experiment::read(root)?;
        let definition = experiment.definition().clone();
        let mut configs: Vec<ConfigRuns> = definition
            .configs
            .iter()
            .map(|c| ConfigRuns {
                config: c.clone(),
                finished: Vec::new(),
                in_flight: 0,
                pending: 0,
            })
            .collect();
        for slot in experiment.slots() {
            let entry = &mut configs[slot.config_index];
            match dir_state(&slot.dir) {
                DirState::Finished => {
                    let record =
                        read_run(&slot.dir).map_err(|message| ExperimentError::Foreign {
                            path: slot.dir.clone(),
                            message,
                        })?;
                    entry.finished.push(FinishedRun {
                        rep: slot.rep,
                        dir: slot.dir.clone(),
                        record,
                    });
                }
                DirState::InFlight => entry.in_flight += 1,
                DirState::Empty => entry.pending += 1,
            }
        }
        Ok(Loaded {
            root: root.to_path_buf(),
            definition,
            configs,
        })
    }

    /// Runs finished and runs expected, over all configurations.
    pub fn counts(&self) -> (usize, usize) {
        let finished = self.configs.iter().map(|c| c.finished.len()).sum();
        (finished, self.definition.len())
    }

    /// The configurations of one table, in definition order.
    pub fn of_table(&self, kind: TableKind) -> Vec<&ConfigRuns> {
        self.configs
            .iter()
            .filter(|c| TableKind::of(&c.config.servo) == kind)
            .collect()
    }
}
