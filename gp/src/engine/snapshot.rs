//! The serialized form of an [`Engine`], for checkpoints.
//!
//! Everything that determines the rest of a run is stored: the parameters,
//! the RNG state, the population with its fitnesses, the best of run, the
//! statistics and the counters. Floats are stored as bit patterns, because
//! a JSON decimal is not guaranteed to parse back to the same bits and a
//! resumed run must continue bit-identically. Loading checks that the parts
//! fit together, so a damaged checkpoint is an error, not a later panic.

use codegen::Tree;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::evaluator::sanitize;
use super::generations::Engine;
use super::hall_of_fame::{FameEntry, HallOfFame};
use super::individual::{EngineRng, Individual};
use super::islands::IslandRecord;
use super::params::{GpParamError, GpParams};
use super::stats::GenerationStats;

/// The snapshot format written by this version.
const FORMAT: u32 = 1;

/// Why a snapshot cannot become an engine.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SnapshotError {
    /// The snapshot was written by an incompatible version.
    #[error("engine snapshot format {found} is not supported (expected {FORMAT})")]
    Format { found: u32 },
    /// The stored parameters do not validate.
    #[error("engine snapshot parameters: {0}")]
    Params(#[from] GpParamError),
    /// The population size disagrees with the parameters.
    #[error(
        "engine snapshot after {generation} generations holds {found} individuals, expected {expected}"
    )]
    Population {
        generation: usize,
        found: usize,
        expected: usize,
    },
    /// There is not one statistics record per evaluated generation.
    #[error("engine snapshot after {generation} generations holds {found} statistics records")]
    Stats { generation: usize, found: usize },
    /// The best of run is missing after a generation, present before any,
    /// or dated to a generation not yet evaluated.
    #[error("engine snapshot after {generation} generations has an inconsistent best of run")]
    Best { generation: usize },
    /// More generations were evaluated than the parameters allow.
    #[error(
        "engine snapshot has evaluated {generation} generations, more than gp.generations = {limit}"
    )]
    Generations { generation: usize, limit: usize },
    /// The state of a search option beyond the paper does not fit its settings.
    #[error("engine snapshot does not hold {what}")]
    Search { what: &'static str },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StoredIndividual {
    tree: Tree,
    fitness_bits: u64,
}

impl StoredIndividual {
    fn store(ind: Individual) -> StoredIndividual {
        StoredIndividual {
            tree: ind.tree,
            fitness_bits: ind.fitness.to_bits(),
        }
    }

