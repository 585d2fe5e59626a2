//! Parent selection: ECJ's `TournamentSelection` (docs/model.md §9) and, as
//! options beyond the paper, the bloat control of ECJ's `ec.parsimony`
//! package (Luke & Panait 2002; docs/model.md §12.1).
//!
//! Every selection is built from one contest, ECJ's loop: contenders are
//! drawn uniformly with replacement; a contender replaces the current winner
//! only if it is strictly better, so among equals the first drawn wins and
//! the population's order never biases selection except through the draws.
//! A contest of two with a real size D between 1 and 2 (the size tournament
//! of double tournament) lets the better one win with probability D/2 and
//! the other one otherwise, one coin drawn after the contenders.
//!
//! - `none`: one fitness tournament of `gp.tournament_size` (lower J is better).
//! - `lexicographic`: the same tournament, but of two contenders with equal
//!   J the smaller tree is better (ECJ's `LexicographicTournamentSelection`).
//! - `double-tournament`: a fitness tournament whose contenders are each the
//!   winner of a size tournament (`gp.parsimony_length_first`, ECJ's
//!   `do-length-first`, the default), or a size tournament among winners of
//!   fitness tournaments; the size tournament has
//!   `gp.parsimony_size_tournament` contenders, a smaller tree being better
//!   (ECJ's `DoubleTournamentSelection`).
//!
//! Tree size is the number of nodes, as ECJ's `GPIndividual.size()`.

use rand::RngExt;

use super::individual::{EngineRng, Individual};
use super::params::{GpParams, Parsimony};

/// The index of the parent `params` selects from `population` (not empty).
pub fn select(population: &[Individual], params: &GpParams, rng: &mut EngineRng) -> usize {
    let fitter = |a: usize, b: usize| population[a].fitness < population[b].fitness;
    let smaller = |a: usize, b: usize| population[a].tree.len() < population[b].tree.len();
    match params.parsimony {
        Parsimony::None => tournament(population, params.tournament_size, rng),
        Parsimony::Lexicographic => {
            let fitter_or_as_fit_and_smaller = |a: usize, b: usize| {
                let (fa, fb) = (population[a].fitness, population[b].fitness);
                fa < fb || (fa == fb && smaller(a, b))
            };
            let n = population.len();
            let mut draws = Draws(rng);
            contest(
                Contest::of(params.tournament_size as f64),
                fitter_or_as_fit_and_smaller,
                || draws.index(n),
            )
            .resolve(&mut draws)
        }
        Parsimony::DoubleTournament => {
            let by_fitness = Contest::of(params.tournament_size as f64);
            let by_size = Contest::of(params.parsimony_size_tournament);
            let n = population.len();
            let (qualifier, qualify_better, last, last_better): (Contest, Better, Contest, Better) =
                if params.parsimony_length_first {
                    (by_size, &smaller, by_fitness, &fitter)
                } else {
                    (by_fitness, &fitter, by_size, &smaller)
                };
            let mut draws = Draws(rng);
            // ECJ draws every qualifier (each with its coin) before the final.
            let qualifiers: Vec<usize> = (0..last.size)
                .map(|_| contest(qualifier, qualify_better, || draws.index(n)).resolve(&mut draws))
                .collect();
            let mut next = qualifiers.into_iter();
            contest(last, last_better, || {
                next.next().expect("one qualifier per contender")
            })
            .resolve(&mut draws)
        }
    }
}

/// Whether the first contender beats the second.
type Better<'a> = &'a dyn Fn(usize, usize) -> bool;

/// The index of the winner of one fitness tournament of `size` contenders
/// (the paper's selection); `population` must not be empty, `size` 0 is 1.
pub fn tournament(population: &[Individual], size: usize, rng: &mut EngineRng) -> usize {
    let n = population.len();
    contest(
        Contest::of(size as f64),
        |a, b| population[a].fitness < population[b].fitness,
        || rng.random_range(0..n),
    )
    .winner
}

/// How many contenders a contest draws and the probability that the better
/// one wins (1 unless the size is a real between 1 and 2).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Contest {
    size: usize,
    p_better: f64,
}

impl Contest {
    /// ECJ's reading of a tournament size: a real D with 1 < D < 2 is two
    /// contenders and probability D/2; anything else is an integer (0 is 1).
    fn of(size: f64) -> Contest {
        if size > 1.0 && size < 2.0 {
            Contest {
                size: 2,
                p_better: size / 2.0,
            }
        } else {
            Contest {
                size: (size as usize).max(1),
                p_better: 1.0,
            }
        }
    }
}

