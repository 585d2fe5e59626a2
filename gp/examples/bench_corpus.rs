//! Writes the fixed tree corpora of `servogp bench`.
//!
//! The corpora must be committed and never regenerated silently, so that
//! benchmark figures from different commits measure the same work. Both come
//! from the default run (NA02, seed 1, population 1000), one s-expression per
//! line:
//!
//! - `early` (the default), `gp/bench/corpus.sexp`: every fifth individual of
//!   generations 0 and 100, generation 0 first, so it mixes the small random
//!   trees of the start with the grown trees of a run in progress;
//! - `late`, `gp/bench/late.sexp`: every tenth individual of generation 450,
//!   the large trees where a full run spends most of its time.
//!
//! Run: `cargo run --release -p gp --example bench_corpus [early|late] [OUT]`.

use std::io::Write;

use anyhow::bail;
use gp::engine::{Engine, NoObserver};
use gp::eval::{Backend, SimEvaluator};
use gp::runs::config::RunConfig;
use gp::sim::Scenario;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "early".to_string());
    // (generations sampled, keep one individual in `stride`, default file)
    let (generations, stride, default_out): (&[usize], usize, &str) = match which.as_str() {
        "early" => (&[0, 100], 5, "gp/bench/corpus.sexp"),
        "late" => (&[450], 10, "gp/bench/late.sexp"),
        other => bail!("unknown corpus {other:?}: expected early or late"),
    };
    let out = args.next().unwrap_or_else(|| default_out.to_string());
    let config = RunConfig::default();
    let evaluator = SimEvaluator::new(Scenario::new(&config.servo)?, Backend::Jit);
    let mut engine = Engine::new(config.gp.clone(), 1)?;
    let mut lines = Vec::new();
    let last = *generations.iter().max().expect("non-empty");
    for generation in 0..=last {
        engine.step(&evaluator, &mut NoObserver);
        if generations.contains(&generation) {
            for individual in engine.population().iter().step_by(stride) {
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
