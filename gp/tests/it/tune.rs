//! `servogp tune` end to end: J never rises, the written controller
//! reproduces the reported J under `servogp eval` bit for bit, the JSON
//! holds its keys, the thread count changes nothing, a run directory is
//! tuned on its own servo, damping completion gets a proportional law
//! past the zero-crossing edge, and bad input exits 2 naming the flag with
//! no file written.

use std::path::Path;

use serde_json::Value;

use crate::common::{servogp, servogp_ok, stdout_json};

/// A small P law whose gain tuning can improve.
const P_LAW: &str = "(* 30 (- R P))";

/// A J as JSON gives it: a number, or `null` for +∞.
fn j_of(v: &Value) -> f64 {
    if v.is_null() {
        f64::INFINITY
    } else {
        v.as_f64()
            .unwrap_or_else(|| panic!("J is not a number: {v}"))
    }
}

/// The names of the files in `dir`, sorted.
fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn tuning_lowers_j_and_eval_reproduces_it_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp_ok(
        &[
            "tune",
            "--expr",
            P_LAW,
            "--evaluations",
            "60",
            "--out",
            "tuned.sexp",
            "--json",
        ],
        dir.path(),
    );
    let v = stdout_json(&out.stdout);
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    for key in [
        "controller",
        "before",
        "after",
        "expr",
        "improved",
        "evaluations",
        "constants",
        "windows",
        "out",
    ] {
        assert!(keys.contains(&key), "the JSON has `{key}`: {v}");
    }
    for side in ["before", "after"] {
        for key in [
            "j",
            "mse",
            "zero_crossings",
            "direction_changes",
            "penalized",
            "valid",
            "expr",
        ] {
            assert!(!v[side][key].is_null(), "{side}.{key} in {v}");
        }
    }
    let (before, after) = (j_of(&v["before"]["j"]), j_of(&v["after"]["j"]));
    assert!(after <= before, "after J {after:e} > before J {before:e}");
    let evaluations = v["evaluations"].as_u64().unwrap();
    assert!((2..=60).contains(&evaluations), "{evaluations} evaluations");
    assert!(v["constants"].as_u64().unwrap() >= 1);
    assert_eq!(v["before"]["expr"], P_LAW);
    assert_eq!(v["improved"], after < before);
    assert!(
        v["improved"].as_bool().unwrap(),
        "a P gain of 30 can be tuned: {v}"
    );

    // The file holds the tuned controller and a newline, and `eval` gives
    // its J exactly; the original's J too.
    let expr = v["expr"].as_str().unwrap();
    assert_eq!(v["after"]["expr"], expr);
    let written = std::fs::read_to_string(dir.path().join("tuned.sexp")).unwrap();
    assert_eq!(written, format!("{expr}\n"));
    assert_eq!(files_in(dir.path()), ["tuned.sexp"], "no temporary left");
    let e = stdout_json(
        &servogp_ok(&["eval", "--expr-file", "tuned.sexp", "--json"], dir.path()).stdout,
    );
    assert_eq!(e["j"], v["after"]["j"]);
    assert_eq!(j_of(&e["j"]).to_bits(), after.to_bits());
    for key in ["mse", "zero_crossings", "direction_changes"] {
        assert_eq!(e[key], v["after"][key], "{key}");
    }
    let e = stdout_json(&servogp_ok(&["eval", "--expr", P_LAW, "--json"], dir.path()).stdout);
    assert_eq!(j_of(&e["j"]).to_bits(), before.to_bits());
}

