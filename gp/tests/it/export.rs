//! `export` and `generate` through the real binary: a million-level tree
//! exported under a memory limit, `--check` telling a missing file from a
//! stale one, and the `--json` reports of both commands.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

use crate::common::{servogp, servogp_ok, stdout_json};

fn stderr_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs `servogp args` in `cwd` with its address space limited to `bytes`.
#[cfg(unix)]
fn servogp_within(bytes: u64, args: &[&str], cwd: &Path) -> Output {
    use std::os::unix::process::CommandExt;
    let mut command = Command::new(env!("CARGO_BIN_EXE_servogp"));
    command.args(args).current_dir(cwd);
    let limit = libc::rlimit {
        rlim_cur: bytes,
        rlim_max: bytes,
    };
    // SAFETY: the closure runs in the child between fork and exec, where only
    // async-signal-safe functions may be called; setrlimit is one, and the
    // closure allocates nothing.
    unsafe {
        command.pre_exec(move || {
            if libc::setrlimit(libc::RLIMIT_AS, &limit) == 0 {
                Ok(())
            } else {
                Err(std::io::Error::last_os_error())
            }
        });
    }
    command.output().expect("servogp runs")
}

/// The emitter writes the statements of `step` as text, a few dozen bytes
/// per node: a tree nested a million levels deep (the depth every stage
/// takes) is exported within 1 GiB of address space, where the syn tree of
/// its statements took 5.6 GB.
#[cfg(unix)]
#[test]
fn a_million_level_tree_is_exported_within_a_gibibyte() {
    const LEVELS: usize = 1_000_000;
    const LIMIT: u64 = 1 << 30;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A chain of sines: the simplifier keeps every level.
    let sexp = format!("{}V{}", "(S ".repeat(LEVELS), ")".repeat(LEVELS));
    std::fs::write(d.join("deep.sexp"), sexp).unwrap();
    let export = [
        "export",
        "--expr-file",
        "deep.sexp",
        "--name",
        "deep",
        "-o",
        "deep.rs",
        "--json",
    ];
    let out = servogp_within(LIMIT, &export, d);
    assert!(out.status.success(), "{}", stderr_of(&out));
    let report = stdout_json(&out.stdout);
    assert_eq!(report["nodes"], LEVELS + 1);
    assert_eq!(report["simplified_nodes"], LEVELS + 1);
    let text = std::fs::read_to_string(d.join("deep.rs")).unwrap();
    assert_eq!(report["bytes"], text.len());
    let statements = text.lines().filter(|l| l.contains("= sin(")).count();
    assert_eq!(statements, LEVELS);
    assert!(text.contains(&format!("        let sin_{} = sin(v);\n", LEVELS - 1)));
    assert!(text.contains("        let sin_0 = sin(sin_1);\n"));
    // `--check` renders the module again and compares, within the same limit.
    let out = servogp_within(LIMIT, &[&export[..], &["--check"]].concat(), d);
    assert!(out.status.success(), "{}", stderr_of(&out));
    assert_eq!(stdout_json(&out.stdout)["state"], "up_to_date");
}

const DEMO: [&str; 7] = [
    "export",
    "--expr",
    "(+ (* 3 (* 9 (- R P))) (U (S V)))",
    "--name",
    "demo",
    "-o",
    "demo.rs",
];

/// The arguments of the demo export followed by `extra`.
fn demo<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    DEMO.iter().chain(extra).copied().collect()
}

#[test]
fn export_check_tells_a_missing_file_from_a_stale_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = servogp(&demo(&["--check"]), d);
    assert_eq!(out.status.code(), Some(1));
    let stderr = stderr_of(&out);
    assert!(stderr.contains("demo.rs is missing"), "{stderr}");
    assert!(!stderr.contains("stale"), "{stderr}");
    assert!(!d.join("demo.rs").exists(), "--check writes nothing");

    servogp_ok(&demo(&[]), d);
    let out = servogp_ok(&demo(&["--check"]), d);
    assert!(String::from_utf8_lossy(&out.stdout).contains("demo.rs is up to date"));

    std::fs::write(d.join("demo.rs"), "// edited\n").unwrap();
    let out = servogp(&demo(&["--check"]), d);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr_of(&out).contains("demo.rs is stale"),
        "{}",
        stderr_of(&out)
    );
}

#[test]
fn export_reports_json() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let check = |expect_code: i32, state: &str| {
        let out = servogp(&demo(&["--check", "--json"]), d);
        assert_eq!(out.status.code(), Some(expect_code), "{}", stderr_of(&out));
        let report = stdout_json(&out.stdout);
        assert_eq!(report["check"], true);
        assert_eq!(report["state"], state, "{report}");
        report
    };
    check(1, "missing");

    let written = stdout_json(&servogp_ok(&demo(&["--json"]), d).stdout);
    let text = std::fs::read_to_string(d.join("demo.rs")).unwrap();
    assert_eq!(written["path"], "demo.rs");
    assert_eq!(written["name"], "demo");
    assert_eq!(written["check"], false);
    assert_eq!(written["state"], "written");
    assert_eq!(written["bytes"], text.len());
    assert_eq!(written["nodes"], 11);
    assert_eq!(written["simplified_nodes"], 9);

    let fresh = check(0, "up_to_date");
    assert_eq!(fresh["bytes"], written["bytes"]);
    std::fs::write(d.join("demo.rs"), "// edited\n").unwrap();
    check(1, "stale");
}

