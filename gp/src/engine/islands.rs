//! Breeding one generation with the search options beyond the paper
//! (docs/model.md §13): elites, islands with migration around a ring and
//! the restart of a stagnant island, and the nursery.
//!
//! With one island, no elites and no restart this is exactly the paper's
//! breeding ([`breed`] over the whole population, the same draws in the same
//! order). Otherwise each island is bred on its own, in island order, from
//! its own individuals: its elites first, then `size − elites` bred ones.
//! Migration follows ECJ's `InterPopulationExchange`: before breeding, each
//! island's best `migrants` are copied out; after every island is bred,
//! each island's emigrants replace distinct uniformly drawn individuals of
//! the next island around the ring, never its elites. A migrant keeps its
//! fitness (evaluation is a pure function of the tree), and a bred child it
//! replaces is never evaluated. With a nursery, island 0 is rebuilt from
//! random trees at a fixed interval and receives no migrants: the ring
//! becomes a chain that carries what a young population finds upward,
//! while nothing older can crowd it out (after Hornby's age layers).

use std::ops::Range;

use serde::{Deserialize, Serialize};

use super::breed::{OperatorChoice, breed};
use super::build::{Primitives, fresh_trees};
use super::individual::{EngineRng, Individual};
use super::params::GpParams;
use rand::RngExt;

/// What the engine remembers of an island between generations.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct IslandRecord {
    /// The island's best J since it was (re)started, as bits.
    pub(crate) best_j_bits: u64,
    /// Generations since that best last improved.
    pub(crate) stale: usize,
}

impl IslandRecord {
    /// The record of a fresh island.
    pub(crate) fn fresh() -> IslandRecord {
        IslandRecord {
            best_j_bits: f64::INFINITY.to_bits(),
            stale: 0,
        }
    }

    fn best_j(&self) -> f64 {
        f64::from_bits(self.best_j_bits)
    }
}

/// Updates each island's record after a generation is evaluated.
pub(crate) fn update_records(
    records: &mut [IslandRecord],
    ranges: &[Range<usize>],
    population: &[Individual],
) {
    for (record, range) in records.iter_mut().zip(ranges) {
        let best = population[range.clone()]
            .iter()
            .map(|ind| ind.fitness)
            .fold(f64::INFINITY, f64::min);
        if best < record.best_j() {
            record.best_j_bits = best.to_bits();
            record.stale = 0;
        } else {
            record.stale += 1;
        }
    }
}

/// The indices of the `n` best of `population`: lowest J first, the earlier
/// first among equals.
pub(crate) fn best_indices(population: &[Individual], n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..population.len()).collect();
    order.sort_by(|&a, &b| {
        population[a]
            .fitness
            .total_cmp(&population[b].fitness)
            .then(a.cmp(&b))
    });
    order.truncate(n);
    order
}

/// Whether the nursery (island 0) is rebuilt in generation `generation`.
fn nursery_restarts(params: &GpParams, generation: usize) -> bool {
    params.nursery_every > 0 && generation.is_multiple_of(params.nursery_every)
}

/// A bred generation before evaluation.
pub(crate) struct NextGeneration {
    pub(crate) individuals: Vec<Individual>,
    /// Indices of the individuals to evaluate.
    pub(crate) to_evaluate: Vec<usize>,
}

/// Breeds the generation with index `generation` (at least 1) from the
/// evaluated `population`; islands whose record says they stagnated are
/// restarted from fresh random trees and their records reset.
pub(crate) fn next_generation(
    population: &[Individual],
    generation: usize,
    records: &mut [IslandRecord],
    params: &GpParams,
    primitives: &Primitives,
    operators: &OperatorChoice,
    rng: &mut EngineRng,
) -> NextGeneration {
    let ranges = params.island_ranges();
    if ranges.len() == 1 && params.elites == 0 {
        // The paper's breeding, draw for draw.
        let bred = breed(
            population,
            params.population,
            params,
            primitives,
            operators,
            rng,
        );
        return NextGeneration {
            individuals: bred.individuals,
            to_evaluate: bred.to_evaluate,
        };
    }
    let migrating = ranges.len() > 1 && generation.is_multiple_of(params.migration_interval);
    let emigrants: Vec<Vec<Individual>> = if migrating {
        ranges
            .iter()
            .map(|range| {
                let island = &population[range.clone()];
                best_indices(island, params.migrants)
                    .into_iter()
                    .map(|i| island[i].clone())
                    .collect()
            })
            .collect()
    } else {
        Vec::new()
    };
    let mut individuals = Vec::with_capacity(params.population);
    let mut to_evaluate = Vec::new();
    for (island, range) in ranges.iter().enumerate() {
        let parents = &population[range.clone()];
        let stagnant = params.island_restart > 0
            && ranges.len() > 1
            && records[island].stale >= params.island_restart;
        let restart = stagnant || (island == 0 && nursery_restarts(params, generation));
        if restart {
            records[island] = IslandRecord::fresh();
            let trees = fresh_trees(parents.len(), params, primitives, rng);
            let start = individuals.len();
            to_evaluate.extend(start..start + trees.len());
            individuals.extend(trees.into_iter().map(|tree| Individual {
                tree,
                fitness: f64::INFINITY,
            }));
            continue;
        }
        for i in best_indices(parents, params.elites) {
            individuals.push(parents[i].clone());
        }
        let bred = breed(
            parents,
            parents.len() - params.elites,
            params,
            primitives,
            operators,
            rng,
        );
        let offset = individuals.len();
        to_evaluate.extend(bred.to_evaluate.iter().map(|&i| offset + i));
        individuals.extend(bred.individuals);
    }
    if migrating {
        let islands = ranges.len();
        let mut replaced = vec![false; params.population];
        for (island, range) in ranges.iter().enumerate() {
            if island == 0 && params.nursery_every > 0 {
                continue;
            }
            let arriving = &emigrants[(island + islands - 1) % islands];
            // Distinct slots among the bred ones, drawn as ECJ's
            // select-to-die draws them (uniform, redrawn while taken).
            let slots = range.start + params.elites..range.end;
            for migrant in arriving {
                let slot = loop {
                    let slot = rng.random_range(slots.clone());
                    if !replaced[slot] {
                        break slot;
                    }
                };
                replaced[slot] = true;
                individuals[slot] = migrant.clone();
            }
        }
        to_evaluate.retain(|&i| !replaced[i]);
    }
    NextGeneration {
        individuals,
        to_evaluate,
    }
}
