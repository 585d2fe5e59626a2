//! End-to-end tests of the `servogp` binary: real subprocesses, real files.

use crate::common::{deterministic_part, json_of, servogp, servogp_ok};

use std::path::Path;

use serde_json::Value;

/// A run directory's run.json.
fn run_json(run_dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(run_dir.join("run.json")).unwrap()).unwrap()
}

/// Two run directories below `dir` hold the same run (timing aside).
fn assert_same_run(dir: &Path, a: &str, b: &str) {
    assert_eq!(
        deterministic_part(&dir.join(a)),
        deterministic_part(&dir.join(b)),
        "{a} vs {b}"
    );
}

#[test]
fn short_evolve_writes_a_complete_run_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(
        &[
            "evolve", "--pop", "30", "--gens", "3", "--seed", "5", "--out", "r", "--json",
        ],
        dir.path(),
    );
    let v = json_of(&out);
    assert!(v["best_j"].as_f64().unwrap() >= 0.0);
    assert_eq!(v["generations"], 3);
    assert!(v["evaluations"].as_u64().unwrap() >= 30);
    let expr = v["best_expr"].as_str().unwrap();
    codegen::parse(expr).expect("best_expr is a valid s-expression");

    let run = dir.path().join("r");
    let sexp = std::fs::read_to_string(run.join("best.sexp")).unwrap();
    assert_eq!(sexp.trim(), expr);
    let record = deterministic_part(&run);
    assert_eq!(record["seed"], 5);
    assert_eq!(record["config"]["name"], "NA02");
    assert_eq!(record["per_generation"].as_array().unwrap().len(), 3);
    assert_eq!(record["best"]["expr"], expr);

    // The champion's J recomputed by `eval` agrees with the run's record.
    let e = json_of(&servogp(&["eval", "--expr", expr, "--json"], dir.path()));
    assert_eq!(e["j"], v["best_j"]);

    // A finished run is not overwritten by accident.
    let again = servogp(
        &[
            "evolve", "--pop", "30", "--gens", "3", "--seed", "5", "--out", "r",
        ],
        dir.path(),
    );
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
}

#[test]
fn same_seed_same_run_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    for t in ["1", "2"] {
        let out = servogp(
            &[
                "evolve",
                "--config",
                "F02",
                "--pop",
                "40",
                "--gens",
                "4",
                "--seed",
                "11",
                "--threads",
                t,
                "--out",
                t,
                "--json",
            ],
            dir.path(),
        );
        json_of(&out);
    }
    assert_same_run(dir.path(), "1", "2");
    let other = servogp(
        &[
            "evolve", "--config", "F02", "--pop", "40", "--gens", "4", "--seed", "12", "--out",
            "3", "--json",
        ],
        dir.path(),
    );
    json_of(&other);
    assert_ne!(
        deterministic_part(&dir.path().join("1")),
        deterministic_part(&dir.path().join("3"))
    );
}

#[test]
fn both_engines_give_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    for engine in ["interp", "jit"] {
        let args = [
            "evolve", "--pop", "40", "--gens", "4", "--seed", "3", "--engine", engine,
        ];
        let out = servogp(
            &[&args[..], &["--out", engine, "--json"]].concat(),
            dir.path(),
        );
        assert!(json_of(&out)["best_j"].as_f64().unwrap() >= 0.0);
        let timing = &run_json(&dir.path().join(engine))["timing"];
        assert_eq!(timing["engine"], engine);
        // Only the fast engine has a cache; GP populations always hold some duplicates.
        let saved = timing["cache"]["cache_hits"].as_u64().unwrap()
            + timing["cache"]["duplicates"].as_u64().unwrap();
        assert_eq!(saved > 0, engine == "jit", "{timing}");
    }
    assert_same_run(dir.path(), "interp", "jit");
}

