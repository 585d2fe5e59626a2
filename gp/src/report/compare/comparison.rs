//! A comparison of experiments ("variants") as data: which settings each
//! variant changes against the first (the baseline), every finished run
//! scored on common cases ([`super::score`]), and per configuration,
//! variant and metric the spread over the runs with the rank-sum p-value
//! against the baseline's runs of the same configuration, and that p
//! corrected for every test the comparison makes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::runs::config::RunConfig;
use crate::runs::experiment::ExperimentError;

use super::super::data::{Loaded, RunCommits};
use super::metric::Metric;
use super::score::{PidCases, ScoreError, ScoredRun, ToScore, score};
use super::stats::{Spread, benjamini_hochberg, clopper_pearson, holm, rank_sum_p};
use crate::report::paper::PaperTables;
use crate::sim::pid::PAPER_J;

/// Why a comparison could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("compare: {0}")]
    Input(String),
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    Score(#[from] ScoreError),
}

/// One experiment of the comparison.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Variant {
    /// Its name in tables, figures and files.
    pub name: String,
    pub dir: PathBuf,
    /// The settings in which its configurations differ from the
    /// baseline's of the same name, as `key = value` (empty for the baseline).
    pub changes: Vec<String>,
    /// Runs finished and runs its experiment defines.
    pub finished: usize,
    pub total: usize,
}

/// The spread of one metric over one cell's runs, and its p-value against the baseline.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub config: String,
    pub variant: usize,
    pub metric: Metric,
    pub spread: Option<Spread>,
    /// The two-sided rank-sum p against the baseline's runs (`None` for the
    /// baseline itself, or when either side has no value).
    pub p_vs_baseline: Option<f64>,
    /// `p_vs_baseline` adjusted by Holm over every p of the comparison.
    pub p_holm: Option<f64>,
    /// `p_vs_baseline` adjusted by Benjamini–Hochberg over every p of the comparison (its q-value).
    pub q_bh: Option<f64>,
}

/// How many of some runs beat the paper's J_minPID, with the exact 95 %
/// interval of that share.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Share {
    pub below: usize,
    pub runs: usize,
    pub low: f64,
    pub high: f64,
}

impl Share {
    /// `below` of `runs` (none when there are no runs).
    pub fn of(below: usize, runs: usize) -> Option<Share> {
        let (low, high) = clopper_pearson(below, runs)?;
        Some(Share {
            below,
            runs,
            low,
            high,
        })
    }

    pub fn fraction(&self) -> f64 {
        self.below as f64 / self.runs as f64
    }

    /// "k of n (share, 95 % low … high)", as tables print it.
    pub fn describe(&self) -> String {
        format!(
            "{} of {} ({:.0} %, 95 % CI {:.0} … {:.0} %)",
            self.below,
            self.runs,
            100.0 * self.fraction(),
            100.0 * self.low,
            100.0 * self.high
        )
    }

    /// The share the paper reports for `config`: its tables' "J < J_minPID"
    /// row, of 100 runs, where the text gives it.
    pub fn paper(config: &str) -> Option<Share> {
        let tables = PaperTables::load();
        let column = tables
            .table4
            .config(config)
            .or_else(|| tables.table5.config(config))?;
        Share::of(column.better_than_j_min_pid? as usize, 100)
    }
}

/// Every variant's scored runs with their summaries.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    pub variants: Vec<Variant>,
    /// Configuration names: the baseline's, then any others, in order.
    pub configs: Vec<String>,
    /// The factors of the configured slope on the slope grid.
    pub slope_factors: Vec<f64>,
    pub runs: Vec<ScoredRun>,
    /// The paper's PID on each distinct servo.
    pub pids: Vec<PidCases>,
    pub summaries: Vec<Summary>,
    /// What a reader must know: missing runs, seeds that differ.
    pub notes: Vec<String>,
    /// The tool versions that wrote the runs.
    pub tools: Vec<String>,
    /// The commits that wrote the runs.
    pub run_commits: RunCommits,
}

/// A variant name must serve as a file-name part, a CSV cell and an SVG class.
fn check_name(name: &str) -> Result<(), CompareError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    if ok {
        Ok(())
    } else {
        Err(CompareError::Input(format!(
            "variant name {name:?}: use letters, digits, '-', '_' and '.' only (give --names)"
        )))
    }
}

