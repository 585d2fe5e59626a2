//! Whole-run properties of the GP engine through its public API, with cheap
//! fake evaluators instead of the servo simulation: depth limits under
//! breeding pressure, evaluation counting, early stopping, thread-count
//! independence and checkpoint round trips.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use codegen::Tree;

use crate::fake_fitness::hashed_fitness;
use gp::engine::{
    Engine, Evaluator, GenerationStats, GpParams, Individual, NoObserver, Observer, RunSummary,
};
use rayon::prelude::*;

/// Hash-derived J evaluated in parallel with rayon, counting trees.
#[derive(Default)]
struct HashEvaluator {
    trees: AtomicU64,
    calls: AtomicU64,
}

impl Evaluator for HashEvaluator {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.trees.fetch_add(trees.len() as u64, Ordering::Relaxed);
        trees.par_iter().map(|t| hashed_fitness(t)).collect()
    }
}

/// Rewards size (J = 1/size) so that trees bloat against the depth limit.
struct BloatEvaluator;

impl Evaluator for BloatEvaluator {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        trees.iter().map(|t| 1.0 / t.len() as f64).collect()
    }
}

fn small_params() -> GpParams {
    GpParams {
        population: 200,
        generations: 30,
        ..GpParams::default()
    }
}

#[test]
fn depth_limits_hold_under_bloat_pressure() {
    for max_depth in [8, 17] {
        let params = GpParams {
            max_depth,
            stop_on_ideal: false,
            generations: 40,
            ..small_params()
        };
        let mut engine = Engine::new(params, 1).unwrap();
        let mut deepest = 0;
        while engine.step(&BloatEvaluator, &mut NoObserver) {
            for ind in engine.population() {
                assert!(ind.tree.depth() <= max_depth, "depth {}", ind.tree.depth());
                deepest = deepest.max(ind.tree.depth());
            }
        }
        assert_eq!(
            deepest, max_depth,
            "bloat should reach the limit {max_depth}"
        );
    }
}

#[test]
fn initial_population_respects_init_depths() {
    let mut engine = Engine::new(small_params(), 2).unwrap();
    engine.step(&HashEvaluator::default(), &mut NoObserver);
    assert_eq!(engine.population().len(), 200);
    let depths: Vec<usize> = engine.population().iter().map(|i| i.tree.depth()).collect();
    // GROW may stop at a lone terminal (depth 1); nothing exceeds 6.
    assert!(depths.iter().all(|&d| (1..=6).contains(&d)));
    assert!(depths.contains(&6));
}

#[test]
fn only_changed_individuals_are_evaluated() {
    let evaluator = HashEvaluator::default();
    let mut engine = Engine::new(small_params(), 3).unwrap();
    engine.step(&evaluator, &mut NoObserver);
    assert_eq!(
        engine.evaluations(),
        200,
        "generation 0 is evaluated in full"
    );
    while engine.step(&evaluator, &mut NoObserver) {
        let last = engine.stats().last().unwrap();
        assert!(last.evaluations > 0 && last.evaluations < 200, "{last:?}");
        // Every stored fitness, inherited or new, is the tree's own.
        for ind in engine.population() {
            assert_eq!(ind.fitness.to_bits(), hashed_fitness(&ind.tree).to_bits());
        }
    }
    let per_generation: u64 = engine.stats().iter().map(|s| s.evaluations).sum();
    assert_eq!(engine.evaluations(), per_generation);
    assert_eq!(evaluator.trees.load(Ordering::Relaxed), per_generation);
    assert_eq!(
        evaluator.calls.load(Ordering::Relaxed),
        engine.generation() as u64
    );

    // Reproduction only: nothing changes after generation 0.
    let params = GpParams {
        reproduction_prob: 1.0,
        crossover_prob: 0.0,
        mutation_prob: 0.0,
        generations: 5,
        ..small_params()
    };
    let evaluator = HashEvaluator::default();
    let summary = Engine::new(params, 4)
        .unwrap()
        .run(&evaluator, &mut NoObserver);
    assert_eq!(summary.evaluations, 200);
    assert_eq!(evaluator.trees.load(Ordering::Relaxed), 200);
    assert_eq!(
        evaluator.calls.load(Ordering::Relaxed),
        1,
        "empty batches are not sent"
    );
}

/// J = 0 for any tree of depth ≥ 9, which generation 0 (depth ≤ 6) lacks.
struct DeepIsIdeal;

