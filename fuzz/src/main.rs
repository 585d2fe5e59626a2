//! `servogp-fuzz`: coverage-free mutation fuzzing on stable Rust.
//!
//! Targets `sexpr` (the s-expression parser, plus print/parse round trip),
//! `config` (the TOML configuration loader, plus a TOML round trip),
//! `checkpoint` (the checkpoint decoder; half the mutants get a repaired
//! header so the payload decoder and the engine snapshot are reached, and a
//! decoded engine must be able to step), `rs` (the emitted-module reader,
//! plus an emit/read round trip) mutate inputs from the committed seed corpus
//! in `fuzz/corpus/TARGET/` (for `rs`, the emitter's snapshots in
//! `codegen/tests/it/emitted/`; checkpoints are built in-process, so they never
//! go stale) with byte and token mutations drawn from a seeded RNG; any panic
//! or failed round trip is a finding. Target `differential` draws random
//! trees and input sequences with the tests' generators (`testkit`) and
//! requires the JIT (single trees, and pairs reading subtrees of R alone from
//! traces) to match the interpreter bit for bit (and, one case in 128, the
//! closed-loop outcome with its zero crossings and direction changes), and
//! the simplified form to match within rounding, as `testkit::classify` (the
//! simplifier corpus test's classifier) classifies differences. Each target runs for
//! `--seconds` or `--execs`, whichever ends first; the sequence of inputs
//! depends only on `--seed`.
//! With `--exact` the time is only a guard: a target must complete its
//! `--execs`, so the inputs tried do not depend on the machine's speed
//! (CI runs this way). Exit code 1 when something was found, 2 when an
//! `--exact` target ran out of time (or on bad arguments).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use rand::{RngExt, SeedableRng};

use codegen::Tree;
use codegen::jit::{JitBatch, PairBatch};
use codegen::rust::emit::{EmitOptions, Provenance, emit};
use gp::engine::{Engine, Evaluator, NoObserver};
use gp::runs::config::RunConfig;
use testkit::TestRng as Rng;
use testkit::classify::{Verdict, verdict};
use testkit::inputs::{corner_inputs, random_finite_inputs};
use testkit::jit::{assert_pair_matches, assert_same_as_interpreter};
use testkit::trees::{mostly_reference, random_tree, with_gp_constants};

const TARGETS: [&str; 5] = ["sexpr", "config", "checkpoint", "rs", "differential"];

/// Tokens worth inserting: the languages' delimiters, operators and edge-case literals.
const DICTIONARY: [&str; 32] = [
    "(",
    ")",
    "(+ ",
    "(U ",
    "(I ",
    "(S ",
    " P",
    " R",
    "1e400",
    "1e-400",
    "-0",
    "nan",
    "inf",
    "[",
    "]",
    "{",
    "}",
    "=",
    "\"",
    "\n",
    "[gp]",
    "[servo.plant]",
    "population",
    "0",
    "-1",
    "let ",
    ";",
    "self.z[0]",
    "f64::clamp(",
    "/*",
    "//",
    "\u{feff}",
];