/// The name a directory gives its variant: its last component.
pub fn default_name(dir: &Path) -> String {
    dir.components()
        .next_back()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// `config` without its name, as `dotted.key → value`.
fn flatten(config: &RunConfig) -> BTreeMap<String, String> {
    fn walk(prefix: &str, value: &Value, out: &mut BTreeMap<String, String>) {
        match value {
            Value::Object(map) => {
                for (k, v) in map {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
            }
            other => {
                out.insert(prefix.to_string(), other.to_string());
            }
        }
    }
    let mut out = BTreeMap::new();
    let mut value = serde_json::to_value(config).expect("a configuration serializes");
    if let Value::Object(map) = &mut value {
        map.remove("name");
    }
    walk("", &value, &mut out);
    out
}

/// The settings of `config` that differ from `baseline`'s, as `key = value`.
fn changes(config: &RunConfig, baseline: &RunConfig) -> Vec<String> {
    let (ours, theirs) = (flatten(config), flatten(baseline));
    let mut keys: Vec<&String> = ours.keys().chain(theirs.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| ours.get(*k) != theirs.get(*k))
        .map(|k| match ours.get(k) {
            Some(v) => format!("{k} = {v}"),
            None => format!("{k} at its default"),
        })
        .collect()
}

impl Comparison {
    /// Reads the experiments of `inputs` (name, directory; the first is the
    /// baseline) and scores every finished run on the slope grid
    /// `slope_factors`; `step(what)` is told of each stage.
    pub fn build(
        inputs: &[(String, PathBuf)],
        slope_factors: Vec<f64>,
        step: &dyn Fn(&str),
    ) -> Result<Comparison, CompareError> {
        if inputs.is_empty() {
            return Err(CompareError::Input("no experiment directory given".into()));
        }
        for (k, (name, _)) in inputs.iter().enumerate() {
            check_name(name)?;
            if inputs[..k].iter().any(|(other, _)| other == name) {
                return Err(CompareError::Input(format!(
                    "two variants are named {name:?}; give --names"
                )));
            }
        }
        let mut loaded = Vec::with_capacity(inputs.len());
        for (name, dir) in inputs {
            step(&format!("reading {name} ({})", dir.display()));
            loaded.push(Loaded::read(dir)?);
        }
        let baseline = &loaded[0];

        let mut configs: Vec<String> = Vec::new();
        for e in &loaded {
            for c in &e.configs {
                if !configs.contains(&c.config.name) {
                    configs.push(c.config.name.clone());
                }
            }
        }

        let mut notes = Vec::new();
        let mut variants = Vec::new();
        for ((name, dir), e) in inputs.iter().zip(&loaded) {
            let mut list: Vec<String> = Vec::new();
            for c in &e.configs {
                let own = match baseline
                    .configs
                    .iter()
                    .find(|b| b.config.name == c.config.name)
                {
                    Some(b) => changes(&c.config, &b.config),
                    None => vec![format!("{} is not in the baseline", c.config.name)],
                };
                for line in own {
                    if !list.contains(&line) {
                        list.push(line);
                    }
                }
            }
            let (finished, total) = e.counts();
            if finished < total {
                notes.push(format!(
                    "{name}: {finished} of {total} runs have finished; the others are left out."
                ));
            }
            variants.push(Variant {
                name: name.clone(),
                dir: dir.clone(),
                changes: list,
                finished,
                total,
            });
        }
        for (v, e) in loaded.iter().enumerate().skip(1) {
            let mut other_seeds = 0;
            for c in &e.configs {
                let Some(b) = baseline
                    .configs
                    .iter()
                    .find(|b| b.config.name == c.config.name)
                else {
                    continue;
                };
                for r in &c.finished {
                    if let Some(br) = b.finished.iter().find(|br| br.rep == r.rep) {
                        other_seeds += usize::from(br.record.seed != r.record.seed);
                    }
                }
            }
            if other_seeds > 0 {
                notes.push(format!(
                    "{}: {other_seeds} runs have another seed than the baseline's run of the same configuration and repetition.",
                    variants[v].name
                ));
            }
        }

        let to_score: Vec<ToScore> = loaded
            .iter()
            .enumerate()
            .flat_map(|(v, e)| {
                e.configs.iter().flat_map(move |c| {
                    c.finished
                        .iter()
                        .map(move |run| ToScore { variant: v, run })
                })
            })
            .collect();
        if to_score.is_empty() {
            return Err(CompareError::Input(
                "none of the experiments has a finished run".into(),
            ));
        }
        step(&format!(
            "scoring {} champions on {} cases each",
            to_score.len(),
            3 + slope_factors.len()
        ));
        let (runs, pids) = score(&to_score, &slope_factors)?;

        let mut tools: Vec<String> = to_score.iter().map(|t| t.run.record.tool.clone()).collect();
        tools.sort();
        tools.dedup();
        let run_commits = RunCommits::of(to_score.iter().map(|t| &t.run.record));
        let mut comparison = Comparison {
            variants,
            configs,
            slope_factors,
            runs,
            pids,
            summaries: Vec::new(),
            notes,
            tools,
            run_commits,
        };
        comparison.summaries = comparison.summarize();
        Ok(comparison)
    }

    /// The runs of one cell, in repetition order.
    pub fn runs_of<'a>(
        &'a self,
        config: &'a str,
        variant: usize,
    ) -> impl Iterator<Item = &'a ScoredRun> + 'a {
        self.runs
            .iter()
            .filter(move |r| r.variant == variant && r.config == config)
    }

    /// The values of `metric` over one cell's runs.
    pub fn values(&self, config: &str, variant: usize, metric: Metric) -> Vec<f64> {
        self.runs_of(config, variant)
            .map(|r| metric.of(r, &self.slope_factors))
            .collect()
    }

    /// The summary of one cell and metric.
    pub fn summary(&self, config: &str, variant: usize, metric: Metric) -> Option<&Summary> {
        self.summaries
            .iter()
            .find(|s| s.config == config && s.variant == variant && s.metric == metric)
    }

    /// How many of one cell's champions have a J on the learning trajectory
    /// (the paper's fitness) below the paper's J_minPID.
    pub fn below_j_min_pid(&self, config: &str, variant: usize) -> Option<Share> {
        let values = self.values(config, variant, Metric::JLearning);
        Share::of(
            values.iter().filter(|&&j| j < PAPER_J).count(),
            values.len(),
        )
    }

    /// Per generation that every run of the cell reached: how many of them
    /// had by then found a J below J_minPID under the variant's own fitness
    /// (the time a search takes to get there).
    pub fn below_j_min_pid_by_generation(&self, config: &str, variant: usize) -> Vec<usize> {
        let runs: Vec<&ScoredRun> = self.runs_of(config, variant).collect();
        let reached = runs
            .iter()
            .map(|r| r.best_so_far_per_generation.len())
            .min()
            .unwrap_or(0);
        (0..reached)
            .map(|g| {
                runs.iter()
                    .filter(|r| r.best_so_far_per_generation[g] < PAPER_J)
                    .count()
            })
            .collect()
    }

    /// The PID on the servo of `config`'s runs (the first such servo).
    pub fn pid_of(&self, config: &str) -> Option<&PidCases> {
        self.pids
            .iter()
            .find(|p| p.configs.iter().any(|c| c == config))
    }

    fn summarize(&self) -> Vec<Summary> {
        let mut out = Vec::new();
        for config in &self.configs {
            for variant in 0..self.variants.len() {
                if self.runs_of(config, variant).next().is_none() {
                    continue;
                }
                for metric in Metric::ALL {
                    let values = self.values(config, variant, metric);
                    let p_vs_baseline = (variant > 0)
                        .then(|| rank_sum_p(&values, &self.values(config, 0, metric)))
                        .flatten();
                    out.push(Summary {
                        config: config.clone(),
                        variant,
                        metric,
                        spread: Spread::of(&values),
                        p_vs_baseline,
                        p_holm: None,
                        q_bh: None,
                    });
                }
            }
        }
        // The family is every test made: each metric of each variant and configuration.
        let tested: Vec<usize> = (0..out.len())
            .filter(|&i| out[i].p_vs_baseline.is_some())
            .collect();
        let p: Vec<f64> = tested
            .iter()
            .filter_map(|&i| out[i].p_vs_baseline)
            .collect();
        for ((&i, h), q) in tested.iter().zip(holm(&p)).zip(benjamini_hochberg(&p)) {
            out[i].p_holm = Some(h);
            out[i].q_bh = Some(q);
        }
        out
    }

    /// How many tests the comparison made, and how many fall below `alpha`
    /// raw, after Benjamini–Hochberg and after Holm.
    pub fn tests_below(&self, alpha: f64) -> [usize; 4] {
        let below = |v: Option<f64>| usize::from(v.is_some_and(|p| p < alpha));
        self.summaries.iter().fold([0; 4], |[n, p, q, h], s| {
            [
                n + usize::from(s.p_vs_baseline.is_some()),
                p + below(s.p_vs_baseline),
                q + below(s.q_bh),
                h + below(s.p_holm),
            ]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changes_name_each_setting_that_differs() {
        let base = RunConfig::default();
        let mut other = base.clone();
        other.gp.population = 50;
        other.servo.fitness.oscillation = crate::sim::params::Oscillation::DirectionChanges;
        other.name = "another name".into();
        assert_eq!(
            changes(&other, &base),
            vec![
                "gp.population = 50".to_string(),
                "servo.fitness.oscillation = \"direction-changes\"".to_string(),
            ]
        );
        assert_eq!(
            changes(&base, &other),
            vec![
                "gp.population = 1000".to_string(),
                "servo.fitness.oscillation at its default".to_string(),
            ]
        );
        assert!(changes(&base, &base).is_empty());
    }

    #[test]
    fn names_must_be_plain() {
        assert!(check_name("direction-changes_2.b").is_ok());
        for bad in ["", "a,b", "a b", "<x>", "ä"] {
            let e = check_name(bad).unwrap_err().to_string();
            assert!(e.contains("--names"), "{e}");
        }
        assert_eq!(
            default_name(Path::new("docs/study/beyond/slopes/")),
            "slopes"
        );
    }
}
