//! The [`Engine`]: a seeded run, stepped one generation at a time, and the
//! trait through which it reports progress ([`Observer`]); fitness comes
//! through [`Evaluator`].

use codegen::Tree;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::breed::OperatorChoice;
use super::build::{Primitives, initial_trees};
use super::evaluator::{Evaluator, evaluate_checked, sanitize};
use super::hall_of_fame::HallOfFame;
use super::individual::{EngineRng, Individual};
use super::islands::{IslandRecord, best_indices, next_generation, update_records};
use super::params::{GpParamError, GpParams};
use super::stats::{GenerationStats, best_index, generation_stats};
use super::tuning::{TuneSettings, tune_constants};
use rand::RngExt;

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
    /// Each island's record, with more than one island (else empty).
    pub(super) islands: Vec<IslandRecord>,
    /// Closed-loop evaluations spent on constant tuning (not in `evaluations`).
    pub(super) tuning_evaluations: u64,
}

/// What one generation's tuning did.
#[derive(Debug, Default)]
struct TuningCounts {
    tuned: usize,
    evaluations: u64,
    /// The individuals whose tree tuning changed.
    changed: Vec<usize>,
}

/// An ideal J (the run may stop).
fn is_ideal(j: f64) -> bool {
    j <= 0.0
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
            islands: if params.islands > 1 {
                vec![IslandRecord::fresh(); params.islands]
            } else {
                Vec::new()
            },
            tuning_evaluations: 0,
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
            self.initial_generation()
        } else {
            let next = next_generation(
                &self.population,
                self.generation,
                &mut self.islands,
                &self.params,
                &self.primitives,
                &self.operators,
                &mut self.rng,
            );
            (next.individuals, next.to_evaluate)
        };
        let evaluations = evaluate(&mut population, &to_evaluate, evaluator);
        self.evaluations += evaluations;
        let tuning = if self.params.tunes_after(self.generation) {
            self.tune(&mut population, &to_evaluate, evaluator)
        } else {
            TuningCounts::default()
        };
        self.tuning_evaluations += tuning.evaluations;
        if self.hall_of_fame.is_some() {
            self.offer_to_hall_of_fame(&population, &to_evaluate, &tuning.changed, evaluator);
        }
        if !self.islands.is_empty() {
            update_records(&mut self.islands, &self.params.island_ranges(), &population);
        }

        let generation_best = &population[best_index(&population)];
        if self
            .best
            .as_ref()
            .is_none_or(|(best, _)| generation_best.fitness < best.fitness)
        {
            self.best = Some((generation_best.clone(), self.generation));
        }
        let mut stats = generation_stats(self.generation, &population, evaluations);
        stats.tuned = tuning.tuned;
        stats.tuning_evaluations = tuning.evaluations;
        self.population = population;
        self.generation += 1;
        self.stats.push(stats);
        self.finished = self.generation >= self.params.generations || self.stopped_on_ideal();
        let best = &self.best.as_ref().expect("set above").0;
        observer.generation(self.stats.last().expect("pushed above"), best);
        !self.finished
    }

    /// Generation 0: ramped half-and-half trees, the first replaced by the
    /// seeds (so the random ones are those of an unseeded run); all to evaluate.
    fn initial_generation(&mut self) -> (Vec<Individual>, Vec<usize>) {
        let mut trees = initial_trees(&self.params, &self.primitives, &mut self.rng);
        for (slot, seed) in trees.iter_mut().zip(self.params.seed_trees()) {
            *slot = seed;
        }
        let all = (0..trees.len()).collect();
        let population = trees
            .into_iter()
            .map(|tree| Individual {
                tree,
                fitness: f64::INFINITY,
            })
            .collect();
        (population, all)
    }

    /// Tunes the constants of the generation's best `tune_best` distinct
    /// trees and of each other newly evaluated one with probability
    /// `tune_share` (drawn in population order), writing improvements back
    /// into the population (Lamarckian).
    fn tune(
        &mut self,
        population: &mut [Individual],
        evaluated: &[usize],
        evaluator: &dyn Evaluator,
    ) -> TuningCounts {
        let mut chosen: Vec<usize> = Vec::new();
        for i in best_indices(population, population.len()) {
            if chosen.len() >= self.params.tune_best || !population[i].fitness.is_finite() {
                break;
            }
            if !chosen
                .iter()
                .any(|&c| population[c].tree == population[i].tree)
            {
                chosen.push(i);
            }
        }
        if self.params.tune_share > 0.0 {
            for &i in evaluated {
                let drawn = self.rng.random::<f64>() < self.params.tune_share;
                if drawn && population[i].fitness.is_finite() && !chosen.contains(&i) {
                    chosen.push(i);
                }
            }
        }
        let starts: Vec<(Tree, f64)> = chosen
            .iter()
            .map(|&i| {
                (
                    evaluator.tuning_form(&population[i].tree),
                    population[i].fitness,
                )
            })
            .collect();
        let settings = TuneSettings {
            evaluations: self.params.tune_evaluations,
            max_constants: self.params.tune_max_constants,
            damping: self.params.tune_damping,
        };
        let results = tune_constants(evaluator, &starts, &settings, &mut |_| {});
        let mut counts = TuningCounts {
            tuned: chosen.len(),
            ..TuningCounts::default()
        };
        for (&i, tuned) in chosen.iter().zip(results) {
            counts.evaluations += tuned.evaluations;
            if tuned.improved {
                population[i] = Individual {
                    tree: tuned.tree,
                    fitness: sanitize(tuned.fitness),
                };
                counts.changed.push(i);
            }
        }
        counts
    }

    /// Offers the newly evaluated and the tuned individuals (distinct trees,
    /// finite J, in population order) to the hall of fame.
    fn offer_to_hall_of_fame(
        &mut self,
        population: &[Individual],
        evaluated: &[usize],
        tuned: &[usize],
        evaluator: &dyn Evaluator,
    ) {
        let mut candidates: Vec<usize> = evaluated.iter().chain(tuned).copied().collect();
        candidates.sort_unstable();
        candidates.dedup();
        let mut seen = std::collections::HashSet::new();
        candidates
            .retain(|&i| population[i].fitness.is_finite() && seen.insert(&population[i].tree));
        let trees: Vec<&Tree> = candidates.iter().map(|&i| &population[i].tree).collect();
        let complexity = evaluator.complexity(&trees);
        let front = self
            .hall_of_fame
            .as_mut()
            .expect("called with a hall of fame");
        for (&i, nodes) in candidates.iter().zip(complexity) {
            let ind = &population[i];
            front.offer(&ind.tree, ind.fitness, nodes, self.generation);
        }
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

    /// Closed-loop evaluations spent on constant tuning so far (not counted
    /// in [`Engine::evaluations`]).
    pub fn tuning_evaluations(&self) -> u64 {
        self.tuning_evaluations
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
        self.finished = self.generation >= self.params.generations || self.stopped_on_ideal();
        Ok(())
    }

    /// Whether the run stopped because its last generation's best was ideal
    /// under `stop_on_ideal`: the one statement of the rule, for the engine
    /// and for whoever would continue the run.
    pub fn stopped_on_ideal(&self) -> bool {
        self.params.stop_on_ideal && self.stats.last().is_some_and(|s| is_ideal(s.best_j))
    }
}

/// Evaluates the listed individuals in one batch and stores their fitness;
/// returns how many were evaluated.
fn evaluate(population: &mut [Individual], indices: &[usize], evaluator: &dyn Evaluator) -> u64 {
    if indices.is_empty() {
        return 0;
    }
    let trees: Vec<&Tree> = indices.iter().map(|&i| &population[i].tree).collect();
    let fitness = evaluate_checked(evaluator, &trees);
    for (&i, j) in indices.iter().zip(fitness) {
        population[i].fitness = j;
    }
    indices.len() as u64
}