/// Command line of `servogp-fuzz`.
#[derive(Debug, Parser)]
#[command(
    about = "Coverage-free mutation fuzzing of servogp's readers and a differential check of its back ends"
)]
struct Args {
    /// The target to run, or `all` for every target in turn.
    #[arg(long, default_value = "all", value_parser = target_name)]
    target: String,
    /// Time budget per target, seconds.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Stop a target after this many executions even if time is left, so a
    /// bounded run finds the same things on a fast machine as on a slow one.
    #[arg(long, value_name = "N")]
    execs: Option<u64>,
    /// Require every target to complete its `--execs`: running out of
    /// `--seconds` first is an error (exit code 2), not a shorter run.
    #[arg(long, requires = "execs")]
    exact: bool,
    /// The seed of the input sequence.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn target_name(name: &str) -> Result<String, String> {
    if name == "all" || TARGETS.contains(&name) {
        Ok(name.to_string())
    } else {
        Err(format!("unknown target; known: all {}", TARGETS.join(" ")))
    }
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(args) => args,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let targets: Vec<&str> = if args.target == "all" {
        TARGETS.to_vec()
    } else {
        vec![args.target.as_str()]
    };
    let seed = args.seed;
    let budget = Budget {
        time: Duration::from_secs_f64(args.seconds.max(0.0)),
        execs: args.execs.unwrap_or(u64::MAX),
    };
    // Panics are findings, reported below; the default hook would flood stderr.
    std::panic::set_hook(Box::new(|_| {}));
    let corpus_root = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    let (mut found, mut cut_short) = (0, false);
    for t in targets {
        let (execs, findings) = run_target(t, &corpus_root, seed, budget);
        println!("{t:<12} seed {seed}  {execs} executions  {findings} findings");
        if execs < budget.execs && args.exact {
            println!(
                "TIME {t}: {} s ran out after {execs} of {} executions (--exact)",
                args.seconds, budget.execs
            );
            cut_short = true;
        }
        found += findings;
    }
    if found > 0 {
        ExitCode::from(1)
    } else if cut_short {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    }
}

/// How long a target runs: until the time is up or the executions are done.
#[derive(Clone, Copy, Debug)]
struct Budget {
    time: Duration,
    execs: u64,
}

fn run_target(target: &str, corpus: &Path, seed: u64, budget: Budget) -> (u64, u64) {
    let mut rng = Rng::seed_from_u64(seed);
    let seeds = match target {
        "checkpoint" => checkpoint_seeds(),
        "differential" => Vec::new(),
        // The emitter's committed snapshots are the `.rs` seeds.
        "rs" => read_corpus(&corpus.join("../../codegen/tests/it/emitted")),
        _ => read_corpus(&corpus.join(target)),
    };
    let scratch = std::env::temp_dir().join(format!("servogp-fuzz-{}.toml", std::process::id()));
    let start = Instant::now();
    let (mut execs, mut findings) = (0u64, 0u64);
    while execs < budget.execs && start.elapsed() < budget.time {
        let input = if seeds.is_empty() {
            Vec::new()
        } else {
            mutate(&seeds, &mut rng)
        };
        let case_seed: u64 = rng.random();
        let outcome = catch_unwind(AssertUnwindSafe(|| match target {
            "sexpr" => sexpr(&input),
            "config" => config(&input, &scratch),
            "checkpoint" => checkpoint(&input),
            "rs" => rs(&input),
            _ => differential(case_seed),
        }));
        execs += 1;
        let problem = match outcome {
            Ok(Ok(())) => continue,
            Ok(Err(message)) => message,
            Err(payload) => format!("panic: {}", panic_message(&*payload)),
        };
        findings += 1;
        if findings <= 5 {
            let shown: String = String::from_utf8_lossy(&input).chars().take(300).collect();
            println!(
                "FINDING {target} #{execs} (case seed {case_seed}): {problem}\n  input: {shown:?}"
            );
        }
    }
    let _ = std::fs::remove_file(&scratch);
    (execs, findings)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

fn read_corpus(dir: &Path) -> Vec<Vec<u8>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.sort();
    let seeds: Vec<Vec<u8>> = files.iter().filter_map(|p| std::fs::read(p).ok()).collect();
    if seeds.is_empty() {
        // Not a finding: the panic hook is silenced, so say it and stop.
        eprintln!("servogp-fuzz: no seed corpus in {}", dir.display());
        std::process::exit(2);
    }
    seeds
}

