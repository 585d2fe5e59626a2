//! `servogp deployable` end to end on committed runs: every champion and
//! Pareto member gets a row, the pick is the lowest J among the rows that
//! pass every check, a row passes exactly when each of its checks does,
//! and bad input exits 2 naming the directory, without a panic.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{servogp, servogp_ok};

/// A committed run with a hall of fame (the search pilot's deploy variant).
fn committed_run() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/study/search/deploy/runs/NA02-r000")
}

#[test]
fn every_controller_gets_a_row_and_the_pick_is_the_best_that_passes() {
    let dir = tempfile::tempdir().unwrap();
    let run = committed_run();
    let out = servogp_ok(&["deployable", run.to_str().unwrap(), "--json"], dir.path());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["controllers"].as_array().unwrap();
    let front: Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("pareto.json")).unwrap()).unwrap();
    let members = front["members"].as_array().map_or(0, Vec::len);
    assert!(members >= 2, "the committed front has members: {front}");
    assert!(
        rows.len() == members || rows.len() == members + 1,
        "the champion and each member once: {} rows, {members} members",
        rows.len()
    );
    assert_eq!(rows[0]["which"], "best");
    for row in rows {
        let passes = row["smooth"] == true
            && row["penalized_slopes"].as_array().unwrap().is_empty()
            && row["penalized_composites"].as_array().unwrap().is_empty()
            && row["fragile"].as_array().unwrap().is_empty();
        assert_eq!(row["deployable"], passes, "{row}");
        if row["smooth"] == true {
            assert!(row["zero_crossings"].as_u64().unwrap() <= 20, "{row}");
            assert!(row["direction_changes"].as_u64().unwrap() <= 20, "{row}");
        }
    }
    let j = |r: &Value| r["j"].as_f64().unwrap_or(f64::INFINITY);
    let best_passing = rows
        .iter()
        .filter(|r| r["deployable"] == true)
        .map(j)
        .fold(f64::INFINITY, f64::min);
    match v["deployable"].as_u64() {
        Some(i) => {
            let pick = &rows[i as usize];
            assert_eq!(pick["deployable"], true);
            assert_eq!(j(pick), best_passing);
        }
        None => assert!(best_passing.is_infinite(), "a passing row was not picked"),
    }
    // The table names the pick, or says none passes.
    let out = servogp_ok(&["deployable", run.to_str().unwrap()], dir.path());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("deployable     "), "{text}");
}

#[test]
fn bad_run_directories_exit_2_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::write(broken.join("run.json"), "{\"tool\": ").unwrap();
    for (arg, named) in [("missing", "missing"), ("broken", "broken")] {
        let out = servogp(&["deployable", arg], dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{arg}: {stderr}");
        assert!(stderr.contains(named), "{arg}: {stderr}");
        assert!(!stderr.contains("panicked"), "{arg}: {stderr}");
    }
}