/// A contest decided but for its coin: the winner, the last one it beat or
/// that failed to beat it, and the probability that the winner stands.
struct Outcome {
    winner: usize,
    loser: usize,
    p_better: f64,
}

impl Outcome {
    /// Tosses the coin (only for a contest of a real size): the winner with
    /// probability `p_better`, the loser otherwise.
    fn resolve(self, draws: &mut Draws<'_>) -> usize {
        if self.p_better != 1.0 && !draws.coin(self.p_better) {
            self.loser
        } else {
            self.winner
        }
    }
}

/// ECJ's contest loop over `contest.size` drawn contenders.
fn contest(
    contest: Contest,
    better: impl Fn(usize, usize) -> bool,
    mut draw: impl FnMut() -> usize,
) -> Outcome {
    let mut winner = draw();
    let mut loser = winner;
    for _ in 1..contest.size {
        let contender = draw();
        if better(contender, winner) {
            loser = winner;
            winner = contender;
        } else {
            loser = contender;
        }
    }
    Outcome {
        winner,
        loser,
        p_better: contest.p_better,
    }
}

/// The engine's generator as the draws of a selection.
struct Draws<'a>(&'a mut EngineRng);

impl Draws<'_> {
    fn index(&mut self, n: usize) -> usize {
        self.0.random_range(0..n)
    }

    fn coin(&mut self, p: f64) -> bool {
        self.0.random_bool(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Individuals with these J, the i-th a tree of `sizes[i]` nodes.
    fn population(fitness: &[f64], sizes: &[usize]) -> Vec<Individual> {
        fitness
            .iter()
            .zip(sizes)
            .map(|(&fitness, &size)| {
                let mut tree = codegen::parse("R").unwrap();
                for _ in 1..size / 2 + 1 {
                    tree = codegen::parse(&format!("(+ {} R)", codegen::print(&tree))).unwrap();
                }
                Individual { tree, fitness }
            })
            .collect()
    }

    fn params(parsimony: Parsimony) -> GpParams {
        GpParams {
            parsimony,
            ..GpParams::default()
        }
    }

    #[test]
    fn strictly_better_wins_and_ties_keep_the_first_drawn() {
        let fitness = [5.0, 1.0, 3.0, 1.0, f64::INFINITY];
        let run = |draws: &[usize]| {
            let mut it = draws.iter().copied();
            contest(
                Contest::of(draws.len() as f64),
                |a, b| fitness[a] < fitness[b],
                || it.next().unwrap(),
            )
            .winner
        };
        assert_eq!(run(&[0, 2, 1]), 1, "the strictly best contender wins");
        assert_eq!(run(&[3, 1]), 3, "a tie keeps the first drawn");
        assert_eq!(run(&[1, 3]), 1, "a tie keeps the first drawn");
        assert_eq!(run(&[4, 4, 0]), 0, "any finite J beats +inf");
        assert_eq!(run(&[2]), 2, "a tournament of one is a random pick");
    }

    #[test]
    fn a_real_size_is_two_contenders_and_a_coin() {
        assert_eq!(
            Contest::of(1.4),
            Contest {
                size: 2,
                p_better: 0.7
            }
        );
        assert_eq!(
            Contest::of(7.0),
            Contest {
                size: 7,
                p_better: 1.0
            }
        );
        assert_eq!(
            Contest::of(1.0),
            Contest {
                size: 1,
                p_better: 1.0
            }
        );
        assert_eq!(Contest::of(0.0).size, 1);
        // The loser is the other of the two, whichever order they came in.
        let better = |a: usize, b: usize| a < b;
        for draws in [[3, 8], [8, 3]] {
            let mut it = draws.into_iter();
            let o = contest(Contest::of(1.4), better, || it.next().unwrap());
            assert_eq!((o.winner, o.loser), (3, 8));
        }
    }

    #[test]
    fn plain_selection_is_the_papers_tournament_draw_for_draw() {
        let pop = population(
            &[4.0, 2.0, 9.0, 2.0, 7.0, 1.0, 3.0],
            &[1, 3, 5, 7, 9, 11, 13],
        );
        let mut a = EngineRng::seed_from_u64(5);
        let mut b = a.clone();
        for _ in 0..500 {
            assert_eq!(
                select(&pop, &params(Parsimony::None), &mut a),
                tournament(&pop, 7, &mut b)
            );
        }
        assert_eq!(a, b);
    }

    #[test]
    fn tournament_replays_its_draws() {
        // Equal fitness everywhere: the winner is always the first draw.
        let flat = population(&[2.0; 50], &[1; 50]);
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
        let ranked = population(&ranked, &[1; 50]);
        for _ in 0..1000 {
            let mut replay = rng.clone();
            let best = (0..7)
                .map(|_| replay.random_range(0..ranked.len()))
                .min_by(|&a, &b| ranked[a].fitness.total_cmp(&ranked[b].fitness))
                .unwrap();
            assert_eq!(tournament(&ranked, 7, &mut rng), best);
        }
    }

    #[test]
    fn lexicographic_breaks_ties_in_j_by_size_only() {
        // 0 and 1 tie in J, 1 smaller; 2 is fitter than both but largest.
        let pop = population(&[1.0, 1.0, 0.5, 9.0], &[9, 3, 15, 1]);
        let mut rng = EngineRng::seed_from_u64(3);
        for _ in 0..1000 {
            let mut replay = rng.clone();
            let draws: Vec<usize> = (0..7).map(|_| replay.random_range(0..pop.len())).collect();
            let expected = if draws.contains(&2) {
                2
            } else if draws.contains(&1) {
                1
            } else if draws.contains(&0) {
                0
            } else {
                3
            };
            assert_eq!(
                select(&pop, &params(Parsimony::Lexicographic), &mut rng),
                expected,
                "{draws:?}"
            );
            assert_eq!(replay, rng, "seven draws, no coin");
        }
    }

    #[test]
    fn double_tournament_qualifies_by_size_then_picks_by_fitness() {
        // Sizes and J anti-correlated: small trees are bad, big trees good.
        let n = 40;
        let fitness: Vec<f64> = (0..n).map(|i| (n - i) as f64).collect();
        let sizes: Vec<usize> = (0..n).map(|i| 1 + 2 * i).collect();
        let pop = population(&fitness, &sizes);
        let mean_size = |p: &GpParams, seed| {
            let mut rng = EngineRng::seed_from_u64(seed);
            (0..4000)
                .map(|_| pop[select(&pop, p, &mut rng)].tree.len())
                .sum::<usize>() as f64
                / 4000.0
        };
        let plain = mean_size(&params(Parsimony::None), 1);
        let double = mean_size(&params(Parsimony::DoubleTournament), 1);
        let strict = mean_size(
            &GpParams {
                parsimony_size_tournament: 2.0,
                ..params(Parsimony::DoubleTournament)
            },
            1,
        );
        let fitness_first = mean_size(
            &GpParams {
                parsimony_length_first: false,
                ..params(Parsimony::DoubleTournament)
            },
            1,
        );
        // The size pressure grows with D: none < 1.4 < 2 in effect.
        assert!(
            strict < double && double < plain,
            "{strict} {double} {plain}"
        );
        assert!(fitness_first < plain, "{fitness_first} {plain}");
        // D = 1 is a random pick of each qualifier: the final is a plain
        // fitness tournament over uniform draws, as `none`.
        let unpressured = GpParams {
            parsimony_size_tournament: 1.0,
            ..params(Parsimony::DoubleTournament)
        };
        let mut a = EngineRng::seed_from_u64(9);
        let mut b = a.clone();
        for _ in 0..500 {
            assert_eq!(
                select(&pop, &unpressured, &mut a),
                tournament(&pop, 7, &mut b)
            );
        }
    }

    #[test]
    fn the_size_contest_of_real_d_lets_the_smaller_win_with_probability_d_over_2() {
        let pop = population(&[1.0, 1.0], &[1, 21]);
        let p = GpParams {
            tournament_size: 1,
            ..params(Parsimony::DoubleTournament)
        };
        let mut rng = EngineRng::seed_from_u64(17);
        let trials = 20_000;
        let small = (0..trials)
            .filter(|_| select(&pop, &p, &mut rng) == 0)
            .count() as f64;
        // Two contenders drawn with replacement: both small (1/4) gives the
        // small one whatever the coin, both large (1/4) never, one of each
        // (1/2) with probability 0.7: P = 0.25 + 0.5 · 0.7 = 0.6.
        let share = small / trials as f64;
        assert!((share - 0.6).abs() < 0.015, "{share}");
    }
}