/// One to eight byte or token mutations of a corpus entry, sometimes spliced with another.
fn mutate(seeds: &[Vec<u8>], rng: &mut Rng) -> Vec<u8> {
    let mut data = seeds[rng.random_range(0..seeds.len())].clone();
    for _ in 0..rng.random_range(1..=8) {
        let len = data.len();
        let at = rng.random_range(0..=len);
        match rng.random_range(0..8) {
            0 if len > 0 => data[at.min(len - 1)] ^= 1 << rng.random_range(0..8),
            1 if len > 0 => data[at.min(len - 1)] = rng.random(),
            2 => data.insert(at, rng.random()),
            3 if len > 0 => {
                let end = (at + rng.random_range(1..=16)).min(len);
                data.drain(at.min(end)..end);
            }
            4 if len > 0 => {
                let end = (at + rng.random_range(1..=64)).min(len);
                let piece = data[at.min(end)..end].to_vec();
                let to = rng.random_range(0..=data.len());
                data.splice(to..to, piece);
            }
            5 => {
                let word = DICTIONARY[rng.random_range(0..DICTIONARY.len())];
                data.splice(at..at, word.bytes());
            }
            6 => data.truncate(at),
            _ => {
                let other = &seeds[rng.random_range(0..seeds.len())];
                let from = rng.random_range(0..=other.len());
                data.truncate(at);
                data.extend_from_slice(&other[from..]);
            }
        }
    }
    data
}

fn sexpr(input: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(input);
    if let Ok(tree) = codegen::parse(&text) {
        let printed = tree.to_string();
        let again = codegen::parse(&printed).map_err(|e| format!("print/parse: {e}"))?;
        if again != tree {
            return Err(format!("print/parse changed the tree: {printed}"));
        }
    }
    Ok(())
}

fn config(input: &[u8], scratch: &Path) -> Result<(), String> {
    std::fs::write(scratch, input).map_err(|e| e.to_string())?;
    if let Ok(c) = RunConfig::load(Some("NA02"), Some(scratch), &[]) {
        std::fs::write(scratch, c.to_toml()).map_err(|e| e.to_string())?;
        let again = RunConfig::load(Some("NA02"), Some(scratch), &[])
            .map_err(|e| format!("its own TOML does not load: {e}"))?;
        if again != c {
            return Err("TOML round trip changed the configuration".into());
        }
    }
    Ok(())
}

/// A cheap pure fitness, so decoded engines can step without simulating.
struct SizeFitness;
impl Evaluator for SizeFitness {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        trees.iter().map(|t| t.len() as f64).collect()
    }
}

fn checkpoint_seeds() -> Vec<Vec<u8>> {
    ["NA02", "F01b"]
        .iter()
        .zip([3u64, 8])
        .map(|(name, seed)| {
            let overrides = ["gp.population=12".to_string(), "gp.generations=4".into()];
            let config =
                RunConfig::load(Some(name), None, &overrides).expect("a valid configuration");
            let mut engine = Engine::new(config.gp.clone(), seed).expect("valid parameters");
            engine.step(&SizeFitness, &mut NoObserver);
            gp::runs::checkpoint::encode(&config, seed, &engine, 1.0).expect("encodes")
        })
        .collect()
}

fn checkpoint(input: &[u8]) -> Result<(), String> {
    let path = Path::new("fuzz.ckpt");
    let _ = gp::runs::checkpoint::decode(input, path);
    // With a repaired header the damage reaches the payload decoder.
    let Some(nl) = input.iter().position(|&b| b == b'\n') else {
        return Ok(());
    };
    let body = &input[nl + 1..];
    let mut repaired = format!(
        "servogp-checkpoint {} {} {:016x}\n",
        gp::runs::checkpoint::CHECKPOINT_FORMAT,
        body.len(),
        codegen::hash::fnv1a64(body)
    )
    .into_bytes();
    repaired.extend_from_slice(body);
    if let Ok(mut c) = gp::runs::checkpoint::decode(&repaired, path) {
        // A snapshot that decodes must be a usable engine.
        if !c.engine.is_finished() {
            c.engine.step(&SizeFitness, &mut NoObserver);
        }
    }
    Ok(())
}

fn rs(input: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(input);
    if let Ok(m) = codegen::rust::read::read_module(&text) {
        let options = EmitOptions {
            name: "fuzz".into(),
            control_min: m.control_min,
            control_max: m.control_max,
            provenance: Provenance::default(),
        };
        let emitted = emit(&m.tree, &options).map_err(|e| format!("cannot re-emit: {e}"))?;
        let back =
            codegen::rust::read::read_module(&emitted).map_err(|e| format!("re-read: {e}"))?;
        if back.tree != m.tree {
            return Err("emit/read changed the tree".into());
        }
    }
    Ok(())
}