/// A manifest of one champion and the PID reference.
const MANIFEST: &str = r#"
[[champion]]
name = "demo"
config = "NA02"
seed = 1
generation = 3
j = 0.5
expr = "(+ (* 27 (- R P)) (+ (U (S V)) 0))"

[[pid]]
name = "pid"
config = "NA02"
settling_time = 0.57
j = 0.1
"#;

#[test]
fn generate_reports_json_and_names_missing_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("g")).unwrap();
    std::fs::write(d.join("g/controllers.toml"), MANIFEST).unwrap();
    let generate = |extra: &[&str]| {
        let args = [&["generate", "--manifest", "g/controllers.toml"][..], extra].concat();
        servogp(&args, d)
    };
    let states = |report: &Value| -> Vec<(String, String)> {
        report["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| {
                let text = |key: &str| f[key].as_str().unwrap().to_string();
                (text("file"), text("state"))
            })
            .collect()
    };
    let pair = |file: &str, state: &str| (file.to_string(), state.to_string());

    let out = generate(&["--check"]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = stderr_of(&out);
    assert!(stderr.contains("demo.rs (missing)"), "{stderr}");

    let written = stdout_json(&generate(&["--json"]).stdout);
    assert_eq!(written["check"], false);
    assert_eq!(
        written["dir"],
        Path::new("g").join("src").display().to_string()
    );
    assert_eq!(
        states(&written),
        [
            pair("demo.rs", "written"),
            pair("pid.rs", "written"),
            pair("lib.rs", "written")
        ]
    );

    let out = generate(&["--check", "--json"]);
    assert!(out.status.success(), "{}", stderr_of(&out));
    let fresh = stdout_json(&out.stdout);
    assert_eq!(fresh["check"], true);
    assert_eq!(fresh["up_to_date"], true);

    std::fs::remove_file(d.join("g/src/pid.rs")).unwrap();
    std::fs::write(d.join("g/src/demo.rs"), "// edited\n").unwrap();
    std::fs::write(d.join("g/src/old.rs"), "// not in the manifest\n").unwrap();
    let out = generate(&["--check", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let stale = stdout_json(&out.stdout);
    assert_eq!(stale["up_to_date"], false);
    assert_eq!(
        states(&stale),
        [
            pair("demo.rs", "stale"),
            pair("pid.rs", "missing"),
            pair("lib.rs", "up_to_date"),
            pair("old.rs", "not_in_manifest"),
        ]
    );
}

/// A module exported from a run says what it was made for: its period,
/// inputs, output and the servo it was tuned on, with its J and the PID's
/// beside it, in the preamble and as constants code can use; the
/// expression is written out once.
#[test]
fn an_exported_run_says_what_it_was_made_for() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    servogp_ok(
        &[
            "evolve", "--config", "NA02b", "--pop", "30", "--gens", "3", "--seed", "5", "--out",
            "r",
        ],
        d,
    );
    servogp_ok(&["export", "--run", "r", "--name", "x", "-o", "x.rs"], d);
    let text = std::fs::read_to_string(d.join("x.rs")).unwrap();
    let run: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r/run.json")).unwrap()).unwrap();
    let pid: Value =
        serde_json::from_slice(&servogp_ok(&["pid", "--config", "NA02b", "--json"], d).stdout)
            .unwrap();
    for said in [
        "# What it was made for",
        "call `step` once every 0.001 s (`CONTROL_PERIOD_S`)",
        "u, the force command divided by the plant gain K (F = K·u), clamped",
        "= [-10, 10]",
        "real-b: an encoder of 10000 counts per unit",
        "F_s = 3",
        "on the learning trajectory (slope 0.1) over (2, 5] ∪ (7, 10] s",
        "`config.servo` in the run's `run.json`",
        "the PID at t_s = 0.57 s",
    ] {
        assert!(text.contains(said), "{said}: {text}");
    }
    let module = codegen::rust::read::read_module(&text).unwrap();
    let constant = |name: &str| {
        module
            .constants
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{name}: {:?}", module.constants))
            .1
    };
    assert_eq!(constant("CONTROL_PERIOD_S"), 0.001);
    assert_eq!(
        constant("J").to_bits(),
        run["best"]["j"].as_f64().unwrap().to_bits()
    );
    assert_eq!(constant("PID_J"), pid["j"].as_f64().unwrap());
    assert_eq!(constant("PID_SETTLING_TIME_S"), 0.57);
    let simplified = module.tree.to_string();
    assert_eq!(text.matches(&simplified).count(), 1, "once: {text}");
}
