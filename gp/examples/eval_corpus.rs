//! Times the default evaluator on a corpus of trees, for profiling.
//!
//! Every repetition builds a fresh `SimEvaluator` (engine `jit`, cold fitness
//! cache) and evaluates every tree of the corpus, exactly as `evolve` does
//! one generation: simplification, pair compilation, lockstep simulation.
//! Meant to run under `perf record`, e.g. on the late-generation corpus:
//!
//! ```sh
//! cargo build --release -p gp --example eval_corpus
//! RAYON_NUM_THREADS=1 perf record target/release/examples/eval_corpus gp/bench/late.sexp 10
//! ```
//!
//! Prints evaluations per second and a checksum of the finite J (which must
//! not change when only speed changes).

use anyhow::Context;
use gp::engine::Evaluator;
use gp::eval::{Backend, SimEvaluator};
use gp::runs::config::RunConfig;
use gp::sim::Scenario;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .context("usage: eval_corpus CORPUS [REPETITIONS]")?;
    let repetitions: usize = match args.next() {
        Some(n) => n.parse().context("REPETITIONS must be a whole number")?,
        None => 3,
    };
    let source = std::fs::read_to_string(&path).with_context(|| format!("reading {path}"))?;
    let trees = source
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| codegen::parse(l).with_context(|| format!("{path}:{}", i + 1)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let refs: Vec<&codegen::Tree> = trees.iter().collect();
    let scenario = Scenario::new(&RunConfig::default().servo)?;
    let start = std::time::Instant::now();
    let mut checksum = 0.0;
    for _ in 0..repetitions {
        let evaluator = SimEvaluator::new(scenario.clone(), Backend::Jit);
        checksum += evaluator
            .evaluate(&refs)
            .iter()
            .filter(|j| j.is_finite())
            .sum::<f64>();
    }
    let seconds = start.elapsed().as_secs_f64();
    let evaluations = repetitions * trees.len();
    println!(
        "{evaluations} evaluations in {seconds:.3} s: {:.1} evaluations/s on {} threads (checksum of finite J {checksum:e})",
        evaluations as f64 / seconds,
        rayon::current_num_threads()
    );
    Ok(())
}
