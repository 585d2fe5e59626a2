//! `servogp experiment` on real subprocesses: an experiment killed with
//! SIGKILL at random moments and restarted ends with the same runs and the
//! same summary as an uninterrupted one, finished runs are never re-run, and
//! shards of a job array together give the same result.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{
    Delays, SLURM_ARRAY_VARS, run_maybe_killed, servogp as run_in, servogp_command,
};
use serde_json::Value;

const ARGS: [&str; 16] = [
    "experiment",
    "--configs",
    "NA02,NAV01",
    "--reps",
    "2",
    "--pop",
    "30",
    "--gens",
    "20",
    "--seed",
    "5",
    "--threads",
    "1",
    "--checkpoint-every",
    "1",
    "--json",
];

fn servogp(extra: &[&str], cwd: &Path) -> Output {
    let out = servogp_command()
        .args(ARGS)
        .args(extra)
        .current_dir(cwd)
        .output()
        .expect("servogp runs");
    assert!(
        out.status.success(),
        "servogp {extra:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn run_files(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let Ok(dirs) = std::fs::read_dir(root.join("runs")) else {
        return files;
    };
    for d in dirs {
        let p = d.unwrap().path().join("run.json");
        if let Ok(bytes) = std::fs::read(&p) {
            files.insert(p.strip_prefix(root).unwrap().to_path_buf(), bytes);
        }
    }
    files
}

/// Every run.json without its machine-dependent `timing`, by run directory.
fn deterministic_runs(root: &Path) -> BTreeMap<PathBuf, Value> {
    run_files(root)
        .into_iter()
        .map(|(p, bytes)| {
            let mut v: Value = serde_json::from_slice(&bytes).unwrap();
            v.as_object_mut().unwrap().remove("timing").unwrap();
            (p, v)
        })
        .collect()
}

fn summary(root: &Path) -> Vec<u8> {
    std::fs::read(root.join("summary.json")).unwrap()
}

#[test]
fn killed_and_restarted_experiment_equals_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain");
    let out = servogp(&["--out", "plain"], dir.path());
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["started"], 4);
    assert_eq!(report["summary"]["runs_finished"], 4);
    assert_eq!(deterministic_runs(&plain).len(), 4);

    let mut delays = Delays::from_env();
    let killed = dir.path().join("killed");
    // Every run.json seen after a kill must survive to the end byte for byte
    // (its timing would differ if the run were done again).
    let mut seen_finished = BTreeMap::new();
    let (mut kills, mut starts) = (0, 0);
    loop {
        assert!(starts < 60, "the experiment never finished");
        starts += 1;
        let args: Vec<&str> = ARGS.iter().copied().chain(["--out", "killed"]).collect();
        let delay = (kills < 8).then(|| delays.next_ms(50, 750));
        let (status, was_killed) = run_maybe_killed(&args, dir.path(), delay);
        kills += usize::from(was_killed);
        for (path, bytes) in run_files(&killed) {
            let first = seen_finished.entry(path.clone()).or_insert(bytes.clone());
            assert_eq!(
                *first,
                bytes,
                "{} was rewritten: a finished run ran again",
                path.display()
            );
        }
        match status.status.code() {
            Some(0) => break,
            Some(_) => panic!("{}", String::from_utf8_lossy(&status.stderr)),
            None => {} // killed
        }
    }
    eprintln!("{kills} kills in {starts} starts");
    assert!(
        kills >= 1,
        "nothing was interrupted; the test proved nothing"
    );
    assert_eq!(deterministic_runs(&killed), deterministic_runs(&plain));
    assert_eq!(summary(&killed), summary(&plain));

    // Starting a finished experiment again runs nothing and changes nothing.
    let before = run_files(&killed);
    let out = servogp(&["--out", "killed"], dir.path());
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (report["skipped"].as_u64(), report["started"].as_u64()),
        (Some(4), Some(0))
    );
    assert_eq!(run_files(&killed), before);
    assert_eq!(summary(&killed), summary(&plain));
}

#[test]
fn shards_and_single_indices_together_equal_the_whole_experiment() {
    let dir = tempfile::tempdir().unwrap();
    servogp(&["--out", "whole"], dir.path());
    servogp(&["--out", "sharded", "--shard", "1/3"], dir.path());
    let partial: Value = serde_json::from_slice(&summary(&dir.path().join("sharded"))).unwrap();
    assert_eq!(
        partial["runs_finished"], 1,
        "shard 1/3 of 4 runs is run 1 only"
    );
    assert_eq!(partial["runs"][1]["state"], "finished");
    assert_eq!(partial["runs"][0]["state"], "pending");
    servogp(&["--out", "sharded", "--shard", "0/3"], dir.path());
    assert_eq!(
        deterministic_runs(&dir.path().join("sharded")).len(),
        3,
        "runs 0, 1, 3"
    );
    let out = servogp(&["--out", "sharded", "--shard", "2/3"], dir.path());
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (report["skipped"].as_u64(), report["started"].as_u64()),
        (Some(0), Some(1))
    );
    let out = servogp(&["--out", "sharded", "--only-index", "2"], dir.path());
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (report["skipped"].as_u64(), report["started"].as_u64()),
        (Some(1), Some(0))
    );
    assert_eq!(
        deterministic_runs(&dir.path().join("sharded")),
        deterministic_runs(&dir.path().join("whole"))
    );
    assert_eq!(
        summary(&dir.path().join("sharded")),
        summary(&dir.path().join("whole"))
    );
}

