//! `servogp bench`: evaluation speed of every simulation path on a fixed corpus.
//!
//! Speed claims need a fixed workload and a check that the fast paths still
//! compute the reference's results. The corpus (`gp/bench/corpus.sexp`,
//! written by `examples/bench_corpus.rs`, embedded in the binary) holds trees
//! of generations 0 and 100 of a seeded NA02 run. Each path simulates the
//! canonical form of every tree (the GP fitness; simplification is done once,
//! untimed, and no fitness cache is used), and the bench compares every J bit
//! for bit across the paths:
//! 1. reference: interpreter + scalar plant, one thread;
//! 2. JIT + scalar plant, one thread (compile time included);
//! 3. fastest: JIT + lockstep lanes, one thread (compile time included);
//! 4. fastest on all rayon threads.
//!
//! The fastest path runs a chunk of fewer than [`MIN_LANE_TREES`] trees in
//! the scalar loop, and a lane group advances all [`LANES`] plants however
//! few its trees, so with fewer trees than lanes the report says so.
//!
//! Then several training trajectories (the learning trajectory at slopes
//! 0.05, 0.1 and 0.2): the fast path compiling each chunk once and
//! simulating it on all three, against three separate runs of path 4, with
//! the check that J is the mean of the three separate J bit for bit.
//!
//! Then the controllers alone ([`bench_controllers`]): interpreter against
//! JIT on the same trees and input sequence, and the JIT's compile time.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use serde_json::json;

use codegen::Tree;
use gp::eval::evaluator::{
    MIN_LANE_TREES, fitness_tree, simulate_fastest, simulate_fastest_parallel, simulate_jit_scalar,
    simulate_reference, simulate_training_parallel,
};
use gp::json_float::number_or_null;
use gp::sim::closed_loop::LANES;
use gp::sim::params::ServoParams;
use gp::sim::plant::Plant;
use gp::sim::plant::{Kernel, LanePlant};
use gp::sim::{Outcome, Scenario};

use super::bench_controllers;
use super::output::print_json;

/// The committed benchmark corpus, one s-expression per line.
const CORPUS: &str = include_str!("../../bench/corpus.sexp");

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Use only N trees, spread evenly over the corpus (default: all 400, a few seconds).
    #[arg(long, value_name = "N")]
    limit: Option<usize>,
    /// Read the corpus from this file (one s-expression per line) instead of the built-in one.
    #[arg(long, value_name = "FILE")]
    corpus: Option<PathBuf>,
    /// Worker threads for the parallel path (default: all cores).
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// One measured path.
struct PathResult {
    name: &'static str,
    seconds: f64,
    outcomes: Vec<Outcome>,
}