    fn load(self) -> Individual {
        Individual {
            tree: self.tree,
            fitness: sanitize(f64::from_bits(self.fitness_bits)),
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StoredStats {
    generation: usize,
    best_j_bits: u64,
    mean_j_bits: u64,
    median_j_bits: u64,
    mean_size_bits: u64,
    evaluations: u64,
    invalid: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    tuned: usize,
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    tuning_evaluations: u64,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_zero_u64(n: &u64) -> bool {
    *n == 0
}

impl StoredStats {
    fn store(s: GenerationStats) -> StoredStats {
        StoredStats {
            generation: s.generation,
            best_j_bits: s.best_j.to_bits(),
            mean_j_bits: s.mean_j.to_bits(),
            median_j_bits: s.median_j.to_bits(),
            mean_size_bits: s.mean_size.to_bits(),
            evaluations: s.evaluations,
            invalid: s.invalid,
            tuned: s.tuned,
            tuning_evaluations: s.tuning_evaluations,
        }
    }

    fn load(self) -> GenerationStats {
        GenerationStats {
            generation: self.generation,
            best_j: f64::from_bits(self.best_j_bits),
            mean_j: f64::from_bits(self.mean_j_bits),
            median_j: f64::from_bits(self.median_j_bits),
            mean_size: f64::from_bits(self.mean_size_bits),
            evaluations: self.evaluations,
            invalid: self.invalid,
            tuned: self.tuned,
            tuning_evaluations: self.tuning_evaluations,
        }
    }
}

/// A hall-of-fame member as stored.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StoredFame {
    tree: Tree,
    fitness_bits: u64,
    complexity: usize,
    generation: usize,
}

/// The serialized engine.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EngineSnapshot {
    format: u32,
    params: GpParams,
    rng: EngineRng,
    generation: usize,
    finished: bool,
    evaluations: u64,
    population: Vec<StoredIndividual>,
    best: Option<(StoredIndividual, usize)>,
    stats: Vec<StoredStats>,
    // The search options beyond the paper; absent when off, so a default
    // run's checkpoint is what it always was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hall_of_fame: Option<Vec<StoredFame>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    islands: Vec<IslandRecord>,
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    tuning_evaluations: u64,
}

impl From<Engine> for EngineSnapshot {
    fn from(engine: Engine) -> EngineSnapshot {
        EngineSnapshot {
            format: FORMAT,
            params: engine.params,
            rng: engine.rng,
            generation: engine.generation,
            finished: engine.finished,
            evaluations: engine.evaluations,
            population: engine
                .population
                .into_iter()
                .map(StoredIndividual::store)
                .collect(),
            best: engine
                .best
                .map(|(ind, generation)| (StoredIndividual::store(ind), generation)),
            stats: engine.stats.into_iter().map(StoredStats::store).collect(),
            hall_of_fame: engine.hall_of_fame.map(|front| {
                front
                    .members()
                    .iter()
                    .map(|m| StoredFame {
                        tree: m.tree.clone(),
                        fitness_bits: m.fitness.to_bits(),
                        complexity: m.complexity,
                        generation: m.generation,
                    })
                    .collect()
            }),
            islands: engine.islands,
            tuning_evaluations: engine.tuning_evaluations,
        }
    }
}

impl TryFrom<EngineSnapshot> for Engine {
    type Error = SnapshotError;

    fn try_from(s: EngineSnapshot) -> Result<Engine, SnapshotError> {
        if s.format != FORMAT {
            return Err(SnapshotError::Format { found: s.format });
        }
        let generation = s.generation;
        let mut engine = Engine::from_parts(s.params, s.rng)?;
        if generation > engine.params.generations {
            return Err(SnapshotError::Generations {
                generation,
                limit: engine.params.generations,
            });
        }
        let expected = if generation == 0 {
            0
        } else {
            engine.params.population
        };
        if s.population.len() != expected {
            return Err(SnapshotError::Population {
                generation,
                found: s.population.len(),
                expected,
            });
        }
        if s.stats.len() != generation {
            return Err(SnapshotError::Stats {
                generation,
                found: s.stats.len(),
            });
        }
        match &s.best {
            Some((_, found_in)) if generation > 0 && *found_in < generation => {}
            None if generation == 0 => {}
            _ => return Err(SnapshotError::Best { generation }),
        }
        engine.generation = generation;
        engine.finished = s.finished || generation >= engine.params.generations;
        engine.evaluations = s.evaluations;
        engine.population = s
            .population
            .into_iter()
            .map(StoredIndividual::load)
            .collect();
        engine.best = s.best.map(|(ind, found_in)| (ind.load(), found_in));
        engine.stats = s.stats.into_iter().map(StoredStats::load).collect();
        if s.hall_of_fame.is_some() != engine.params.hall_of_fame {
            return Err(SnapshotError::Search {
                what: "a hall of fame exactly when gp.hall_of_fame is on",
            });
        }
        if let Some(stored) = s.hall_of_fame {
            let members = stored
                .into_iter()
                .map(|m| FameEntry {
                    tree: m.tree,
                    fitness: f64::from_bits(m.fitness_bits),
                    complexity: m.complexity,
                    generation: m.generation,
                })
                .collect();
            engine.hall_of_fame = Some(HallOfFame::from_members(members).ok_or(
                SnapshotError::Search {
                    what: "a hall of fame sorted by complexity with J strictly decreasing",
                },
            )?);
        }
        let expected_islands = if engine.params.islands > 1 {
            engine.params.islands
        } else {
            0
        };
        if s.islands.len() != expected_islands {
            return Err(SnapshotError::Search {
                what: "one island record per island of gp.islands",
            });
        }
        engine.islands = s.islands;
        engine.tuning_evaluations = s.tuning_evaluations;
        Ok(engine)
    }
}

// The engine is written and read as its snapshot (what serde's `into` and
// `try_from` would do), so that the engine's own file need not know this one.
impl Serialize for Engine {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        EngineSnapshot::from(self.clone()).serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Engine {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Engine, D::Error> {
        let snapshot = EngineSnapshot::deserialize(deserializer)?;
        Engine::try_from(snapshot).map_err(serde::de::Error::custom)
    }
}
