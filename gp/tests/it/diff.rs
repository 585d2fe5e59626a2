//! `servogp diff` end to end: the exit codes, behaviour before structure,
//! a short report for unrelated trees, the JSON object, the servo options.

use std::process::Output;

use crate::common::{eval_j, servogp, stdout_json};

/// The built-in tree corpus, one s-expression per line.
const CORPUS: &str = include_str!("../../bench/corpus.sexp");

/// Line `n` (1-based) of the corpus.
fn corpus_tree(n: usize) -> &'static str {
    CORPUS.lines().nth(n - 1).expect("the corpus has the line")
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).unwrap()
}

#[test]
fn equal_canonical_forms_exit_0_and_say_equal() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(
        &["diff", "(+ (* 600 (- R P)) R)", "(+ R (* 600 (- R P)))"],
        dir.path(),
    );
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("the canonical forms are equal"), "{text}");
    assert!(text.contains("u_A = u_B in every cycle"), "{text}");
    let rows: Vec<_> = text
        .lines()
        .filter(|l| l.starts_with("  A  ") || l.starts_with("  B  "))
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert_eq!(rows[0][3..], rows[1][3..], "{text}");
}

#[test]
fn two_unrelated_corpus_trees_take_a_screen_not_pages() {
    let dir = tempfile::tempdir().unwrap();
    // Two unrelated trees of 80 and 87 nodes once simplified, which the
    // old outline diff showed in 159 lines.
    let (a, b) = (corpus_tree(74), corpus_tree(138));
    std::fs::write(dir.path().join("a.sexp"), a).unwrap();
    std::fs::write(dir.path().join("b.sexp"), b).unwrap();
    let out = servogp(&["diff", "a.sexp", "b.sexp"], dir.path());
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.lines().count() < 40,
        "{} lines:\n{text}",
        text.lines().count()
    );
    // Behaviour first: both J, as `eval` has them, then the largest |Δu|.
    let behaviour = text.find("behaviour on NA02").expect("a behaviour section");
    assert!(behaviour < text.find("linear part").unwrap(), "{text}");
    for (side, expr) in [("A", a), ("B", b)] {
        let j = format!("  {side}  {:<13.6e}", eval_j(&["--expr", expr], dir.path()));
        assert!(text.contains(&j), "{j:?} not in\n{text}");
    }
    assert!(text.contains("largest |u_B - u_A| = "), "{text}");
    assert!(
        text.contains("nonlinear part: A 80 nodes, B 87 nodes"),
        "{text}"
    );
    assert!(text.contains("changed at "), "{text}");
    // Every line is short: sides are cut to one line each.
    assert!(text.lines().all(|l| l.chars().count() <= 120), "{text}");
    // Same scenario, same output.
    assert_eq!(
        stdout(&servogp(&["diff", "a.sexp", "b.sexp"], dir.path())),
        text
    );
}

#[test]
fn the_json_object_holds_behaviour_and_structure() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (
        "(+ (* 600 (- R P)) (S (* 40 V)))",
        "(+ (* 600 (- R P)) (S (* 41 V)))",
    );
    let out = servogp(&["diff", "--json", a, b], dir.path());
    assert_eq!(out.status.code(), Some(1));
    let v = stdout_json(&out.stdout);
    assert_eq!(v["equal"], false);
    assert_eq!(v["nonlinear_equal"], false);
    assert_eq!(v["nonlinear_nodes"], serde_json::json!([4, 4]));
    assert_eq!(v["linear"].as_array().unwrap().len(), 2, "{v}");
    assert!(v["a"].as_str().unwrap().contains("40") && v["b"].as_str().unwrap().contains("41"));
    let behaviour = &v["behaviour"];
    assert_eq!(
        behaviour["scenario"],
        serde_json::json!({"config": "NA02", "trajectory": "learning", "sensor": "ideal", "cycles": 10000})
    );
    assert_eq!(
        behaviour["a"]["j"].as_f64().unwrap(),
        eval_j(&["--expr", a], dir.path())
    );
    assert_eq!(
        behaviour["b"]["j"].as_f64().unwrap(),
        eval_j(&["--expr", b], dir.path())
    );
    let largest = &behaviour["largest_control_difference"];
    assert!(largest["difference"].as_f64().unwrap() > 0.0, "{largest}");
    let cycle = largest["cycle"].as_f64().unwrap();
    assert_eq!(largest["t"].as_f64().unwrap(), cycle * 1e-3, "{largest}");
    let s = &v["structure"];
    assert_eq!(s["changed"], serde_json::json!([1, 1]), "{s}");
    assert_eq!(s["moves"], serde_json::json!([]), "{s}");
    let change = &s["changes"][0];
    assert_eq!(change["at"], "1.1", "{s}");
    assert_eq!(
        (change["a"]["text"].as_str(), change["b"]["text"].as_str()),
        (Some("40"), Some("41")),
        "{s}"
    );
}

#[test]
fn exchanged_branches_are_moved_subtrees() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(
        &[
            "diff",
            "--json",
            "(I (- R P) (* 600 (S (* 40 V))) (U (S A)))",
            "(I (- R P) (U (S A)) (* 600 (S (* 40 V))))",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    let s = stdout_json(&out.stdout)["structure"].clone();
    assert_eq!(s["changes"], serde_json::json!([]), "{s}");
    let moves: Vec<_> = s["moves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["text"].as_str().unwrap(),
                m["from"].as_str().unwrap(),
                m["to"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        moves,
        [("(* 600 (S (* 40 V)))", "2", "3"), ("(U (S A))", "3", "2")],
        "{s}"
    );
}

#[test]
fn the_servo_options_choose_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = ("(* 600 (- R P))", "(- (* 600 (- R P)) (* 40 V))");
    let run = |extra: &[&str]| {
        let mut args = vec!["diff", "--json", a, b];
        args.extend_from_slice(extra);
        let out = servogp(&args, dir.path());
        assert_eq!(
            out.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout_json(&out.stdout)["behaviour"].clone()
    };
    let learning = run(&[]);
    let composite = run(&["--trajectory", "composite-a", "--sensor", "real-a"]);
    assert_eq!(composite["scenario"]["trajectory"], "composite-a");
    assert_eq!(composite["scenario"]["sensor"], "real-a");
    assert_eq!(composite["scenario"]["cycles"], 16000);
    assert_ne!(composite["a"]["j"], learning["a"]["j"]);
    let stiffer = run(&["--set", "servo.plant.static_friction=2.5"]);
    assert_eq!(
        stiffer["scenario"]["config"],
        "NA02 + servo.plant.static_friction=2.5"
    );
    assert_ne!(stiffer["b"]["j"], learning["b"]["j"]);
    // A bad option is an error, exit code 2.
    let out = servogp(&["diff", a, b, "--trajectory", "nowhere"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--trajectory"));
}