pub fn run(a: BenchArgs) -> anyhow::Result<ExitCode> {
    let text = match &a.corpus {
        Some(path) => std::fs::read_to_string(path)
            .with_context(|| format!("cannot read corpus {}", path.display()))?,
        None => CORPUS.to_string(),
    };
    let mut trees = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with(';') {
            continue;
        }
        let tree = codegen::parse(line).with_context(|| match &a.corpus {
            Some(path) => format!("{}: line {}", path.display(), line_no + 1),
            None => format!("built-in corpus: line {}", line_no + 1),
        })?;
        trees.push(tree);
    }
    if trees.is_empty() {
        bail!("the corpus holds no trees");
    }
    if a.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    if let Some(n) = a.limit {
        if n == 0 {
            bail!("--limit must be at least 1");
        }
        let total = trees.len();
        let n = n.min(total);
        trees = (0..n).map(|i| trees[i * total / n].clone()).collect();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("cannot start the worker threads")?;
    let threads = pool.current_num_threads();

    let scenario = Scenario::new(&ServoParams::default())?;
    let canonical: Vec<Tree> = trees.iter().map(fitness_tree).collect();
    let nodes: usize = canonical.iter().map(Tree::len).sum();
    let cycles = scenario.cycles() as f64;
    let substeps = cycles * f64::from(scenario.params().clock.substeps);

    let timed = |name: &'static str, f: &dyn Fn() -> Vec<Outcome>| {
        let start = Instant::now();
        let outcomes = f();
        PathResult {
            name,
            seconds: start.elapsed().as_secs_f64(),
            outcomes,
        }
    };
    let results = [
        timed("reference (interpreter + scalar plant, 1 thread)", &|| {
            simulate_reference(&scenario, &canonical)
        }),
        timed("JIT + scalar plant, 1 thread", &|| {
            simulate_jit_scalar(&scenario, &canonical)
        }),
        timed("fastest (JIT + lanes), 1 thread", &|| {
            simulate_fastest(&scenario, &canonical)
        }),
        timed("fastest (JIT + lanes), all threads", &|| {
            pool.install(|| simulate_fastest_parallel(&scenario, &canonical))
        }),
    ];
    let training = training_costs(&pool, &canonical)?;
    let reference = &results[0].outcomes;
    let same = |x: &Outcome, y: &Outcome| x.bits() == y.bits();
    // Trees on which some path differs from the reference.
    let mismatches: Vec<usize> = (0..reference.len())
        .filter(|&i| {
            results
                .iter()
                .any(|r| r.outcomes.get(i).is_none_or(|o| !same(o, &reference[i])))
        })
        .collect();
    let agree =
        mismatches.is_empty() && results.iter().all(|r| r.outcomes.len() == reference.len());
    let plant = plant_costs(&scenario);
    let controllers = bench_controllers::measure(&canonical)?;
    let agree = agree && controllers.mismatches == 0 && training.mismatches == 0;
    let kernel = Kernel::detect();
    let features = cpu_features();
    let evals = canonical.len() as f64;
    let rate = |r: &PathResult| evals / r.seconds.max(1e-12);
    let ns_per_cycle = |r: &PathResult| r.seconds / evals / cycles * 1e9;
    let ns_per_substep = |r: &PathResult| r.seconds / evals / substeps * 1e9;

    if a.json {
        print_json(&json!({
            "trees": canonical.len(),
            "canonical_nodes": nodes,
            "threads": threads,
            "lanes": LANES,
            "min_lane_trees": MIN_LANE_TREES,
            "kernel": kernel.name(),
            "cpu_features": features,
            "reference_evals_per_s": number_or_null(rate(&results[0])),
            "jit_evals_per_s": number_or_null(rate(&results[1])),
            "fastest_evals_per_s": number_or_null(rate(&results[2])),
            "fastest_parallel_evals_per_s": number_or_null(rate(&results[3])),
            "plant_scalar_ns_per_substep": number_or_null(plant.scalar_ns),
            "plant_lanes_ns_per_substep": number_or_null(plant.lanes_ns),
            "controller_interp_evals_per_s": number_or_null(controllers.interp_steps_per_s),
            "controller_jit_evals_per_s": number_or_null(controllers.jit_steps_per_s),
            "jit_compile_us_per_tree": number_or_null(controllers.compile_us_per_tree),
            "controller_mismatched_trees": controllers.mismatches,
            "paths": results.iter().map(|r| json!({
                "path": r.name,
                "evals_per_s": number_or_null(rate(r)),
                "ratio_to_reference": number_or_null(rate(r) / rate(&results[0])),
                "ns_per_cycle": number_or_null(ns_per_cycle(r)),
                "ns_per_substep": number_or_null(ns_per_substep(r)),
                "seconds": number_or_null(r.seconds),
            })).collect::<Vec<_>>(),
            "training": json!({
                "slopes": TRAINING_SLOPES,
                "compiled_once_s": number_or_null(training.together_s),
                "separate_runs_s": number_or_null(training.separate_s),
                "ratio": number_or_null(training.separate_s / training.together_s),
                "mismatched_trees": training.mismatches,
            }),
            "all_paths_agree": agree,
            "mismatched_trees": mismatches,
        }));
    } else {
        println!(
            "corpus          {} trees, {} canonical nodes ({:.1} per tree)",
            canonical.len(),
            nodes,
            nodes as f64 / evals
        );
        println!(
            "threads         {threads}; lane kernel {} ({LANES} lanes); CPU features {}",
            kernel.name(),
            features.join(" ")
        );
        println!(
            "plant alone     scalar {:.2} ns/sub-step, lanes {:.2} ns/sub-step per loop",
            plant.scalar_ns, plant.lanes_ns
        );
        println!(
            "controller alone  interpreter {:.3e} evals/s, JIT {:.3e} evals/s ({:.2}x); JIT compile {:.1} µs/tree",
            controllers.interp_steps_per_s,
            controllers.jit_steps_per_s,
            controllers.jit_steps_per_s / controllers.interp_steps_per_s,
            controllers.compile_us_per_tree
        );
        println!(
            "{:<52} {:>10} {:>8} {:>12} {:>12}",
            "path", "evals/s", "ratio", "ns/cycle", "ns/sub-step"
        );
        for r in &results {
            println!(
                "{:<52} {:>10.1} {:>7.2}x {:>12.1} {:>12.2}",
                r.name,
                rate(r),
                rate(r) / rate(&results[0]),
                ns_per_cycle(r),
                ns_per_substep(r)
            );
        }
        println!(
            "training        {} slopes {:?}, all threads: compiled once {:.3} s, three separate \
             runs {:.3} s ({:.2}x); J the mean of the separate J on {} of {} trees",
            TRAINING_SLOPES.len(),
            TRAINING_SLOPES,
            training.together_s,
            training.separate_s,
            training.separate_s / training.together_s,
            canonical.len() - training.mismatches,
            canonical.len()
        );
        if canonical.len() < LANES {
            println!(
                "note            {} trees fill less than one lane group of {LANES}: a group \
                 advances all {LANES} plants however few its trees, and a chunk of fewer than \
                 {MIN_LANE_TREES} trees runs in the scalar loop instead, so the lane rows gain \
                 little over the scalar ones here (and are noisy); compare paths on more trees",
                canonical.len()
            );
        }
        println!(
            "agreement       {}",
            if agree {
                "every path gave the same J, MSE, zero crossings and direction changes for \
                 every tree, and the JIT the interpreter's controller outputs (bitwise)"
            } else {
                "MISMATCH: the paths disagree"
            }
        );
        if !mismatches.is_empty() {
            println!("mismatched trees (sample order) {mismatches:?}");
        }
        if controllers.mismatches > 0 {
            println!(
                "controller outputs differ between interpreter and JIT on {} trees",
                controllers.mismatches
            );
        }
    }
    Ok(if agree {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The learning-trajectory slopes of the training measurement.
const TRAINING_SLOPES: [f64; 3] = [0.05, 0.1, 0.2];

/// Several training trajectories, simulated together and separately.
struct TrainingCosts {
    together_s: f64,
    separate_s: f64,
    /// Trees whose training outcome is not the mean of the separate ones.
    mismatches: usize,
}

fn training_costs(pool: &rayon::ThreadPool, trees: &[Tree]) -> anyhow::Result<TrainingCosts> {
    let mut servo = ServoParams {
        extra_trajectories: TRAINING_SLOPES[1..]
            .iter()
            .map(|&slope| gp::sim::params::TrajectoryParams {
                slope,
                ..Default::default()
            })
            .collect(),
        ..ServoParams::default()
    };
    servo.trajectory.slope = TRAINING_SLOPES[0];
    let scenarios = Scenario::training(&servo)?;
    let start = Instant::now();
    let together = pool.install(|| simulate_training_parallel(&scenarios, trees));
    let together_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let separate: Vec<Vec<Outcome>> = scenarios
        .iter()
        .map(|scn| pool.install(|| simulate_fastest_parallel(scn, trees)))
        .collect();
    let separate_s = start.elapsed().as_secs_f64();
    let mismatches = (0..trees.len())
        .filter(|&i| {
            let each: Vec<Outcome> = separate.iter().map(|o| o[i]).collect();
            Outcome::mean(&each).bits() != together[i].bits()
        })
        .count();
    Ok(TrainingCosts {
        together_s,
        separate_s,
        mismatches,
    })
}

/// The plant's own cost, without controllers.
struct PlantCosts {
    scalar_ns: f64,
    lanes_ns: f64,
}

/// Times the scalar plant and the lane plant under a force pattern that
/// sticks, breaks away and slides (ns per sub-step per simulated loop).
fn plant_costs(scn: &Scenario) -> PlantCosts {
    const CYCLES: usize = 20_000;
    let params = &scn.params().plant;
    let substeps = scn.params().clock.substeps;
    let force_at = |k: usize, lane: usize| ((k / 700 + lane) % 9) as f64 * 2.5 - 10.0;

    let start = Instant::now();
    let mut checksum = 0.0;
    for lane in 0..4 {
        let mut plant = Plant::new(params, scn.substep());
        for k in 0..CYCLES {
            plant.advance(force_at(k, lane), substeps);
        }
        checksum += plant.state.p;
    }
    let scalar_ns = start.elapsed().as_secs_f64() * 1e9 / (4 * CYCLES) as f64 / f64::from(substeps);

    let start = Instant::now();
    let mut plant = LanePlant::<LANES>::new(params, scn.substep());
    let mut force = [0.0; LANES];
    for k in 0..CYCLES {
        for (lane, f) in force.iter_mut().enumerate() {
            *f = force_at(k, lane);
        }
        plant.advance(&force, substeps);
    }
    checksum += plant.state.p.iter().sum::<f64>();
    let lanes_ns =
        start.elapsed().as_secs_f64() * 1e9 / (LANES * CYCLES) as f64 / f64::from(substeps);
    std::hint::black_box(checksum);
    PlantCosts {
        scalar_ns,
        lanes_ns,
    }
}

/// The vector instruction sets this CPU offers, as far as the kernels care.
fn cpu_features() -> Vec<&'static str> {
    let mut found = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            found.push("avx2");
        }
        if std::arch::is_x86_feature_detected!("fma") {
            found.push("fma");
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            found.push("avx512f");
        }
    }
    if found.is_empty() {
        found.push("baseline");
    }
    found
}
