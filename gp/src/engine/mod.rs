//! The GP engine: ECJ's Koza process as the paper used it (SPEC §9).
//!
//! Owns the GP parameters, initialization, selection, breeding, the
//! per-generation statistics and the engine's serialized form; it must not
//! know the simulator, the controller back ends or Cranelift (fitness comes
//! only through the [`Evaluator`] trait), nor where runs are kept.
//!
//! An [`Engine`] owns the parameters, the one seeded RNG, the population and
//! the run's records. Each [`Engine::step`] initializes (generation 0) or
//! breeds one generation, hands the new and changed trees to an
//! [`Evaluator`] in one batch, and updates the statistics and the best of
//! run. All random draws happen sequentially here; the evaluator is the only
//! part that may run in parallel, and because fitness is a pure function of
//! the tree, a run is determined by its seed whatever the thread count.
//!
//! The engine is serializable, so that a checkpoint can be written mid-run
//! and resumed bit-identically.

mod breed;
pub mod build;
mod params;
pub mod select;
mod snapshot;
mod stats;

use codegen::Tree;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::json_float::null_as_infinity;

use breed::{OperatorChoice, breed};
use build::{Primitives, initial_trees};
use stats::{best_index, generation_stats};

pub use params::{GpParamError, GpParams};
pub use snapshot::SnapshotError;
pub use stats::GenerationStats;

/// The engine's random number generator.
pub type EngineRng = rand_xoshiro::Xoshiro256PlusPlus;

/// Computes the fitness J of trees (lower is better, 0 ideal, +∞ worst).
pub trait Evaluator: Sync {
    /// Fitness of each tree, in order. Must be a pure function of the tree,
    /// so results never depend on threads or batch composition. NaN and −∞
    /// are treated as +∞.
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64>;
}

/// A tree with its fitness J.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    /// The controller expression.
    pub tree: Tree,
    /// Its J; +∞ for an invalid controller (written as `null` in JSON).
    #[serde(deserialize_with = "null_as_infinity")]
    pub fitness: f64,
}

/// Receives per-generation progress.
pub trait Observer {
    /// Called after each evaluated generation with its statistics and the
    /// best individual of the run so far.
    fn generation(&mut self, stats: &GenerationStats, best_of_run: &Individual) {
        let _ = (stats, best_of_run);
    }
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// The outcome of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The best individual of the run (the earliest among equals).
    pub best: Individual,
    /// The generation in which `best` was found.
    pub best_generation: usize,
    /// Generations evaluated, counting generation 0.
    pub generations: usize,
    /// Trees evaluated over the whole run.
    pub evaluations: u64,
    /// Statistics of every evaluated generation.
    pub stats: Vec<GenerationStats>,
    /// Whether the best J is ideal (J ≤ 0; J = 0 for the squared error).
    pub ideal_found: bool,
}

/// A seeded GP run.
///
/// Serialization (for checkpoints) stores the parameters, the RNG state, the
/// population with its fitnesses, the records and the counters; fitness
/// values are stored as bit patterns so that a restored engine continues
/// exactly as the original would have.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(
    into = "snapshot::EngineSnapshot",
    try_from = "snapshot::EngineSnapshot"
)]
pub struct Engine {
    params: GpParams,
    primitives: Primitives,
    operators: OperatorChoice,
    rng: EngineRng,
    /// The last evaluated generation (empty before the first step).
    population: Vec<Individual>,
    /// Generations evaluated so far, i.e. the index of the next one.
    generation: usize,
    /// Best of run and the generation it was found in.
    best: Option<(Individual, usize)>,
    stats: Vec<GenerationStats>,
    evaluations: u64,
    finished: bool,
}

/// An ideal J (the run may stop).
fn is_ideal(j: f64) -> bool {
    j <= 0.0
}

/// A fitness as the engine stores it: NaN and −∞ become +∞ (invalid).
fn sanitize(j: f64) -> f64 {
    if j.is_nan() || j == f64::NEG_INFINITY {
        f64::INFINITY
    } else {
        j
    }
}

impl Engine {
    /// A run with validated `params`, its RNG seeded from `seed`.
    pub fn new(params: GpParams, seed: u64) -> Result<Engine, GpParamError> {
        Engine::from_parts(params, EngineRng::seed_from_u64(seed))
    }