fn differential(case_seed: u64) -> Result<(), String> {
    let mut rng = Rng::seed_from_u64(case_seed);
    let tree = random_tree(&mut rng, 80);
    let batch = JitBatch::compile(&[&tree]).map_err(|e| format!("JIT refused {tree}: {e}"))?;
    let mut jit = batch.function(0).controller();
    // Bit for bit, IEEE corner cases included (panics with the details on a mismatch).
    let corners = corner_inputs(&mut rng, 48);
    assert_same_as_interpreter(&tree, &mut jit, &corners);
    // The evaluator's form, for one case in 16 (a pair compile costs more
    // than the rest of a case, and CI runs a fixed number of cases in a
    // bounded time): the tree paired with a variant that reads mostly R,
    // their subtrees of R alone read from traces (both loops share R).
    if case_seed.is_multiple_of(16) {
        differential_pair(&mut rng, &tree, corners)?;
    }
    // A whole closed loop (10 000 cycles, interpreted too) for one case in
    // 128, which keeps the target's fixed count near its ten seconds.
    if case_seed.is_multiple_of(128) {
        differential_closed_loop(&tree, &mut jit)?;
    }
    // The simplifier is held to rounding on the trees the GP builds: integer
    // constants 1 … 100 (extreme constants such as 5e-324 make its exact
    // rewrites underflow differently; see README, "Fuzzing").
    let tree = with_gp_constants(&mut rng, &tree);
    let simple = codegen::simplify(&tree).to_tree();
    let inputs = random_finite_inputs(&mut rng);
    match verdict(&tree, &simple, &inputs, &mut rng) {
        Verdict::Unexplained => Err(format!(
            "simplified form differs beyond rounding: {tree} → {simple}"
        )),
        _ => Ok(()),
    }
}

/// The JIT controller against the interpreter in the closed loop, penalizing
/// direction changes: the whole outcome ([`gp::sim::Outcome::bits`]: J, MSE,
/// zero crossings and direction changes) bit for bit.
fn differential_closed_loop(
    tree: &Tree,
    jit: &mut codegen::jit::JitController<'_>,
) -> Result<(), String> {
    static SCENARIO: std::sync::OnceLock<gp::sim::Scenario> = std::sync::OnceLock::new();
    let scenario = SCENARIO.get_or_init(|| {
        let mut params = gp::sim::params::ServoParams::default();
        params.fitness.oscillation = gp::sim::params::Oscillation::DirectionChanges;
        gp::sim::Scenario::new(&params).expect("the default servo simulates")
    });
    let compiled = gp::sim::simulate(scenario, jit);
    let interpreted = gp::sim::simulate(scenario, &mut codegen::Interpreter::new(tree));
    if compiled.bits() == interpreted.bits() {
        Ok(())
    } else {
        Err(format!(
            "closed loop: JIT {compiled:?}, interpreter {interpreted:?} for {tree}"
        ))
    }
}

/// The pair JIT with traces against the interpreter, on `tree` paired with a
/// variant of it, over `corners` and a second input sequence sharing its R.
fn differential_pair(
    rng: &mut Rng,
    tree: &Tree,
    corners: Vec<codegen::Signals>,
) -> Result<(), String> {
    let partner = mostly_reference(rng, tree, 0.7);
    let traced = codegen::open_loop::distinct_open_loop_subtrees(&[tree, &partner]);
    let traced_refs: Vec<&Tree> = traced.iter().collect();
    let pairs = PairBatch::compile_reading_open_loop(&[[tree, &partner]], &traced_refs)
        .map_err(|e| format!("pair JIT refused {tree} with {partner}: {e}"))?;
    let mut loops = [corners, corner_inputs(rng, 48)];
    let [first, second] = &mut loops;
    for (s0, s1) in first.iter().zip(second.iter_mut()) {
        s1.r = s0.r;
    }
    assert_pair_matches(
        &mut pairs.controller(0),
        [tree, &partner],
        &loops,
        &traced_refs,
    );
    Ok(())
}