impl Evaluator for DeepIsIdeal {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        trees
            .iter()
            .map(|t| {
                if t.depth() >= 9 {
                    0.0
                } else {
                    1.0 / t.len() as f64
                }
            })
            .collect()
    }
}

#[test]
fn run_stops_after_the_generation_that_finds_an_ideal() {
    let params = GpParams {
        generations: 50,
        ..small_params()
    };
    let mut engine = Engine::new(params.clone(), 5).unwrap();
    let summary = engine.run(&DeepIsIdeal, &mut NoObserver);
    assert!(summary.ideal_found);
    assert_eq!(summary.best.fitness, 0.0);
    assert!(
        summary.generations > 1 && summary.generations < 50,
        "{}",
        summary.generations
    );
    assert_eq!(summary.best_generation, summary.generations - 1);
    assert_eq!(summary.stats.len(), summary.generations);
    assert!(
        summary.stats[..summary.generations - 1]
            .iter()
            .all(|s| s.best_j > 0.0)
    );
    assert!(engine.is_finished());
    let before = engine.evaluations();
    assert!(
        !engine.step(&DeepIsIdeal, &mut NoObserver),
        "a finished run stays finished"
    );
    assert_eq!(engine.evaluations(), before);

    let keep_going = GpParams {
        stop_on_ideal: false,
        ..params
    };
    let summary = Engine::new(keep_going, 5)
        .unwrap()
        .run(&DeepIsIdeal, &mut NoObserver);
    assert_eq!(summary.generations, 50);
    assert!(summary.ideal_found);
}

/// Records what the observer sees.
#[derive(Default)]
struct Recorder {
    stats: Vec<GenerationStats>,
    best: Vec<f64>,
}

impl Observer for Recorder {
    fn generation(&mut self, stats: &GenerationStats, best_of_run: &Individual) {
        self.stats.push(stats.clone());
        self.best.push(best_of_run.fitness);
    }
}

#[test]
fn best_of_run_is_monotone_and_matches_the_generations() {
    let mut recorder = Recorder::default();
    let summary = Engine::new(small_params(), 6)
        .unwrap()
        .run(&HashEvaluator::default(), &mut recorder);
    assert_eq!(recorder.stats, summary.stats);
    assert!(recorder.best.windows(2).all(|w| w[1] <= w[0]));
    let best_gen = &summary.stats[summary.best_generation];
    assert_eq!(best_gen.best_j, summary.best.fitness);
    // Strictly better only: no earlier generation reached the same J.
    assert!(
        summary.stats[..summary.best_generation]
            .iter()
            .all(|s| s.best_j > summary.best.fitness)
    );
    assert_eq!(summary.best.fitness, hashed_fitness(&summary.best.tree));
    assert!(summary.stats.iter().any(|s| s.invalid > 0));
    assert!(summary.stats.iter().all(|s| s.mean_j.is_finite()));
}

fn run_in_pool(threads: usize, seed: u64) -> RunSummary {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        Engine::new(small_params(), seed)
            .unwrap()
            .run(&HashEvaluator::default(), &mut NoObserver)
    })
}

#[test]
fn same_seed_same_run_whatever_the_thread_count() {
    let one = run_in_pool(1, 7);
    let two = run_in_pool(2, 7);
    assert_eq!(one, two);
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
    let other_seed = run_in_pool(2, 8);
    assert_ne!(one.stats, other_seed.stats, "the seed must matter");
}

#[test]
fn checkpoint_round_trip_continues_bit_identically() {
    let evaluator = HashEvaluator::default();
    let uninterrupted = Engine::new(small_params(), 9)
        .unwrap()
        .run(&evaluator, &mut NoObserver);

    let mut engine = Engine::new(small_params(), 9).unwrap();
    // A snapshot before the first step works too.
    let fresh: Engine = serde_json::from_str(&serde_json::to_string(&engine).unwrap()).unwrap();
    assert_eq!(fresh.generation(), 0);
    for _ in 0..12 {
        engine.step(&evaluator, &mut NoObserver);
    }
    let json = serde_json::to_string(&engine).unwrap();
    let mut resumed: Engine = serde_json::from_str(&json).unwrap();
    assert_eq!(resumed.generation(), 12);
    assert_eq!(resumed.population(), engine.population());
    // Fitness survives bit for bit, +∞ included.
    assert!(resumed.population().iter().any(|i| i.fitness.is_infinite()));
    let summary = resumed.run(&evaluator, &mut NoObserver);
    assert_eq!(summary, uninterrupted);
    assert_eq!(
        serde_json::to_string(&summary).unwrap(),
        serde_json::to_string(&uninterrupted).unwrap()
    );
}

