//! Tournament selection (ECJ's `TournamentSelection`, docs/model.md §9).
//!
//! Contenders are drawn uniformly with replacement; a contender replaces the
//! current winner only if its J is strictly lower, so among equals the first
//! drawn wins. The population's order therefore never biases selection
//! except through the draws themselves.

use rand::RngExt;

use super::individual::{EngineRng, Individual};

/// The index of the winner of one tournament of `size` contenders.
///
/// `population` must not be empty; `size` 0 is treated as 1.
pub fn tournament(population: &[Individual], size: usize, rng: &mut EngineRng) -> usize {
    let n = population.len();
    tournament_from_draws(size, |i| population[i].fitness, || rng.random_range(0..n))
}

/// The tournament rule on an explicit stream of contender indices.
fn tournament_from_draws(
    size: usize,
    fitness: impl Fn(usize) -> f64,
    mut draw: impl FnMut() -> usize,
) -> usize {
    let mut winner = draw();
    for _ in 1..size {
        let contender = draw();
        if fitness(contender) < fitness(winner) {
            winner = contender;
        }
    }
    winner
}

#[cfg(test)]
mod tests {
    use super::*;
    use codegen::{Node, Signal, Tree};
    use rand::SeedableRng;

    fn population(fitness: &[f64]) -> Vec<Individual> {
        fitness
            .iter()
            .map(|&fitness| Individual {
                tree: Tree::leaf(Node::Input(Signal::R)),
                fitness,
            })
            .collect()
    }

    #[test]
    fn strictly_better_wins_and_ties_keep_the_first_drawn() {
        let fitness = [5.0, 1.0, 3.0, 1.0, f64::INFINITY];
        let run = |draws: &[usize]| {
            let mut it = draws.iter().copied();
            tournament_from_draws(draws.len(), |i| fitness[i], || it.next().unwrap())
        };
        assert_eq!(run(&[0, 2, 1]), 1, "the strictly best contender wins");
        assert_eq!(run(&[3, 1]), 3, "a tie keeps the first drawn");
        assert_eq!(run(&[1, 3]), 1, "a tie keeps the first drawn");
        assert_eq!(run(&[4, 4, 0]), 0, "any finite J beats +inf");
        assert_eq!(run(&[2]), 2, "a tournament of one is a random pick");
    }

    #[test]
    fn tournament_replays_its_draws() {
        // Equal fitness everywhere: the winner is always the first draw.
        let flat = population(&[2.0; 50]);
        let mut rng = EngineRng::seed_from_u64(11);
        for _ in 0..1000 {
            let mut replay = rng.clone();
            let first = replay.random_range(0..flat.len());
            assert_eq!(tournament(&flat, 7, &mut rng), first);
            // The tournament consumed exactly seven draws.
            for _ in 1..7 {
                replay.random_range(0..flat.len());
            }
            assert_eq!(replay, rng);
        }
        // Distinct fitness: the winner is the best of the seven draws.
        let ranked: Vec<f64> = (0..50).map(|i| ((i * 37) % 50) as f64).collect();
        let ranked = population(&ranked);
        for _ in 0..1000 {
            let mut replay = rng.clone();
            let best = (0..7)
                .map(|_| replay.random_range(0..ranked.len()))
                .min_by(|&a, &b| ranked[a].fitness.total_cmp(&ranked[b].fitness))
                .unwrap();
            assert_eq!(tournament(&ranked, 7, &mut rng), best);
        }
    }
}