/// The proportional law at the zero-crossing edge (Z = 21 on NA02, so
/// penalized): tuning its gain alone stays at the edge, while damping
/// completion adds the damping that lets the gain rise, two decades lower
/// and unpenalized (docs/model.md §13.1).
#[test]
fn damping_completion_gets_a_p_law_past_the_zero_crossing_edge() {
    let dir = tempfile::tempdir().unwrap();
    let tune = |extra: &[&str]| {
        let mut args = vec!["tune", "--expr", "(* 105 (- R P))", "--evaluations", "100"];
        args.extend_from_slice(extra);
        args.push("--json");
        stdout_json(&servogp_ok(&args, dir.path()).stdout)
    };
    let alone = tune(&[]);
    let completed = tune(&["--damping"]);
    assert_eq!(alone["starts"], 1, "{alone}");
    assert_eq!(completed["starts"], 2, "{completed}");
    let (j_alone, j_completed) = (j_of(&alone["after"]["j"]), j_of(&completed["after"]["j"]));
    assert!(
        (1e-4..1e-2).contains(&j_alone),
        "a P law tuned alone stays at the edge: {alone}"
    );
    assert!(
        j_completed < j_alone / 100.0,
        "completion: J {j_completed:e} against {j_alone:e}"
    );
    assert_eq!(completed["after"]["penalized"], false, "{completed}");
    let expr = completed["expr"].as_str().unwrap();
    assert!(
        expr.contains('V'),
        "the tuned law has a velocity term: {expr}"
    );
    let evaluations = completed["evaluations"].as_u64().unwrap();
    assert!(
        (101..=200).contains(&evaluations),
        "both starts count: {evaluations}"
    );
    let e = stdout_json(&servogp_ok(&["eval", "--expr", expr, "--json"], dir.path()).stdout);
    assert_eq!(j_of(&e["j"]).to_bits(), j_completed.to_bits());
}

#[test]
fn the_thread_count_changes_nothing_and_the_report_is_short() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "tune",
        "--expr",
        "(- (* 600 (- R P)) (* 40 V))",
        "--evaluations",
        "24",
        "--json",
    ];
    let outputs: Vec<Vec<u8>> = ["1", "2"]
        .iter()
        .map(|t| {
            let mut args = base.to_vec();
            args.extend(["--threads", t]);
            servogp_ok(&args, dir.path()).stdout
        })
        .collect();
    assert_eq!(
        String::from_utf8_lossy(&outputs[0]),
        String::from_utf8_lossy(&outputs[1])
    );
    let v = stdout_json(&outputs[0]);
    assert!(j_of(&v["after"]["j"]) <= j_of(&v["before"]["j"]));

    // Without --json: a few lines, J before and after, and no file.
    let out = servogp_ok(&base[..base.len() - 1], dir.path());
    let text = String::from_utf8(out.stdout).unwrap();
    for start in ["controller", "tuned", "before", "after", "tuned expr"] {
        assert!(
            text.lines().any(|l| l.starts_with(start)),
            "a `{start}` line in:\n{text}"
        );
    }
    assert!(text.lines().count() <= 8, "{text}");
    assert!(files_in(dir.path()).is_empty());
}

#[test]
fn a_run_directory_is_tuned_on_its_own_servo() {
    let dir = tempfile::tempdir().unwrap();
    let run = stdout_json(
        &servogp_ok(
            &[
                "evolve", "--pop", "20", "--gens", "2", "--seed", "4", "--out", "r", "--json",
            ],
            dir.path(),
        )
        .stdout,
    );
    let v = stdout_json(
        &servogp_ok(
            &["tune", "--run", "r", "--evaluations", "12", "--json"],
            dir.path(),
        )
        .stdout,
    );
    assert_eq!(v["before"]["j"], run["best_j"]);
    assert_eq!(v["before"]["expr"], run["best_expr"]);
    assert!(j_of(&v["after"]["j"]) <= j_of(&v["before"]["j"]));
}

#[test]
fn bad_input_exits_2_naming_the_flag_and_writes_no_file() {
    let cases: [(&[&str], &str); 8] = [
        (&["--out", "t.sexp"], "--expr"),
        (&["--expr", "(* 30 (- R", "--out", "t.sexp"], "--expr"),
        (
            &["--expr-file", "missing.sexp", "--out", "t.sexp"],
            "missing.sexp",
        ),
        (
            &["--expr", P_LAW, "--evaluations", "1", "--out", "t.sexp"],
            "--evaluations",
        ),
        (
            &["--expr", P_LAW, "--evaluations", "x", "--out", "t.sexp"],
            "--evaluations",
        ),
        (
            &["--expr", P_LAW, "--max-constants", "0", "--out", "t.sexp"],
            "--max-constants",
        ),
        (&["--expr", P_LAW, "--out", "no/such/dir/t.sexp"], "--out"),
        (&["--expr", P_LAW, "--out", "."], "--out"),
    ];
    for (args, flag) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut all = vec!["tune"];
        all.extend_from_slice(args);
        let out = servogp(&all, dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(flag),
            "{args:?}: `{flag}` named in {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(files_in(dir.path()).is_empty(), "{args:?}: no file written");
    }
}