#[test]
fn eval_gives_the_same_json_and_trace_on_both_engines() {
    let dir = tempfile::tempdir().unwrap();
    for expr in [
        "(- (* 600 (- R P)) (* 40 V))",
        "(+ (* 27 (- R P)) (U (S (* V 9))))",
        "(I (- R P) (/ 50 (U (- R P))) (- 0 (* 30 V)))",
        // Non-finite control from the second cycle on: J = +inf on both.
        "(/ 1 (U (* 0 R)))",
    ] {
        let mut results = Vec::new();
        for engine in ["interp", "jit"] {
            let trace = format!("{engine}.csv");
            let plain = json_of(&servogp(
                &["eval", "--expr", expr, "--engine", engine, "--json"],
                dir.path(),
            ));
            let traced = json_of(&servogp(
                &[
                    "eval", "--expr", expr, "--engine", engine, "--trace", &trace, "--json",
                ],
                dir.path(),
            ));
            assert_eq!(
                plain, traced,
                "{expr} on {engine}: with and without --trace"
            );
            let csv = std::fs::read_to_string(dir.path().join(&trace)).unwrap();
            results.push((plain, csv));
        }
        assert_eq!(results[0], results[1], "{expr}: interp vs jit");
    }
}

#[test]
fn bench_checks_every_path_against_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let v = json_of(&servogp(&["bench", "--limit", "6", "--json"], dir.path()));
    assert_eq!(v["trees"], 6);
    assert_eq!(v["all_paths_agree"], true);
    assert_eq!(v["mismatched_trees"].as_array().unwrap().len(), 0);
    for key in [
        "reference_evals_per_s",
        "jit_evals_per_s",
        "fastest_evals_per_s",
        "fastest_parallel_evals_per_s",
    ] {
        assert!(v[key].as_f64().unwrap() > 0.0, "{key} in {v}");
    }
    assert!(v["threads"].as_u64().unwrap() >= 1);
    assert_eq!(v["paths"].as_array().unwrap().len(), 4);
}

