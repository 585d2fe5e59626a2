//! Helpers shared by the tests that run the `servogp` binary as a subprocess.

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde_json::Value;

/// The variables by which Slurm tells a job-array task its shard.
pub const SLURM_ARRAY_VARS: [&str; 5] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
];

/// The `servogp` binary as a command, without the job-array variables of
/// the environment (the tests may themselves run inside a Slurm job).
pub fn servogp_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_servogp"));
    for var in SLURM_ARRAY_VARS {
        command.env_remove(var);
    }
    command
}

/// Runs the `servogp` binary with `args` in `cwd` and waits for it.
pub fn servogp(args: &[&str], cwd: &Path) -> Output {
    servogp_command()
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("servogp runs")
}

/// [`servogp`], asserting that it succeeds (the failure shows its arguments and stderr).
pub fn servogp_ok(args: &[&str], cwd: &Path) -> Output {
    let out = servogp(args, cwd);
    assert!(
        out.status.success(),
        "servogp {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A command's stdout as the one JSON value, on one line, that `--json`
/// prints, whatever the exit status (the failure shows what was printed).
pub fn stdout_json(stdout: &[u8]) -> Value {
    let text = String::from_utf8_lossy(stdout);
    let line = text.strip_suffix('\n').unwrap_or(&text);
    assert!(!line.contains('\n'), "more than one line on stdout: {text}");
    serde_json::from_str(line)
        .unwrap_or_else(|e| panic!("stdout is not one JSON value ({e}): {text}"))
}

/// [`stdout_json`] of a command that must have succeeded (the failure shows its stderr).
pub fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "servogp failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout_json(&out.stdout)
}

/// Runs `servogp args` in `cwd`, asserting that it succeeds, and returns its JSON report.
pub fn servogp_json(args: &[&str], cwd: &Path) -> Value {
    json_of(&servogp(args, cwd))
}

/// The J that `servogp eval --json args` reports (`null`, +∞, for an invalid controller).
pub fn eval_j(args: &[&str], cwd: &Path) -> f64 {
    let all = [&["eval", "--json"], args].concat();
    let v = servogp_json(&all, cwd);
    if v["j"].is_null() {
        f64::INFINITY
    } else {
        v["j"]
            .as_f64()
            .unwrap_or_else(|| panic!("J is not a number: {v}"))
    }
}

/// Starts `servogp args` in `cwd`, stdout discarded, stderr piped.
pub fn spawn_piped(args: &[&str], cwd: &Path) -> Child {
    servogp_command()
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("servogp starts")
}

/// Starts `servogp args` in `cwd` and, given a delay, kills it with SIGKILL
/// after that many milliseconds unless it has exited. Returns its output
/// (stdout discarded) and whether it was killed.
pub fn run_maybe_killed(args: &[&str], cwd: &Path, kill_after_ms: Option<u64>) -> (Output, bool) {
    let mut child = spawn_piped(args, cwd);
    let mut killed = false;
    if let Some(ms) = kill_after_ms {
        std::thread::sleep(Duration::from_millis(ms));
        if child.try_wait().expect("child status").is_none() {
            child.kill().expect("SIGKILL"); // SIGKILL on Unix
            killed = true;
        }
    }
    (child.wait_with_output().expect("servogp ends"), killed)
}

/// A run directory's run.json without the machine-dependent `timing` object.
pub fn deterministic_part(run_dir: &Path) -> Value {
    let text = std::fs::read_to_string(run_dir.join("run.json")).expect("run.json is readable");
    let mut v: Value = serde_json::from_str(&text).expect("run.json is JSON");
    v.as_object_mut()
        .expect("run.json is an object")
        .remove("timing")
        .expect("run.json has a timing section");
    v
}

/// A small xorshift generator for kill delays (the seed is printed, so a failure can be replayed).
pub struct Delays(u64);

impl Delays {
    /// Seeded from `KILL_SEED` if set, else from the clock; prints the seed.
    pub fn from_env() -> Delays {
        let seed = std::env::var("KILL_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| {
                SystemTime::now()
                    .duration_since(UNIX_EPOCH)
                    .unwrap()
                    .as_nanos() as u64
                    | 1
            });
        eprintln!("kill delays seeded with KILL_SEED={seed}");
        Delays(seed)
    }

    /// A delay in `lo..hi` milliseconds.
    pub fn next_ms(&mut self, lo: u64, hi: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + self.0 % (hi - lo)
    }
}

/// The rows of a CSV file as maps from its header.
pub fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(path).expect("the CSV exists");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

/// The classes of every element of an SVG file (which must parse as XML).
pub fn svg_classes(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("the SVG exists");
    let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter_map(|n| n.attribute("class"))
        .flat_map(|c| c.split_whitespace().map(str::to_string).collect::<Vec<_>>())
        .collect()
}