#[test]
fn damaged_checkpoints_are_errors() {
    let evaluator = HashEvaluator::default();
    let mut engine = Engine::new(small_params(), 10).unwrap();
    engine.step(&evaluator, &mut NoObserver);
    engine.step(&evaluator, &mut NoObserver);
    let mut value: serde_json::Value = serde_json::to_value(&engine).unwrap();
    value["population"].as_array_mut().unwrap().pop();
    let err = serde_json::from_value::<Engine>(value)
        .unwrap_err()
        .to_string();
    assert!(err.contains("holds 199 individuals, expected 200"), "{err}");

    let mut value: serde_json::Value = serde_json::to_value(&engine).unwrap();
    value["params"]["population"] = 1.into();
    let err = serde_json::from_value::<Engine>(value)
        .unwrap_err()
        .to_string();
    assert!(err.contains("gp.population must be at least 2"), "{err}");
}

#[test]
fn readable_records_survive_json_with_invalid_fitness() {
    let ind = Individual {
        tree: codegen::parse("(+ R (* 27 (- R P)))").unwrap(),
        fitness: f64::INFINITY,
    };
    let json = serde_json::to_string(&ind).unwrap();
    assert!(json.contains("null"), "{json}");
    assert_eq!(serde_json::from_str::<Individual>(&json).unwrap(), ind);
}

/// An evaluator returning NaN and −∞, which the engine must treat as +∞.
struct Broken;

impl Evaluator for Broken {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        (0..trees.len())
            .map(|i| match i % 3 {
                0 => f64::NAN,
                1 => f64::NEG_INFINITY,
                _ => 1.0 + i as f64,
            })
            .collect()
    }
}

#[test]
fn nan_and_negative_infinity_count_as_invalid() {
    let params = GpParams {
        generations: 2,
        ..small_params()
    };
    let mut engine = Engine::new(params, 11).unwrap();
    let seen = Mutex::new(Vec::new());
    struct Collect<'a>(&'a Mutex<Vec<GenerationStats>>);
    impl Observer for Collect<'_> {
        fn generation(&mut self, stats: &GenerationStats, _: &Individual) {
            self.0.lock().unwrap().push(stats.clone());
        }
    }
    engine.run(&Broken, &mut Collect(&seen));
    let first = &seen.lock().unwrap()[0];
    assert_eq!(
        first.invalid, 134,
        "two thirds of 200 (indices 0 and 1 mod 3)"
    );
    assert_eq!(first.best_j, 3.0);
    assert!(engine.population().iter().all(|i| i.fitness > 0.0));
}

/// Mean tree size of the last generation, averaged over three seeds.
fn final_mean_size(params: &GpParams) -> f64 {
    (1..=3)
        .map(|seed| {
            let summary = Engine::new(params.clone(), seed)
                .unwrap()
                .run(&HashEvaluator::default(), &mut NoObserver);
            summary.stats.last().unwrap().mean_size
        })
        .sum::<f64>()
        / 3.0
}

#[test]
fn parsimony_pressure_keeps_trees_smaller() {
    use gp::engine::Parsimony;
    let with = |parsimony| GpParams {
        parsimony,
        ..small_params()
    };
    let none = final_mean_size(&with(Parsimony::None));
    let double = final_mean_size(&with(Parsimony::DoubleTournament));
    let lexicographic = final_mean_size(&with(Parsimony::Lexicographic));
    // J is nearly always distinct here, so the lexicographic tie-break
    // rarely applies: it may not differ much from plain selection, but the
    // double tournament's size contest bites every time.
    assert!(
        double < 0.8 * none,
        "double tournament {double} vs none {none}"
    );
    assert!(
        lexicographic <= none * 1.2,
        "lexicographic {lexicographic} vs none {none}"
    );
    // Thread count and checkpoints do not change a parsimony run either.
    let params = with(Parsimony::DoubleTournament);
    let in_pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                Engine::new(params.clone(), 4)
                    .unwrap()
                    .run(&HashEvaluator::default(), &mut NoObserver)
            })
    };
    let one = in_pool(1);
    assert_eq!(one, in_pool(2));
    let mut engine = Engine::new(params.clone(), 4).unwrap();
    for _ in 0..7 {
        engine.step(&HashEvaluator::default(), &mut NoObserver);
    }
    let mut resumed: Engine =
        serde_json::from_str(&serde_json::to_string(&engine).unwrap()).unwrap();
    assert_eq!(resumed.run(&HashEvaluator::default(), &mut NoObserver), one);
}
