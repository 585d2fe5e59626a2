//! The committed study (`docs/study/`) reproduces: two of its runs, re-run
//! from the definition their `run.json` records, give the same `run.json`
//! apart from the machine-dependent `timing`.

use std::path::{Path, PathBuf};

use crate::common::{deterministic_part, servogp_ok};

/// Two committed runs, one per sensor kind, among the cheapest of the study.
const REPRODUCED: [&str; 2] = ["all-30/runs/NA02-r000", "all-30/runs/F01a-r000"];

fn study() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/study")
}

#[test]
fn committed_runs_reproduce_from_their_recorded_definition() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (i, run) in REPRODUCED.iter().enumerate() {
        let committed = study().join(run);
        let record = gp::runs::run::read_run(&committed)
            .unwrap_or_else(|e| panic!("{}: {e}", committed.display()));
        let config = d.join(format!("config-{i}.toml"));
        std::fs::write(&config, record.config.to_toml()).unwrap();
        let out = d.join(format!("run-{i}"));
        servogp_ok(
            &[
                "evolve",
                "--config-file",
                config.to_str().unwrap(),
                "--seed",
                &record.seed.to_string(),
                "--out",
                out.to_str().unwrap(),
                "--json",
            ],
            d,
        );
        assert_eq!(
            deterministic_part(&out),
            deterministic_part(&committed),
            "{run} reproduces"
        );
    }
}