#[test]
fn a_slurm_array_task_carries_out_its_shard() {
    let dir = tempfile::tempdir().unwrap();
    let task = |vars: [&str; 5], extra: &[&str]| {
        let mut command = servogp_command();
        for (var, value) in SLURM_ARRAY_VARS.iter().zip(vars) {
            command.env(var, value);
        }
        command
            .args(ARGS)
            .args(["--out", "array"])
            .args(extra)
            .current_dir(dir.path())
            .output()
            .expect("servogp runs")
    };
    // Task 2 of an array 0-2: shard 2/3, which is run 2 of the 4.
    let out = task(["2", "3", "0", "2", "1"], &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("Slurm array task 2 of 3: carrying out shard 2/3"),
        "{stderr}"
    );
    let shards = |extra: &[&str]| {
        let out = run_in(
            &[&["shards", "array", "--count", "3"], extra].concat(),
            dir.path(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    assert_eq!(shards(&["--unfinished"]), "0,1\n");
    let status: Value = serde_json::from_str(&shards(&["--json"])).unwrap();
    assert_eq!(status["shards"][2]["runs"], serde_json::json!([2]));
    assert_eq!(status["shards"][2]["finished"], 1);
    assert_eq!(status["shards"][0]["pending"], 2);
    // An explicit selection wins over the array's.
    let out = task(["0", "3", "0", "2", "1"], &["--only-index", "1"]);
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("Slurm array task"));
    assert_eq!(shards(&["--unfinished"]), "0\n");
    // A resubmission of tasks 1 and 2 alone (IDs 1 … 2) does not name shards of 3.
    let out = task(["2", "2", "1", "2", "1"], &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--shard $SLURM_ARRAY_TASK_ID/N"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let out = task(["0", "3", "0", "2", "1"], &[]);
    assert!(out.status.success());
    assert_eq!(shards(&["--unfinished"]), "");
    let whole = dir.path().join("whole");
    servogp(&["--out", "whole"], dir.path());
    assert_eq!(
        deterministic_runs(&dir.path().join("array")),
        deterministic_runs(&whole)
    );
}

#[test]
fn a_changed_setting_is_named_and_repetitions_can_be_raised() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let run = |extra: &[&str]| {
        let base = [
            "experiment",
            "--configs",
            "NA02",
            "--pop",
            "20",
            "--gens",
            "2",
            "--out",
            "e",
            "--threads",
            "1",
            "--json",
        ];
        run_in(&[&base[..], extra].concat(), cwd)
    };
    let first = run(&["--reps", "1"]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let r000 = std::fs::read(cwd.join("e/runs/NA02-r000/run.json")).unwrap();

    let out = run(&["--reps", "1", "--set", "gp.tournament_size=5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("gp.tournament_size: 7 / 5"), "{err}");

    let out = run(&["--reps", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["skipped"], 1, "{report}");
    assert_eq!(report["started"], 1, "{report}");
    assert_eq!(
        std::fs::read(cwd.join("e/runs/NA02-r000/run.json")).unwrap(),
        r000
    );
    assert!(cwd.join("e/runs/NA02-r001/run.json").exists());
    let out = run(&["--reps", "1"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("raised but not lowered"));

    // The summary sets the runs beside the PID under the same scenario, and the paper's.
    let summary: Value =
        serde_json::from_slice(&std::fs::read(cwd.join("e/summary.json")).unwrap()).unwrap();
    let pid = &summary["per_config"]["NA02"]["pid"];
    let j = pid["at_paper_ts"]["outcome"]["j"].as_f64().unwrap();
    assert!(j > 0.0 && j < 1e-12, "{pid}");
    assert_eq!(summary["paper_pid"]["j"], 9.5e-6);
}

#[test]
fn progress_names_the_run_in_progress_and_the_whole_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_in(
        &[
            "experiment",
            "--configs",
            "NA02,F01",
            "--reps",
            "2",
            "--pop",
            "20",
            "--gens",
            "2",
            "--out",
            "e",
            "--threads",
            "1",
            "--progress-every",
            "0",
        ],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("run 3 of 4: F01 rep 0: 2 generations\n"),
        "{err}"
    );
    assert!(
        err.contains("run 3 of 4: F01 rep 0: 1/2 generations, ETA"),
        "{err}"
    );
    // The experiment's share counts the generations of every selected run: 6 of 8 done.
    assert!(
        err.contains("run 3 of 4: F01 rep 0: 2/2 generations, ETA 0s, experiment 75 % ETA"),
        "{err}"
    );
    assert!(
        err.contains("run 4 of 4: F01 rep 1: 2/2 generations, ETA 0s, experiment 100 % ETA 0s"),
        "{err}"
    );
}
