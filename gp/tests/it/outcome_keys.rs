//! Every command that reports a closed-loop outcome prints it with the same
//! keys: those of `Outcome`'s own serialization, the one the library writes
//! into run.json and the CLI into `--json` reports.

use std::path::Path;

use serde_json::Value;

use gp::sim::Outcome;

use crate::common::servogp_json;

const EXPR: &str = "(- (* 600 (- R P)) (* 40 V))";

/// The keys of an outcome as the library serializes it.
fn outcome_keys() -> Vec<String> {
    let v = serde_json::to_value(Outcome::invalid(3, 4)).unwrap();
    let keys: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    assert!(
        keys.len() >= 6,
        "an outcome has j, mse, Z, D, penalized, valid: {keys:?}"
    );
    keys
}

/// Asserts that `v` (at `what`) holds every key of an outcome, each a value
/// of the kind the outcome gives it.
fn assert_outcome(v: &Value, what: &str) {
    for key in outcome_keys() {
        let value = v
            .get(&key)
            .unwrap_or_else(|| panic!("{what}: no `{key}` in {v}"));
        assert!(
            value.is_number() || value.is_boolean() || value.is_null(),
            "{what}: `{key}` is {value}"
        );
    }
}

fn json(args: &[&str], dir: &Path) -> Value {
    servogp_json(args, dir)
}

#[test]
fn every_command_reports_an_outcome_with_the_same_keys() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();

    assert_outcome(&json(&["eval", "--expr", EXPR, "--json"], d), "eval");
    let extra = "servo.extra_trajectories=[{kind=\"learning\",slope=0.5}]";
    let two = json(&["eval", "--expr", EXPR, "--set", extra, "--json"], d);
    assert_outcome(&two, "eval on two trajectories");
    for (i, t) in two["trajectories"].as_array().unwrap().iter().enumerate() {
        assert_outcome(t, &format!("eval's trajectory {i}"));
    }

    assert_outcome(&json(&["pid", "--ts", "0.57", "--json"], d), "pid");
    let sweep = json(
        &["pid", "--sweep", "--from", "0.5", "--to", "0.6", "--json"],
        d,
    );
    assert_outcome(&sweep["best"], "pid --sweep's best");
    for (i, p) in sweep["points"].as_array().unwrap().iter().enumerate() {
        assert_outcome(p, &format!("pid --sweep's point {i}"));
    }

    let explain = json(&["explain", "--expr", EXPR, "--out", "x", "--json"], d);
    assert_outcome(&explain, "explain");

    let track = json(&["track", "--expr", EXPR, "--out", "t", "--json"], d);
    for (i, r) in track["runs"].as_array().unwrap().iter().enumerate() {
        assert_outcome(r, &format!("track's run {i}"));
    }

    let tune = json(
        &[
            "tune",
            "--expr",
            "(* 105 (- R P))",
            "--evaluations",
            "5",
            "--json",
        ],
        d,
    );
    assert_outcome(&tune["before"], "tune's before");
    assert_outcome(&tune["after"], "tune's after");
}