#[test]
fn pid_reports_json() {
    let dir = tempfile::tempdir().unwrap();
    let v = json_of(&servogp(&["pid", "--ts", "2.0", "--json"], dir.path()));
    for key in ["ts", "j", "zero_crossings", "penalized"] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["ts"], 2.0);
    assert!(v["j"].as_f64().unwrap() > 0.0);

    let s = json_of(&servogp(
        &["pid", "--sweep", "--from", "0.5", "--to", "0.6", "--json"],
        dir.path(),
    ));
    let points = s["points"].as_array().unwrap();
    assert_eq!(points.len(), 11);
    let min = points
        .iter()
        .map(|p| p["j"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(s["best"]["j"].as_f64().unwrap(), min);
}

#[test]
fn eval_writes_a_trace_and_takes_sensors_and_trajectories() {
    let dir = tempfile::tempdir().unwrap();
    let expr = "(- (* 600 (- R P)) (* 40 V))";
    let v = json_of(&servogp(
        &["eval", "--expr", expr, "--trace", "t.csv", "--json"],
        dir.path(),
    ));
    assert!(v["j"].as_f64().unwrap() > 0.0);
    let trace = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
    let mut lines = trace.lines();
    assert!(lines.next().unwrap().starts_with("t,reference,position"));
    assert_eq!(lines.count(), 10_001, "K + 1 rows: the last holds p_K");

    let ideal = json_of(&servogp(&["eval", "--expr", expr, "--json"], dir.path()));
    let real = json_of(&servogp(
        &["eval", "--expr", expr, "--sensor", "real-a", "--json"],
        dir.path(),
    ));
    assert_ne!(ideal["j"], real["j"]);

    std::fs::write(dir.path().join("ramp.csv"), "t,p\n0,0\n2,0.2\n").unwrap();
    let csv = json_of(&servogp(
        &["eval", "--expr", expr, "--trajectory", "ramp.csv", "--json"],
        dir.path(),
    ));
    assert!(csv["j"].as_f64().unwrap() > 0.0);
    for t in ["composite-a", "composite-b"] {
        json_of(&servogp(
            &["eval", "--expr", expr, "--trajectory", t, "--json"],
            dir.path(),
        ));
    }
}

#[test]
fn bad_input_fails_cleanly_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.sexp"), "(+ R P)\n(+ R\n").unwrap();
    for (args, needle) in [
        (vec!["eval", "--expr", "(+ R X)"], "unknown symbol `X`"),
        (vec!["eval", "--expr", "(- R)"], "column 1"),
        (
            vec!["eval", "--expr", "R", "--trajectory", "nowhere"],
            "unknown trajectory",
        ),
        (
            vec!["eval", "--expr", "R", "--trajectory", "missing.csv"],
            "missing.csv",
        ),
        (vec!["evolve", "--config", "XX01"], "unknown configuration"),
        (vec!["evolve", "--pop", "1"], "population"),
        (vec!["evolve", "--set", "gp.bogus=1"], "bogus"),
        (vec!["pid", "--ts=-1"], "--ts"),
        (vec!["pid", "--sweep", "--step=0"], "--step"),
        (vec!["bench", "--limit", "0"], "--limit"),
        (vec!["bench", "--corpus", "bad.sexp"], "bad.sexp: line 2"),
        (vec!["bench", "--corpus", "nowhere.sexp"], "nowhere.sexp"),
        (
            vec![
                "eval",
                "--expr",
                "R",
                "--set",
                "servo.fitness.oscillation=reversals",
            ],
            "servo.fitness.oscillation",
        ),
        (
            vec![
                "evolve",
                "--set",
                "servo.fitness.oscillation=zero_crossings",
            ],
            "expected `zero-crossings` or `direction-changes`",
        ),
        (
            vec![
                "eval",
                "--expr",
                "R",
                "--set",
                "servo.fitness.direction_change_limit=-1",
            ],
            "servo.fitness.direction_change_limit",
        ),
    ] {
        let out = servogp(&args, dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn no_subcommand_prints_the_help_and_starts_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(&[], dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("Usage: servogp <COMMAND>"), "{err}");
    assert!(err.contains("evolve"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn config_shows_every_setting_in_one_spelling_and_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let list = String::from_utf8(servogp(&["config"], dir.path()).stdout).unwrap();
    assert!(
        list.contains("NA02a   terminals R C P V    mutation 0.2  sensor real-a"),
        "{list}"
    );
    let listed = json_of(&servogp(&["config", "--json"], dir.path()));
    assert_eq!(listed["configs"].as_array().unwrap().len(), 27);
    assert_eq!(listed["configs"][15]["sensor"], "real-a", "{listed}");

    let shown =
        String::from_utf8(servogp(&["config", "--show", "NA02b"], dir.path()).stdout).unwrap();
    for key in [
        "kind = \"real-b\"",
        "# windows = ",
        "# csv = ",
        "slope = 0.1",
        "parsimony = \"none\"",
        "parsimony_size_tournament = 1.4",
        "oscillation = \"zero-crossings\"",
        "direction_change_band = 0.1",
        "# [[servo.extra_trajectories]]",
    ] {
        assert!(shown.contains(key), "{key}: {shown}");
    }
    let as_json = json_of(&servogp(
        &["config", "--show", "NA02b", "--json"],
        dir.path(),
    ));
    assert_eq!(as_json["servo"]["sensor"]["kind"], "real-b");
    // What --show prints is a config file, comments and all.
    std::fs::write(dir.path().join("na02b.toml"), &shown).unwrap();
    let from_file = json_of(&servogp(
        &[
            "eval",
            "--expr",
            "(* 50 (- R P))",
            "--config-file",
            "na02b.toml",
            "--json",
        ],
        dir.path(),
    ));
    let named = json_of(&servogp(
        &[
            "eval",
            "--expr",
            "(* 50 (- R P))",
            "--config",
            "NA02b",
            "--json",
        ],
        dir.path(),
    ));
    assert_eq!(from_file, named);
    // A file whose name contradicts --config is refused, naming both.
    let out = servogp(
        &["evolve", "--config", "F01", "--config-file", "na02b.toml"],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("name = \"NA02b\"") && err.contains("F01"),
        "{err}"
    );
}

#[test]
fn an_os_error_is_reported_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(
        &["eval", "--expr", "R", "--config-file", "nothere.toml"],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("nothere.toml"), "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn fitness_windows_combine_with_any_trajectory_and_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ramp.csv"), "t,p\n0,0\n5,0.5\n10,0\n").unwrap();
    let expr = "(- (* 600 (- R P)) (* 40 V))";
    let eval = |extra: &[&str]| {
        let args = [&["eval", "--expr", expr, "--json"][..], extra].concat();
        json_of(&servogp(&args, dir.path()))
    };
    let windows = "servo.trajectory.windows=[[2.0,5.0],[7.0,10.0]]";
    let whole = eval(&["--trajectory", "ramp.csv"]);
    assert_eq!(whole["windows"], serde_json::json!([[0.0, 10.0]]));
    let windowed = eval(&["--trajectory", "ramp.csv", "--set", windows]);
    assert_eq!(
        windowed["windows"],
        serde_json::json!([[2.0, 5.0], [7.0, 10.0]])
    );
    assert_ne!(whole["j"], windowed["j"]);
    // The CSV is the learning trajectory's shape (up to interpolation's rounding),
    // so with the learning windows it gives the learning J.
    let (csv_j, learning_j) = (
        windowed["j"].as_f64().unwrap(),
        eval(&[])["j"].as_f64().unwrap(),
    );
    assert!(
        (csv_j / learning_j - 1.0).abs() < 1e-9,
        "{csv_j} vs {learning_j}"
    );
    // Flag and setting combine in either order; a window past the end is refused.
    let out = servogp(
        &[
            "eval",
            "--expr",
            expr,
            "--trajectory",
            "composite-a",
            "--set",
            "servo.trajectory.windows=[[2.0,17.0]]",
        ],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("(0, 16] s"), "{err}");
    let text = String::from_utf8(
        servogp(
            &["eval", "--expr", expr, "--trajectory", "composite-b"],
            dir.path(),
        )
        .stdout,
    )
    .unwrap();
    assert!(
        text.contains("J covers       (0, 10] s of the composite-b trajectory"),
        "{text}"
    );
}

#[test]
fn pointless_settings_are_warned_about_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(
        &["pid", "--set", "servo.plant.static_friction=30"],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: servo.plant.static_friction = 30")
            && err.contains("never break away"),
        "{err}"
    );
    let out = servogp(&["pid"], dir.path());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn direction_changes_option_from_set_and_file_is_applied_and_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let chatter = "(I (- R (+ P (U V))) 10 0)";
    let eval = |extra: &[&str]| {
        let mut args = vec!["eval", "--expr", chatter, "--json"];
        args.extend_from_slice(extra);
        json_of(&servogp(&args, d))
    };
    let default = eval(&[]);
    assert_eq!(default["zero_crossings"], 0);
    assert_eq!(default["penalized"], false);
    let dc = default["direction_changes"].as_u64().unwrap();
    assert!(dc > 20, "{default}");
    let set = eval(&["--set", "servo.fitness.oscillation=direction-changes"]);
    assert_eq!(set["penalized"], true);
    assert_eq!(set["direction_changes"], default["direction_changes"]);
    assert_eq!(set["mse"], default["mse"]);
    // The same from a file, with a limit that tolerates this D.
    std::fs::write(
        d.join("dc.toml"),
        format!(
            "[servo.fitness]\noscillation = \"direction-changes\"\ndirection_change_limit = {dc}\n"
        ),
    )
    .unwrap();
    assert_eq!(eval(&["--config-file", "dc.toml"])["penalized"], false);
    // The text report shows both counts.
    let text = String::from_utf8(servogp(&["eval", "--expr", chatter], d).stdout).unwrap();
    assert!(text.contains("zero crossings 0\ndir. changes   "), "{text}");

    // A run records the option in its configuration and D beside Z; its
    // recorded definition reproduces it.
    let evolve = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "evolve", "--pop", "20", "--gens", "2", "--seed", "4", "--out", out, "--json",
        ];
        args.extend_from_slice(extra);
        servogp_ok(&args, d);
        run_json(&d.join(out))
    };
    let run = evolve(
        "dc",
        &["--set", "servo.fitness.oscillation=direction-changes"],
    );
    assert_eq!(
        run["config"]["servo"]["fitness"]["oscillation"],
        "direction-changes"
    );
    assert!(
        run["config"]["servo"]["fitness"]
            .get("direction_change_limit")
            .is_none()
    );
    let best = &run["best"];
    let e = json_of(&servogp(
        &[
            "eval",
            "--expr",
            best["expr"].as_str().unwrap(),
            "--set",
            "servo.fitness.oscillation=direction-changes",
            "--json",
        ],
        d,
    ));
    assert_eq!(best["direction_changes"], e["direction_changes"], "{best}");
    let record = gp::runs::run::read_run(&d.join("dc")).unwrap();
    std::fs::write(d.join("recorded.toml"), record.config.to_toml()).unwrap();
    evolve("again", &["--config-file", "recorded.toml"]);
    assert_same_run(d, "dc", "again");
    // Without the option the record has neither key.
    let plain = evolve("plain", &[]);
    assert!(
        plain["config"]["servo"]["fitness"]
            .get("oscillation")
            .is_none()
    );
    assert!(plain["best"].get("direction_changes").is_none());
}

