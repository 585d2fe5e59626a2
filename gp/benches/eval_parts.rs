//! Criterion benchmarks of the parts one fitness evaluation is made of, for profiling.
//!
//! `servogp bench` measures whole evaluations and checks their results; this
//! suite isolates the pieces so that a change to one of them can be measured
//! on its own (`cargo bench -p gp`, or `cargo bench -p gp -- plant` for one
//! group):
//! - `plant`: one control period (N sub-steps) of the scalar plant and of the
//!   lockstep lane plant with each kernel this CPU supports;
//! - `jit_compile`: compiling [`LANES`] corpus trees into one JIT module;
//! - `controller`: one control cycle of a corpus tree, interpreted and compiled.
//!
//! The trees come from the committed benchmark corpus (`gp/bench/corpus.sexp`)
//! in their canonical form, as the GP evaluates them.

use std::hint::black_box;

use codegen::jit::JitBatch;
use codegen::{Controller, Interpreter, Signals, Tree};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use gp::eval::fitness_tree;
use gp::sim::closed_loop::LANES;
use gp::sim::params::ServoParams;
use gp::sim::plant::Plant;
use gp::sim::plant::{Kernel, LanePlant};

const CORPUS: &str = include_str!("../bench/corpus.sexp");

/// The canonical forms of the corpus trees, in corpus order.
fn corpus() -> Vec<Tree> {
    CORPUS
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| fitness_tree(&codegen::parse(l).expect("the corpus parses")))
        .collect()
}

/// A force that sticks, breaks away and slides, varying with the cycle and the lane.
fn force_at(cycle: usize, lane: usize) -> f64 {
    ((cycle / 7 + lane) % 9) as f64 * 2.5 - 10.0
}

fn plant(c: &mut Criterion) {
    let params = ServoParams::default();
    let substeps = params.clock.substeps;
    let step = params.clock.control_period / f64::from(substeps);
    let mut group = c.benchmark_group("plant");
    group.throughput(Throughput::Elements(u64::from(substeps)));
    group.bench_function("scalar", |b| {
        let mut plant = Plant::new(&params.plant, step);
        let mut cycle = 0;
        b.iter(|| {
            cycle += 1;
            plant.advance(black_box(force_at(cycle, 0)), substeps);
        });
        black_box(plant.state);
    });
    let mut kernels = vec![Kernel::Baseline];
    match Kernel::detect() {
        Kernel::Avx512 => kernels.extend([Kernel::Avx2, Kernel::Avx512]),
        Kernel::Avx2 => kernels.push(Kernel::Avx2),
        Kernel::Baseline => {}
    }
    group.throughput(Throughput::Elements(u64::from(substeps) * LANES as u64));
    for kernel in kernels {
        group.bench_function(format!("lanes_{LANES}_{}", kernel.name()), |b| {
            let mut plant = LanePlant::<LANES>::with_kernel(&params.plant, step, kernel);
            let mut force = [0.0; LANES];
            let mut cycle = 0;
            b.iter(|| {
                cycle += 1;
                for (lane, f) in force.iter_mut().enumerate() {
                    *f = force_at(cycle, lane);
                }
                plant.advance(black_box(&force), substeps);
            });
            black_box(plant.state.p);
        });
    }
    group.finish();
}

fn jit_compile(c: &mut Criterion) {
    let trees = corpus();
    // The first chunk is generation 0 of the corpus, the last generation 100 (larger trees).
    let chunks = [
        ("early", &trees[..LANES]),
        ("late", &trees[trees.len() - LANES..]),
    ];
    let mut group = c.benchmark_group("jit_compile");
    group.sample_size(20);
    for (name, chunk) in chunks {
        let refs: Vec<&Tree> = chunk.iter().collect();
        let nodes: usize = chunk.iter().map(Tree::len).sum();
        group.throughput(Throughput::Elements(nodes as u64));
        group.bench_function(format!("{LANES}_trees_{name}_{nodes}_nodes"), |b| {
            b.iter(|| JitBatch::compile(black_box(&refs)).expect("corpus trees compile"));
        });
    }
    group.finish();
}

fn controller(c: &mut Criterion) {
    let trees = corpus();
    // A tree of median size and the largest one, over 1024 cycles of smooth inputs.
    let mut by_size: Vec<&Tree> = trees.iter().collect();
    by_size.sort_by_key(|t| t.len());
    let picks = [
        ("median", by_size[by_size.len() / 2]),
        ("largest", by_size[by_size.len() - 1]),
    ];
    let inputs: Vec<Signals> = (0..1024)
        .map(|k| {
            let t = k as f64 * 1e-3;
            Signals {
                r: 0.1 * t,
                c: (t * 7.0).sin(),
                p: 0.1 * t - 1e-3 * (t * 3.0).cos(),
                v: 0.1 + 0.05 * (t * 5.0).sin(),
                a: (t * 11.0).cos(),
            }
        })
        .collect();
    let mut group = c.benchmark_group("controller");
    group.throughput(Throughput::Elements(inputs.len() as u64));
    for (name, tree) in picks {
        let label = format!("{name}_{}_nodes", tree.len());
        group.bench_function(format!("interp_{label}"), |b| {
            b.iter_batched_ref(
                || Interpreter::new(tree),
                |ctrl| inputs.iter().map(|s| ctrl.step(s)).sum::<f64>(),
                BatchSize::SmallInput,
            );
        });
        let batch = JitBatch::compile(&[tree]).expect("corpus trees compile");
        let f = batch.function(0);
        group.bench_function(format!("jit_{label}"), |b| {
            b.iter_batched_ref(
                || f.controller(),
                |ctrl| inputs.iter().map(|s| ctrl.step(s)).sum::<f64>(),
                BatchSize::SmallInput,
            );
        });
    }
    group.finish();
}

criterion_group!(benches, plant, jit_compile, controller);
criterion_main!(benches);
