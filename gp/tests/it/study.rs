//! The committed studies (`docs/study/`) reproduce: runs re-run from the
//! definition their `run.json` records give the same `run.json` apart from
//! the machine-dependent `timing` (two of the paper's study; of one run per
//! option beyond the paper and of each search option, the first
//! generations), and the comparisons of `docs/study/beyond/`,
//! `docs/study/search/` and `docs/study/deploy/` are the ones committed,
//! byte for byte.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{deterministic_part, servogp_ok};

/// Two committed runs, one per sensor kind, among the cheapest of the study.
const REPRODUCED: [&str; 2] = ["all-30/runs/NA02-r000", "all-30/runs/F01a-r000"];

fn study() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/study")
}

/// Re-runs the committed run `run` (a path under `docs/study/`) in a
/// folder of `dir` from the configuration and seed its `run.json` records,
/// for `generations` instead when given; returns the deterministic part of
/// the fresh run.json and of the committed one.
fn rerun(run: &str, generations: Option<usize>, dir: &Path) -> (Value, Value) {
    let committed = study().join(run);
    let record = gp::runs::run::read_run(&committed)
        .unwrap_or_else(|e| panic!("{}: {e}", committed.display()));
    let mut config = record.config.clone();
    if let Some(g) = generations {
        config.gp.generations = g;
    }
    let name = run.replace('/', "_");
    let config_file = dir.join(format!("{name}.toml"));
    std::fs::write(&config_file, config.to_toml()).unwrap();
    let out = dir.join(&name);
    servogp_ok(
        &[
            "evolve",
            "--config-file",
            config_file.to_str().unwrap(),
            "--seed",
            &record.seed.to_string(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
        dir,
    );
    (deterministic_part(&out), deterministic_part(&committed))
}

#[test]
fn committed_runs_reproduce_from_their_recorded_definition() {
    let dir = tempfile::tempdir().unwrap();
    for run in REPRODUCED {
        let (fresh, committed) = rerun(run, None, dir.path());
        assert_eq!(fresh, committed, "{run} reproduces");
    }
}

/// The cheapest committed run of each option of `docs/study/beyond/`.
const OPTION_RUNS: [&str; 4] = [
    "beyond/parsimony/runs/NA02-r001",
    "beyond/symmetry/runs/NA02b-r001",
    "beyond/direction-changes/runs/NA02b-r002",
    "beyond/slopes/runs/NA02b-r002",
];

/// One committed run of each search option of `docs/study/search/`
/// (docs/model.md §13), those that change the search.
const SEARCH_RUNS: [&str; 6] = [
    "search/deploy/runs/NA02b-r001",
    "search/elites/runs/NA02b-r001",
    "search/constant-mutation/runs/NA02b-r001",
    "search/islands/runs/NA02b-r001",
    "search/seed-pid/runs/NA02b-r001",
    "search/tuning/runs/NA02b-r001",
];

/// A run of the `deploy` profile at the paper's scale (`docs/study/deploy/`),
/// made at an earlier commit than most of the study's runs, so its first
/// generations show that later code makes the same runs.
const DEPLOY_RUNS: [&str; 1] = ["deploy/profile/runs/NA02-r002"];

/// Generations of each option run re-run: a fifth of the 100, since the
/// first generations do not depend on how many follow.
const OPTION_GENERATIONS: usize = 20;

#[test]
fn committed_option_runs_reproduce_their_first_generations() {
    let dir = tempfile::tempdir().unwrap();
    for run in OPTION_RUNS.iter().chain(&SEARCH_RUNS).chain(&DEPLOY_RUNS) {
        let (fresh, committed) = rerun(run, Some(OPTION_GENERATIONS), dir.path());
        assert_eq!(
            fresh["per_generation"].as_array().unwrap()[..],
            committed["per_generation"].as_array().unwrap()[..OPTION_GENERATIONS],
            "{run}: the first {OPTION_GENERATIONS} generations reproduce"
        );
    }
}

/// The variants of the comparison beyond the paper, the baseline first.
const BEYOND: [&str; 5] = [
    "default",
    "parsimony",
    "symmetry",
    "direction-changes",
    "slopes",
];

/// A fresh `servogp compare` of `variants` (run in `docs/study/STUDY`)
/// gives the committed `STUDY/compare` CSVs byte for byte.
fn assert_comparison_reproduces(study_dir: &str, variants: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let root = study().join(study_dir);
    let out = dir.path().join("compare");
    let mut args: Vec<&str> = vec!["compare"];
    args.extend(variants);
    args.extend(["--out", out.to_str().unwrap(), "--json"]);
    servogp_ok(&args, &root);
    for file in [
        "summary.csv",
        "runs.csv",
        "slopes.csv",
        "below-j-min-pid.csv",
    ] {
        let committed = root.join("compare").join(file);
        assert!(
            std::fs::read(&committed).unwrap() == std::fs::read(out.join(file)).unwrap(),
            "{} differs from a fresh `servogp compare` of the committed runs",
            committed.display()
        );
    }
}

#[test]
fn committed_comparison_reproduces_from_the_committed_runs() {
    assert_comparison_reproduces("beyond", &BEYOND);
}

/// The variants of the search pilot (`docs/study/search/`), the baseline
/// (the paper's settings, shared with the study beyond the paper) first.
const SEARCH: [&str; 8] = [
    "../beyond/default",
    "elites",
    "constant-mutation",
    "islands",
    "seed-pid",
    "tuning",
    "hall-of-fame",
    "deploy",
];

#[test]
fn committed_search_comparison_reproduces_from_the_committed_runs() {
    assert_comparison_reproduces("search", &SEARCH);
}

/// The study at the paper's scale (`docs/study/deploy/`): the paper's
/// settings, then the `deploy` profile.
#[test]
fn committed_deploy_comparison_reproduces_from_the_committed_runs() {
    assert_comparison_reproduces("deploy", &["paper", "profile"]);
}