#[test]
fn pid_writes_the_same_trace_as_eval() {
    let dir = tempfile::tempdir().unwrap();
    let pid = json_of(&servogp(
        &["pid", "--trace", "pid.csv", "--json"],
        dir.path(),
    ));
    servogp_ok(
        &["eval", "--expr", "(* 600 (- R P))", "--trace", "eval.csv"],
        dir.path(),
    );
    let pid_csv = std::fs::read_to_string(dir.path().join("pid.csv")).unwrap();
    let eval_csv = std::fs::read_to_string(dir.path().join("eval.csv")).unwrap();
    assert_eq!(pid_csv.lines().next(), eval_csv.lines().next());
    assert_eq!(pid_csv.lines().count(), eval_csv.lines().count());
    assert_eq!(
        pid_csv.lines().count(),
        10_002,
        "a header and cycles 0 … 10 000"
    );
    assert_eq!(pid["windows"], serde_json::json!([[2.0, 5.0], [7.0, 10.0]]));
}

#[test]
fn evolve_sets_the_champion_beside_the_pid() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(
        &[
            "evolve", "--pop", "20", "--gens", "2", "--out", "r", "--json",
        ],
        dir.path(),
    );
    let v = json_of(&out);
    let pid = &v["pid"];
    let at_057 = pid["at_paper_ts"]["outcome"]["j"].as_f64().unwrap();
    assert!(at_057 > 0.0 && at_057 < 1e-12, "{pid}");
    assert_eq!(pid["at_paper_ts"]["ts"], 0.57);
    assert_eq!(pid["paper"]["j"], 9.5e-6);
    let text = String::from_utf8(
        servogp(
            &["evolve", "--pop", "20", "--gens", "2", "--out", "t"],
            dir.path(),
        )
        .stdout,
    )
    .unwrap();
    assert!(text.contains("PID            3.44"), "{text}");
    assert!(text.contains("paper's PID    9.5e-6"), "{text}");
    assert!(
        text.contains("(found in generation 1 of 0 … 1)")
            || text.contains("(found in generation 0 of 0 … 1)"),
        "{text}"
    );
}