    fn from_parts(params: GpParams, rng: EngineRng) -> Result<Engine, GpParamError> {
        params.validate()?;
        Ok(Engine {
            primitives: Primitives::new(&params),
            operators: OperatorChoice::new(&params),
            params,
            rng,
            population: Vec::new(),
            generation: 0,
            best: None,
            stats: Vec::new(),
            evaluations: 0,
            finished: false,
        })
    }

    /// Initializes (generation 0) or breeds, then evaluates one generation,
    /// updates the statistics and the best of run and tells `observer`.
    /// Returns false once the run is finished (the last generation is done
    /// or an ideal individual was found with `stop_on_ideal`); a finished
    /// engine does nothing.
    ///
    /// # Panics
    ///
    /// If the evaluator breaks its contract by returning a different number
    /// of fitnesses than trees.
    pub fn step(&mut self, evaluator: &dyn Evaluator, observer: &mut dyn Observer) -> bool {
        if self.finished {
            return false;
        }
        let (mut population, to_evaluate) = if self.generation == 0 {
            let trees = initial_trees(&self.params, &self.primitives, &mut self.rng);
            let all = (0..trees.len()).collect();
            let population = trees
                .into_iter()
                .map(|tree| Individual {
                    tree,
                    fitness: f64::INFINITY,
                })
                .collect();
            (population, all)
        } else {
            let bred = breed(
                &self.population,
                &self.params,
                &self.primitives,
                &self.operators,
                &mut self.rng,
            );
            (bred.individuals, bred.to_evaluate)
        };
        let evaluations = evaluate(&mut population, &to_evaluate, evaluator);
        self.evaluations += evaluations;

        let generation_best = &population[best_index(&population)];
        if self
            .best
            .as_ref()
            .is_none_or(|(best, _)| generation_best.fitness < best.fitness)
        {
            self.best = Some((generation_best.clone(), self.generation));
        }
        let stats = generation_stats(self.generation, &population, evaluations);
        self.population = population;
        self.generation += 1;
        self.finished = self.generation >= self.params.generations
            || (self.params.stop_on_ideal && is_ideal(stats.best_j));
        self.stats.push(stats);
        let best = &self.best.as_ref().expect("set above").0;
        observer.generation(self.stats.last().expect("pushed above"), best);
        !self.finished
    }

    /// Steps until the run is finished and summarizes it.
    pub fn run(&mut self, evaluator: &dyn Evaluator, observer: &mut dyn Observer) -> RunSummary {
        while self.step(evaluator, observer) {}
        self.summary()
            .expect("a finished run has evaluated at least one generation")
    }

    /// The summary of the generations evaluated so far; `None` before the
    /// first step.
    pub fn summary(&self) -> Option<RunSummary> {
        let (best, best_generation) = self.best.clone()?;
        Some(RunSummary {
            ideal_found: is_ideal(best.fitness),
            best,
            best_generation,
            generations: self.generation,
            evaluations: self.evaluations,
            stats: self.stats.clone(),
        })
    }

    /// True once no further generation will be evaluated.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Generations evaluated so far (the index of the next generation).
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The last evaluated generation (empty before the first step).
    pub fn population(&self) -> &[Individual] {
        &self.population
    }

    /// The best individual of the run and the generation it was found in.
    pub fn best(&self) -> Option<(&Individual, usize)> {
        self.best
            .as_ref()
            .map(|(ind, generation)| (ind, *generation))
    }

    /// Statistics of every evaluated generation.
    pub fn stats(&self) -> &[GenerationStats] {
        &self.stats
    }

    /// Trees evaluated so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The run's parameters.
    pub fn params(&self) -> &GpParams {
        &self.params
    }
}

/// Evaluates the listed individuals in one batch and stores their fitness;
/// returns how many were evaluated.
fn evaluate(population: &mut [Individual], indices: &[usize], evaluator: &dyn Evaluator) -> u64 {
    if indices.is_empty() {
        return 0;
    }
    let trees: Vec<&Tree> = indices.iter().map(|&i| &population[i].tree).collect();
    let fitness = evaluator.evaluate(&trees);
    assert_eq!(
        fitness.len(),
        trees.len(),
        "Evaluator::evaluate returned {} fitness values for {} trees",
        fitness.len(),
        trees.len()
    );
    for (&i, j) in indices.iter().zip(fitness) {
        population[i].fitness = sanitize(j);
    }
    indices.len() as u64
}
