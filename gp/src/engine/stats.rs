//! Per-generation statistics of a run (the data behind the learning-progress
//! figure, docs/model.md §10) and the best-of-generation rule.

use serde::{Deserialize, Serialize};

use super::individual::Individual;
use crate::json_float::null_as_infinity;
use crate::median::median;

/// Summary of one evaluated generation.
///
/// J values are as the evaluator returned them, except that NaN and −∞ are
/// stored as +∞ (invalid). In JSON a +∞ is written as `null`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// Generation index, 0 for the initial population.
    pub generation: usize,
    /// Lowest J of the generation.
    #[serde(deserialize_with = "null_as_infinity")]
    pub best_j: f64,
    /// Mean J over the finite values only (invalid individuals would make it
    /// +∞); +∞ if no individual is valid.
    #[serde(deserialize_with = "null_as_infinity")]
    pub mean_j: f64,
    /// Median J over all individuals, invalid ones counting as +∞ (the mean
    /// of the two middle values for an even population).
    #[serde(deserialize_with = "null_as_infinity")]
    pub median_j: f64,
    /// Mean tree size in nodes.
    pub mean_size: f64,
    /// Trees simulated in this generation (new or changed individuals only).
    pub evaluations: u64,
    /// Individuals with a non-finite J.
    pub invalid: usize,
    /// Individuals whose constants were tuned after this generation was
    /// evaluated (`gp.tune_every`); written only when some were.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tuned: usize,
    /// Closed-loop evaluations that tuning spent (not in `evaluations`).
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub tuning_evaluations: u64,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_zero_u64(n: &u64) -> bool {
    *n == 0
}

/// The index of the best individual: the first with the lowest J, so that
/// an earlier individual wins ties. `population` must not be empty.
pub(crate) fn best_index(population: &[Individual]) -> usize {
    let mut best = 0;
    for (i, ind) in population.iter().enumerate().skip(1) {
        if ind.fitness < population[best].fitness {
            best = i;
        }
    }
    best
}

/// The statistics of an evaluated, non-empty population.
pub(crate) fn generation_stats(
    generation: usize,
    population: &[Individual],
    evaluations: u64,
) -> GenerationStats {
    let n = population.len();
    let mut sorted: Vec<f64> = population.iter().map(|ind| ind.fitness).collect();
    sorted.sort_by(f64::total_cmp);
    let finite: Vec<f64> = sorted.iter().copied().filter(|j| j.is_finite()).collect();
    let mean_j = if finite.is_empty() {
        f64::INFINITY
    } else {
        finite.iter().sum::<f64>() / finite.len() as f64
    };
    let median_j = median(&sorted).expect("the population is not empty");
    GenerationStats {
        generation,
        best_j: sorted[0],
        mean_j,
        median_j,
        mean_size: population.iter().map(|ind| ind.tree.len()).sum::<usize>() as f64 / n as f64,
        evaluations,
        invalid: n - finite.len(),
        tuned: 0,
        tuning_evaluations: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use codegen::{Node, Signal, Tree};

    fn pop(entries: &[(f64, usize)]) -> Vec<Individual> {
        entries
            .iter()
            .map(|&(fitness, depth)| {
                let mut nodes = vec![Node::Sin; depth - 1];
                nodes.push(Node::Input(Signal::P));
                Individual {
                    tree: Tree::from_prefix(nodes).unwrap(),
                    fitness,
                }
            })
            .collect()
    }

    #[test]
    fn statistics_skip_invalid_in_the_mean_only() {
        let p = pop(&[(4.0, 1), (f64::INFINITY, 3), (1.0, 2), (1.0, 2)]);
        let s = generation_stats(3, &p, 2);
        assert_eq!(s.generation, 3);
        assert_eq!(s.best_j, 1.0);
        assert_eq!(s.mean_j, 2.0);
        assert_eq!(s.median_j, 2.5);
        assert_eq!(s.mean_size, 2.0);
        assert_eq!((s.evaluations, s.invalid), (2, 1));
        assert_eq!(best_index(&p), 2, "the earlier of two equal bests wins");
        let bad = generation_stats(0, &pop(&[(f64::INFINITY, 1); 3]), 3);
        assert_eq!(
            (bad.best_j, bad.mean_j, bad.median_j),
            (f64::INFINITY, f64::INFINITY, f64::INFINITY)
        );
        let json = serde_json::to_string(&bad).unwrap();
        assert_eq!(serde_json::from_str::<GenerationStats>(&json).unwrap(), bad);
    }
}
