//! The search options beyond the paper end to end through `servogp`:
//! each option set with `--set` runs, records itself in `run.json` (and
//! nothing when unset), resumes from an interruption into the same run,
//! gives the same run at one and two threads, and its champion reproduces
//! its J through `eval`, an exported module and `track`; bad values exit 2 naming
//! the setting; `config --show` lists every option.

use std::path::Path;

use serde_json::Value;

use crate::common::{deterministic_part, servogp, servogp_ok};

/// The options, each alone, as `--set` arguments.
const OPTIONS: [(&str, &[&str]); 6] = [
    ("elites", &["gp.elites=2"]),
    ("constant-mutation", &["gp.constant_mutation_prob=0.2"]),
    ("seeds", &["gp.seeds=[\"(* 30 (- R P))\"]"]),
    ("hall-of-fame", &["gp.hall_of_fame=true"]),
    (
        "islands",
        &[
            "gp.islands=3",
            "gp.migration_interval=2",
            "gp.island_restart=2",
            "gp.nursery_every=2",
        ],
    ),
    (
        "tuning",
        &["gp.tune_every=2", "gp.tune_best=1", "gp.tune_evaluations=6"],
    ),
];

fn evolve_args<'a>(
    sets: &[&'a str],
    gens: &'a str,
    out: &'a str,
    threads: &'a str,
) -> Vec<&'a str> {
    let mut args = vec![
        "evolve",
        "--pop",
        "30",
        "--gens",
        gens,
        "--seed",
        "5",
        "--threads",
        threads,
        "--out",
        out,
    ];
    for set in sets {
        args.extend(["--set", set]);
    }
    args
}

/// The `"j"` of a JSON text as written (so equal texts are equal bits).
fn j_text(json: &str) -> String {
    json.split_once("\"j\":")
        .and_then(|(_, rest)| rest.split([',', '}', '\n']).next())
        .expect("a j")
        .trim()
        .to_string()
}

fn best_j_text(run: &Path) -> String {
    let record = std::fs::read_to_string(run.join("run.json")).unwrap();
    let best = record.split_once("\"best\":").unwrap().1;
    j_text(best)
}

#[test]
fn each_option_runs_records_itself_and_its_champion_reproduces() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    for (name, sets) in OPTIONS {
        let out = format!("{name}-a");
        servogp_ok(&evolve_args(sets, "4", &out, "2"), cwd);
        let run = cwd.join(&out);
        let record: Value =
            serde_json::from_str(&std::fs::read_to_string(run.join("run.json")).unwrap()).unwrap();
        let gp = &record["config"]["gp"];
        for set in sets {
            let key = set.trim_start_matches("gp.").split('=').next().unwrap();
            assert!(!gp[key].is_null(), "{name}: run.json lacks gp.{key}");
        }
        // The champion reproduces its J through eval and through an exported module.
        let eval = servogp_ok(
            &["eval", "--expr-file", &format!("{out}/best.sexp"), "--json"],
            cwd,
        );
        let eval_j = j_text(&String::from_utf8(eval.stdout).unwrap());
        assert_eq!(eval_j, best_j_text(&run), "{name}: eval of best.sexp");
        let module = format!("{out}/champion.rs");
        servogp_ok(
            &[
                "export", "--name", "champion", "--run", &out, "--output", &module,
            ],
            cwd,
        );
        let eval = servogp_ok(&["eval", "--expr-file", &module, "--json"], cwd);
        assert_eq!(
            j_text(&String::from_utf8(eval.stdout).unwrap()),
            eval_j,
            "{name}: eval of the exported module"
        );
        let track = servogp_ok(
            &[
                "track",
                "--run",
                &out,
                "--out",
                &format!("{out}/track"),
                "--pid-ts",
                "0.57",
                "--json",
            ],
            cwd,
        );
        let track = String::from_utf8(track.stdout).unwrap();
        let gp_run = track.split_once("\"driver\":\"gp\"").expect("the gp run").1;
        assert_eq!(j_text(gp_run), eval_j, "{name}: track");
        if name == "tuning" {
            assert!(record["tuning_evaluations"].as_u64().unwrap() > 0);
        }
        // One thread gives the same run; three generations resumed to four too.
        let one = format!("{name}-one");
        servogp_ok(&evolve_args(sets, "4", &one, "1"), cwd);
        assert_eq!(
            deterministic_part(&cwd.join(&one)),
            deterministic_part(&run),
            "{name}: threads"
        );
        let part = format!("{name}-part");
        servogp_ok(&evolve_args(sets, "3", &part, "1"), cwd);
        let more = format!("{name}-more");
        servogp_ok(
            &["evolve", "--resume", &part, "--gens", "4", "--out", &more],
            cwd,
        );
        assert_eq!(
            deterministic_part(&cwd.join(&more)),
            deterministic_part(&run),
            "{name}: resume"
        );
        assert_eq!(
            std::fs::read(cwd.join(&more).join("best.sexp")).unwrap(),
            std::fs::read(run.join("best.sexp")).unwrap(),
            "{name}: resumed champion"
        );
    }
}

