//! `servogp explain` end to end: the files it writes, its J against
//! `servogp eval`'s, the gains it recovers from laws whose gains are known
//! (a P law, a PD law, the PID in velocity form), and its refusals.

use std::path::Path;

use serde_json::Value;

use crate::common::{servogp, servogp_ok};

/// The P law of the tests: no saturation on the learning trajectory.
const P_LAW: &str = "(* 600 (- R P))";

/// `servogp explain ARGS --json --out out` in `dir`, parsed.
fn explain_json(args: &[&str], dir: &Path) -> Value {
    let mut all = vec!["explain", "--json", "--out", "out"];
    all.extend_from_slice(args);
    let out = servogp_ok(&all, dir);
    serde_json::from_slice(&out.stdout).expect("explain --json prints JSON")
}

fn number(v: &Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {v}"))
}

/// Asserts `actual` is within `relative` of `expected`.
fn assert_close(actual: f64, expected: f64, relative: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= relative * expected.abs(),
        "{what}: {actual} is not {expected} (relative tolerance {relative})"
    );
}

#[test]
fn explain_writes_every_file_and_the_svg_holds_its_series() {
    let dir = tempfile::tempdir().unwrap();
    let v = explain_json(&["--expr", P_LAW], dir.path());
    let out = dir.path().join("out");
    for name in [
        "explain.svg",
        "explain.png",
        "explain.csv",
        "explain-coefficients.csv",
    ] {
        assert!(out.join(name).is_file(), "{name} is written");
    }
    assert_eq!(
        v["files"]["svg"].as_str().map(Path::new),
        Some(Path::new("out/explain.svg"))
    );

    let svg = std::fs::read_to_string(out.join("explain.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("the SVG is XML");
    let has_class = |class: &str| {
        doc.descendants().any(|n| {
            n.attribute("class")
                .is_some_and(|c| c.split(' ').any(|c| c == class))
        })
    };
    for class in [
        "series-control",
        "series-fit",
        "series-fit-pid",
        "series-fit-windows",
        "series-residual",
    ] {
        assert!(has_class(class), "the SVG has {class}");
    }
    let png = std::fs::read(out.join("explain.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "a PNG");

    let csv = std::fs::read_to_string(out.join("explain.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t,u,fit_all,fit_windows,fit_pid,in_window")
    );
    assert_eq!(lines.count(), 10_000, "one row per control cycle");
    let coefficients = std::fs::read_to_string(out.join("explain-coefficients.csv")).unwrap();
    let rows: Vec<&str> = coefficients.lines().collect();
    assert_eq!(rows[0], "regressor,all,windows,pid_only");
    assert!(rows[1].starts_with("e,"));
    assert!(rows.iter().any(|r| r.starts_with("r_squared,")));
    assert!(rows.iter().any(|r| r.starts_with("V,") && r.ends_with(',')));
}

#[test]
fn explain_j_is_evals_j() {
    let dir = tempfile::tempdir().unwrap();
    // A small evolved champion (NA02a, generated/controllers.toml) on its quantized sensor.
    let champion = "(I (I (* (U (* R (S V))) (I (/ C P) 31 C)) (+ (- P (* (S C) (+ (- P (/ P V)) V))) V) (+ (- P (/ (S V) (I (* (U (* R V)) P) (S V) (+ (S V) (I C V V))))) P)) P 57)";
    for (expr, settings) in [(P_LAW, vec![]), (champion, vec!["--config", "NA02a"])] {
        let mut args = vec!["--expr", expr];
        args.extend(&settings);
        let x = explain_json(&args, dir.path());
        let mut eval_args = vec!["eval", "--json", "--expr", expr];
        eval_args.extend(&settings);
        let e: Value = serde_json::from_slice(&servogp_ok(&eval_args, dir.path()).stdout).unwrap();
        assert_eq!(x["j"], e["j"], "{expr}");
        assert_eq!(x["zero_crossings"], e["zero_crossings"], "{expr}");
        assert!(x["direction_changes"].is_u64(), "{x}");
        assert_eq!(x["direction_changes"], e["direction_changes"], "{expr}");
        assert_eq!(x["windows"], e["windows"]);
    }
}

#[test]
fn explain_recovers_a_p_law() {
    let dir = tempfile::tempdir().unwrap();
    let v = explain_json(&["--expr", P_LAW], dir.path());
    assert_eq!(v["saturated_cycles"], 0, "600·e stays in the control range");
    for fit in ["all", "pid_only"] {
        let f = &v["fits"][fit];
        assert_close(number(&f["gains"]["kp"], "k_p"), 600.0, 1e-9, fit);
        assert!(number(&f["r_squared"], "R²") > 1.0 - 1e-12, "{fit}: {f}");
        assert!(number(&f["gains"]["ki"], "k_i").abs() < 1e-6, "{fit}: {f}");
        assert!(number(&f["gains"]["kd"], "k_d").abs() < 1e-9, "{fit}: {f}");
    }
    let summary = v["summary"].as_str().unwrap();
    assert!(
        summary.starts_with("u is a PID law with k_p = 600.0"),
        "{summary}"
    );
}

#[test]
fn explain_recovers_a_pd_law() {
    let dir = tempfile::tempdir().unwrap();
    let e = "(- R P)";
    let pd = format!("(+ (* 600 {e}) (* 20 (/ (- {e} (U {e})) 0.001)))");
    let v = explain_json(&["--expr", &pd], dir.path());
    assert_eq!(v["saturated_cycles"], 0);
    for fit in ["all", "pid_only"] {
        let g = &v["fits"][fit]["gains"];
        assert_close(number(&g["kp"], "k_p"), 600.0, 1e-6, fit);
        assert_close(number(&g["kd"], "k_d"), 20.0, 1e-6, fit);
        assert!(number(&g["ki"], "k_i").abs() < 1e-3, "{fit}: {g}");
        assert!(number(&v["fits"][fit]["r_squared"], "R²") > 1.0 - 1e-9);
    }
}

#[test]
fn explain_recovers_the_pid_written_as_an_expression() {
    let dir = tempfile::tempdir().unwrap();
    // The PID at t_s = 0.57 s in velocity form (docs/model.md §7.1): equal to
    // the PID while unclamped (max |u| = 8.09 here). C = u*_{k-1} lies in
    // the span of e, I, D and e[k-2] on this trace, so the full fit finds
    // the same law.
    let e = "(- R P)";
    let pid = format!(
        "(+ C (+ (* 664.819944598338 (- {e} (U {e}))) (+ (* 2.3327015599941687 {e}) \
         (* 47368.42105263158 (+ (- {e} (* 2 (U {e}))) (U (U {e})))))))"
    );
    let v = explain_json(&["--expr", &pid], dir.path());
    assert_eq!(v["saturated_cycles"], 0);
    let f = &v["fits"]["pid_only"];
    assert!(number(&f["r_squared"], "R²") > 1.0 - 1e-9, "{f}");
    for gain in ["kp", "ki", "kd"] {
        let expected = number(&v["pid"][gain], gain);
        assert_close(number(&f["gains"][gain], gain), expected, 1e-5, gain);
    }
}

#[test]
fn explain_refuses_bad_input_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let refusals: [(&[&str], &str); 3] = [
        (&["--expr", "(+ R"], "--expr"),
        (&["--expr", P_LAW, "--pid-ts", "-1"], "--pid-ts"),
        // 1e200·1e200·R overflows once R > 0: the run stops at a non-finite control.
        (&["--expr", "(* 1e200 (* 1e200 R))"], "invalid"),
    ];
    for (args, word) in refusals {
        let mut all = vec!["explain", "--out", "out"];
        all.extend_from_slice(args);
        let out = servogp(&all, dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} is refused");
        assert!(stderr.contains(word), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