#[test]
fn parsimony_is_a_setting_recorded_only_when_used() {
    let dir = tempfile::tempdir().unwrap();
    let evolve = |out: &str, extra: &[&str]| {
        let args = [
            &[
                "evolve",
                "--pop",
                "200",
                "--gens",
                "12",
                "--seed",
                "3",
                "--threads",
                "1",
            ][..],
            &["--out", out],
            extra,
        ]
        .concat();
        servogp_ok(&args, dir.path());
        run_json(&dir.path().join(out))
    };
    let plain = evolve("plain", &[]);
    assert!(
        plain["config"]["gp"].get("parsimony").is_none(),
        "{}",
        plain["config"]["gp"]
    );
    let double = evolve("double", &["--set", "gp.parsimony=double-tournament"]);
    assert_eq!(double["config"]["gp"]["parsimony"], "double-tournament");
    let lexicographic = evolve("lexicographic", &["--set", "gp.parsimony=lexicographic"]);
    assert_eq!(lexicographic["config"]["gp"]["parsimony"], "lexicographic");
    let last_mean_size = |run: &Value| {
        run["per_generation"].as_array().unwrap().last().unwrap()["mean_size"]
            .as_f64()
            .unwrap()
    };
    assert!(
        last_mean_size(&double) < last_mean_size(&plain),
        "{} vs {}",
        last_mean_size(&double),
        last_mean_size(&plain)
    );
    // The champion is an ordinary controller: eval reproduces its J.
    let best = std::fs::read_to_string(dir.path().join("double/best.sexp")).unwrap();
    let eval = json_of(&servogp(
        &["eval", "--expr", best.trim(), "--json"],
        dir.path(),
    ));
    assert_eq!(eval["j"], double["best"]["j"]);
    // Bad values name the setting.
    for (set, named) in [
        ("gp.parsimony=tarpeian", "gp.parsimony"),
        (
            "gp.parsimony_size_tournament=2.5",
            "gp.parsimony_size_tournament",
        ),
    ] {
        let out = servogp(&["evolve", "--set", set, "--out", "bad"], dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(named) && !err.contains("panicked"), "{err}");
        assert!(!dir.path().join("bad").exists());
    }
}

