//! The [`Engine`]: a seeded run, stepped one generation at a time, and the
//! traits through which it meets the rest of the system ([`Evaluator`] for
//! fitness, [`Observer`] for progress).

use codegen::Tree;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::breed::{OperatorChoice, breed};
use super::build::{Primitives, initial_trees};
use super::hall_of_fame::HallOfFame;
use super::individual::{EngineRng, Individual};
use super::params::{GpParamError, GpParams};
use super::stats::{GenerationStats, best_index, generation_stats};

/// Computes the fitness J of trees (lower is better, 0 ideal, +∞ worst).
pub trait Evaluator: Sync {
    /// Fitness of each tree, in order. Must be a pure function of the tree,
    /// so results never depend on threads or batch composition. NaN and −∞
    /// are treated as +∞.
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64>;

    /// The complexity of each tree, the hall of fame's second objective
    /// (docs/model.md §13.6). Default: its nodes.
    fn complexity(&self, trees: &[&Tree]) -> Vec<usize> {
        trees.iter().map(|t| t.len()).collect()
    }

    /// The tree whose numeric constants constant tuning changes in place of
    /// `tree` (docs/model.md §13.1); its J under [`Evaluator::evaluate`] is
    /// what tuning lowers. Default: `tree` itself.
    fn tuning_form(&self, tree: &Tree) -> Tree {
        tree.clone()
    }
}

/// Receives per-generation progress.
pub trait Observer {
    /// Called once before stepping starts: `done` generations are already
    /// evaluated (more than 0 for a resumed run) of `total`.
    fn started(&mut self, done: usize, total: usize) {
        let _ = (done, total);
    }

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
#[derive(Clone, Debug)]
pub struct Engine {
    pub(super) params: GpParams,
    pub(super) primitives: Primitives,
    pub(super) operators: OperatorChoice,
    pub(super) rng: EngineRng,
    /// The last evaluated generation (empty before the first step).
    pub(super) population: Vec<Individual>,
    /// Generations evaluated so far, i.e. the index of the next one.
    pub(super) generation: usize,
    /// Best of run and the generation it was found in.
    pub(super) best: Option<(Individual, usize)>,
    pub(super) stats: Vec<GenerationStats>,
    pub(super) evaluations: u64,
    pub(super) finished: bool,
    /// The Pareto front of the run, when `gp.hall_of_fame` is on.
    pub(super) hall_of_fame: Option<HallOfFame>,
}

/// An ideal J (the run may stop).
fn is_ideal(j: f64) -> bool {
    j <= 0.0
}

/// A fitness as the engine stores it: NaN and −∞ become +∞ (invalid).
pub(super) fn sanitize(j: f64) -> f64 {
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

    pub(super) fn from_parts(params: GpParams, rng: EngineRng) -> Result<Engine, GpParamError> {
        params.validate()?;
        Ok(Engine {
            hall_of_fame: params.hall_of_fame.then(HallOfFame::new),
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

    /// The Pareto front of (J, complexity) so far, when `gp.hall_of_fame` is on.
    pub fn hall_of_fame(&self) -> Option<&HallOfFame> {
        self.hall_of_fame.as_ref()
    }

    /// Trees evaluated so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The run's parameters.
    pub fn params(&self) -> &GpParams {
        &self.params
    }

    /// Lets the run go on until `generations` generations are evaluated in
    /// all. A finished run becomes unfinished again, unless it stopped on an
    /// ideal individual; the generations to come are those a run configured
    /// with `generations` from the start would evaluate.
    pub fn extend_generations(&mut self, generations: usize) -> Result<(), GpParamError> {
        let params = GpParams {
            generations: generations.max(self.generation),
            ..self.params.clone()
        };
        params.validate()?;
        self.params = params;
        let ideal_stop =
            self.params.stop_on_ideal && self.stats.last().is_some_and(|s| is_ideal(s.best_j));
        self.finished = self.generation >= self.params.generations || ideal_stop;
        Ok(())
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
