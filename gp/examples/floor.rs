//! The floor of the compiled controller on a corpus (docs/perf.md).
//!
//! First the cost of each kind of operation in isolation on this CPU
//! (latency: a chain of dependent operations; throughput: eight independent
//! chains), then, for the pair functions the evaluator compiles from the
//! corpus (canonical trees, consecutive pairs in chunks of 32, the chunk's
//! open-loop subtrees read from the row), the operations of each kind per
//! control cycle and the latency-weighted dependency depth, with the time a
//! perfect scalar code would need per tree evaluation. Run with
//!
//! ```sh
//! cargo run --release -p gp --example floor -- gp/bench/late.sexp
//! ```

use std::hint::black_box;
use std::time::Instant;

use anyhow::Context;
use codegen::jit::{Latencies, census_pairs};
use codegen::lang::{ops, sine};
use gp::eval::evaluator::fitness_tree;
use gp::eval::open_loop::{OpenLoopColumns, OpenLoopStore};
use gp::sim::Scenario;
use gp::sim::closed_loop::LANES;
use gp::sim::params::ServoParams;

const N: usize = 4_000_000;

/// ns per call of `f` over `N` steps: (one chain, eight chains side by side).
fn costs<F: Fn(f64) -> f64>(f: F) -> (f64, f64) {
    let start = Instant::now();
    let mut x = black_box(0.3);
    for _ in 0..N {
        x = f(x);
    }
    black_box(x);
    let latency = start.elapsed().as_secs_f64() / N as f64 * 1e9;
    let start = Instant::now();
    let mut xs = black_box([0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]);
    for _ in 0..N / 8 {
        xs = xs.map(&f);
    }
    black_box(xs);
    let throughput = start.elapsed().as_secs_f64() / N as f64 * 1e9;
    (latency, throughput)
}

fn main() -> anyhow::Result<()> {
    let path = std::env::args().nth(1).context("usage: floor CORPUS")?;
    println!("kind                    latency ns  per op at 8 chains ns");
    // Each step keeps its argument in a range the operation sees in controllers.
    let kinds = [
        ("add", costs(|x| x + 1.000_000_1)),
        ("mul", costs(|x| x * 1.000_000_1)),
        ("protected div", costs(|x| ops::div(3.0, x))),
        (
            "if-else",
            costs(|x| ops::if_positive(x - 1.0, x * 0.5, x + 2.0)),
        ),
        ("libm sin, |x| < 2", costs(|x| ops::sin(x) + 1.0)),
        ("libm sin, |x| ~ 1e3", costs(|x| ops::sin(x) * 1e3)),
        ("port (sine.rs), |x| < 2", costs(|x| sine::sin(x) + 1.0)),
    ];
    let mut measured = Vec::new();
    let mut throughputs = Vec::new();
    for (name, (latency, throughput)) in kinds {
        println!("{name:<24}{latency:>10.2}{throughput:>23.2}");
        measured.push(latency);
        throughputs.push(throughput);
    }
    let latencies = Latencies {
        arithmetic: measured[0].max(measured[1]),
        division: measured[2],
        compare_select: measured[3],
        sine: measured[4],
        load: measured[0],
    };

    let source = std::fs::read_to_string(&path).with_context(|| format!("reading {path}"))?;
    let trees = source
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with(';'))
        .map(|l| codegen::parse(l).map(|t| fitness_tree(&t)))
        .collect::<Result<Vec<_>, _>>()?;
    let scenario = Scenario::new(&ServoParams::default())?;
    let store = OpenLoopStore::for_scenario(&scenario);
    let mut all = Vec::new();
    for chunk in trees.chunks(LANES) {
        let refs: Vec<&codegen::Tree> = chunk.iter().collect();
        let pairs: Vec<[&codegen::Tree; 2]> = (0..refs.len())
            .step_by(2)
            .map(|i| [refs[i], refs[(i + 1).min(refs.len() - 1)]])
            .collect();
        let columns = OpenLoopColumns::of(&refs, &store);
        all.extend(census_pairs(&pairs, &columns.subtrees(), &latencies)?);
    }
    let pairs = all.len() as f64;
    let mean = |f: &dyn Fn(&codegen::jit::Census) -> f64| all.iter().map(f).sum::<f64>() / pairs;
    let nodes: usize = trees.iter().map(|t| t.len()).sum();
    println!(
        "\n{} trees, {:.1} canonical nodes per tree, {} pair functions; per pair function and cycle:",
        trees.len(),
        nodes as f64 / trees.len() as f64,
        all.len()
    );
    let rows: [(&str, f64); 8] = [
        ("arithmetic (+ - *)", mean(&|c| c.arithmetic as f64)),
        ("protected divisions", mean(&|c| c.divisions as f64)),
        ("if-else", mean(&|c| c.if_else as f64)),
        ("sine calls", mean(&|c| c.sine_calls as f64)),
        ("delays (load + store)", mean(&|c| c.delays as f64)),
        ("open-loop reads", mean(&|c| c.open_loop_reads as f64)),
        ("inputs", mean(&|c| c.inputs as f64)),
        ("lane moves", mean(&|c| c.lane_moves as f64)),
    ];
    for (name, value) in rows {
        println!("  {name:<24}{value:>8.1}");
    }
    let depth = mean(&|c| c.critical_path);
    let sines_on_path = mean(&|c| c.sines_on_critical_path as f64);
    println!("  dependency depth        {depth:>8.1} ns ({sines_on_path:.1} sines on it)");
    // A perfect scalar code: every operation at its measured cost per op
    // with eight chains side by side, or the dependency depth, whichever
    // is longer; a pair function evaluates two trees.
    let t = &throughputs;
    let work = mean(&|c| {
        c.arithmetic as f64 * t[0].max(t[1])
            + c.divisions as f64 * t[2]
            + c.if_else as f64 * t[3]
            + c.sine_calls as f64 * t[4]
    });
    println!(
        "  perfect code: work {work:.1} ns, depth {depth:.1} ns: {:.1} ns per tree evaluation",
        work.max(depth) / 2.0
    );
    Ok(())
}