#[test]
fn extra_training_trajectories_make_j_their_mean_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let extra = "servo.extra_trajectories=[{kind=\"learning\",slope=0.05},{kind=\"composite-b\"}]";
    let args = [
        "evolve",
        "--pop",
        "150",
        "--gens",
        "4",
        "--seed",
        "6",
        "--threads",
        "2",
        "--set",
        extra,
        "--out",
        "run",
    ];
    servogp_ok(&args, dir.path());
    let run = run_json(&dir.path().join("run"));
    let recorded = &run["config"]["servo"]["extra_trajectories"];
    assert_eq!(recorded[0]["slope"], 0.05, "{recorded}");
    assert_eq!(recorded[1]["kind"], "composite-b", "{recorded}");
    // eval under the same settings reproduces the champion's J, and says
    // it is the mean of the three trajectories' J.
    let eval = json_of(&servogp(
        &[
            "eval",
            "--expr-file",
            "run/best.sexp",
            "--set",
            extra,
            "--json",
        ],
        dir.path(),
    ));
    assert_eq!(eval["j"], run["best"]["j"]);
    let each: Vec<f64> = eval["trajectories"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["j"].as_f64().unwrap())
        .collect();
    assert_eq!(each.len(), 3);
    assert_eq!(
        (each[0] + each[1] + each[2]) / 3.0,
        run["best"]["j"].as_f64().unwrap()
    );
    assert_eq!(eval["trajectories"][2]["trajectory"], "composite-b");
    // On the configured trajectory alone the J is the first of them.
    let alone = json_of(&servogp(
        &["eval", "--expr-file", "run/best.sexp", "--json"],
        dir.path(),
    ));
    assert_eq!(alone["j"].as_f64().unwrap(), each[0]);
    assert!(alone.get("trajectories").is_none());
    // A run without extra trajectories records none.
    servogp_ok(
        &["evolve", "--pop", "20", "--gens", "1", "--out", "plain"],
        dir.path(),
    );
    assert!(
        run_json(&dir.path().join("plain"))["config"]["servo"]
            .get("extra_trajectories")
            .is_none()
    );
    // A bad extra trajectory is named.
    let out = servogp(
        &[
            "evolve",
            "--set",
            "servo.extra_trajectories=[{kind=\"csv\"}]",
            "--out",
            "bad",
        ],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("servo.extra_trajectories[0].csv"), "{err}");
}