#[test]
fn the_defaults_record_none_of_the_options_and_config_show_lists_them() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    servogp_ok(&evolve_args(&[], "2", "plain", "2"), cwd);
    let record = std::fs::read_to_string(cwd.join("plain/run.json")).unwrap();
    for key in [
        "elites",
        "seeds",
        "hall_of_fame",
        "islands",
        "migra",
        "tune_",
        "tuned",
        "constant_mutation",
    ] {
        assert!(!record.contains(key), "a default run.json holds {key}");
    }
    let shown = String::from_utf8(servogp_ok(&["config", "--show", "NA02"], cwd).stdout).unwrap();
    for key in [
        "constant_mutation_prob = 0.0",
        "elites = 0",
        "seeds = []",
        "hall_of_fame = false",
        "islands = 1",
        "migration_interval = 10",
        "migrants = 2",
        "island_restart = 0",
        "nursery_every = 0",
        "tune_every = 0",
        "tune_best = 4",
        "tune_share = 0.0",
        "tune_evaluations = 100",
        "tune_max_constants = 8",
    ] {
        assert!(shown.contains(key), "config --show lacks {key}:\n{shown}");
    }
}

#[test]
fn seeds_are_read_from_expressions_files_modules_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    std::fs::write(cwd.join("pd.sexp"), "(* 50 (- R P))\n").unwrap();
    servogp_ok(&evolve_args(&[], "1", "source", "2"), cwd);
    servogp_ok(
        &[
            "export",
            "--name",
            "source",
            "--run",
            "source",
            "--output",
            "source.rs",
        ],
        cwd,
    );
    let champion = std::fs::read_to_string(cwd.join("source/best.sexp")).unwrap();
    let seeds = "gp.seeds=[\"(+ R P)\", \"pd.sexp\", \"source.rs\", \"source\"]";
    servogp_ok(&evolve_args(&[seeds], "1", "seeded", "2"), cwd);
    let record: Value =
        serde_json::from_str(&std::fs::read_to_string(cwd.join("seeded/run.json")).unwrap())
            .unwrap();
    let recorded: Vec<&str> = record["config"]["gp"]["seeds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(recorded[..2], ["(+ R P)", "(* 50 (- R P))"]);
    // The module gives the tree it holds (the champion's simplified form),
    // the run its champion, each as an expression.
    let module = std::fs::read_to_string(cwd.join("source.rs")).unwrap();
    let in_module = codegen::rust::read::read_module(&module).unwrap().tree;
    assert_eq!(recorded[2], in_module.to_string());
    assert_eq!(recorded[3], champion.trim());
}

#[test]
fn bad_search_settings_exit_2_naming_the_setting() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    for (set, want) in [
        ("gp.elites=30", "gp.elites must be below 30"),
        ("gp.islands=0", "gp.islands must be at least 1"),
        ("gp.tune_share=2", "gp.tune_share must lie in [0, 1]"),
        (
            "gp.constant_mutation_prob=-0.5",
            "gp.constant_mutation_prob",
        ),
        ("gp.seeds=[\"(+ R\"]", "gp.seeds[0]"),
        ("gp.seeds=[\"missing/file.sexp\"]", "not an existing file"),
        ("gp.hall_of_fame=3", "gp.hall_of_fame"),
    ] {
        let out = servogp(&evolve_args(&[set], "1", "bad", "1"), cwd);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(want), "{set}: {err}");
        assert!(!cwd.join("bad/run.json").exists(), "{set} left a run");
    }
}

#[test]
fn the_deploy_profile_sets_its_options_which_can_be_overridden() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let sets = ["profile=deploy", "gp.islands=2", "gp.tune_evaluations=6"];
    servogp_ok(&evolve_args(&sets, "2", "deploy", "2"), cwd);
    let record: Value =
        serde_json::from_str(&std::fs::read_to_string(cwd.join("deploy/run.json")).unwrap())
            .unwrap();
    assert_eq!(record["config"]["profile"], "deploy");
    assert_eq!(
        record["config"]["profile_version"], 4,
        "the latest, recorded"
    );
    let extra = record["config"]["servo"]["extra_trajectories"]
        .as_array()
        .expect("set by the profile");
    let kinds: Vec<&str> = extra.iter().map(|t| t["kind"].as_str().unwrap()).collect();
    assert_eq!(
        kinds,
        ["learning", "learning", "composite-a", "composite-b"],
        "set by the profile"
    );
    let gp = &record["config"]["gp"];
    assert_eq!(gp["tune_every"], 5, "set by the profile");
    assert_eq!(gp["hall_of_fame"], true, "set by the profile");
    assert_eq!(gp["nursery_every"], 20, "set by the profile");
    assert_eq!(gp["tune_damping"], true, "set by the profile");
    assert_eq!(gp["islands"], 2, "overridden");
    assert_eq!(gp["tune_evaluations"], 6, "overridden");
    assert!(cwd.join("deploy/pareto.json").exists());
    // config --show lists what the profile would set.
    let shown = String::from_utf8(servogp_ok(&["config", "--show", "NA02"], cwd).stdout).unwrap();
    assert!(shown.contains("#   gp.tune_every = 5"), "{shown}");
    let out = servogp(&evolve_args(&["profile=fast"], "1", "bad", "1"), cwd);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("\"fast\" is not a profile; known: deploy"),
        "{err}"
    );
}
