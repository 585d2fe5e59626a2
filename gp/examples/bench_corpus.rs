//! Writes the fixed tree corpus of `servogp bench` (`gp/bench/corpus.sexp`).
//!
//! The corpus must be committed and never regenerated silently, so that
//! benchmark figures from different commits measure the same work. It holds
//! every fifth individual of generations 0 and 100 of the NA02 run with seed 1
//! (population 1000), one s-expression per line, generation 0 first, so it
//! mixes the small random trees of the start with the grown trees of a run in
//! progress. Run: `cargo run --release -p gp --example bench_corpus [OUT]`.

use std::io::Write;

use gp::config::RunConfig;
use gp::engine::{Engine, NoObserver};
use gp::evaluate::{EvalEngine, SimEvaluator};
use gp::sim::Scenario;

/// Generations whose populations are sampled.
const GENERATIONS: [usize; 2] = [0, 100];
/// Every how many individuals one is kept.
const STRIDE: usize = 5;

fn main() -> anyhow::Result<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "gp/bench/corpus.sexp".to_string());
    let config = RunConfig::default();
    let evaluator = SimEvaluator::new(Scenario::new(&config.servo)?, EvalEngine::Jit);
    let mut engine = Engine::new(config.gp.clone(), 1)?;
    let mut lines = Vec::new();
    let last = *GENERATIONS.iter().max().expect("non-empty");
    for generation in 0..=last {
        engine.step(&evaluator, &mut NoObserver);
        if GENERATIONS.contains(&generation) {
            for individual in engine.population().iter().step_by(STRIDE) {
                lines.push(individual.tree.to_string());
            }
            eprintln!("generation {generation}: {} trees so far", lines.len());
        }
    }
    let mut file = std::io::BufWriter::new(std::fs::File::create(&out)?);
    for line in &lines {
        writeln!(file, "{line}")?;
    }
    file.flush()?;
    eprintln!("wrote {} trees to {out}", lines.len());
    Ok(())
}
