//! Breeding one generation from the previous one (docs/model.md §9): the operator
//! choice, node selection, subtree crossover, subtree mutation and the loop
//! that fills the new population.
//!
//! This follows ECJ's Koza setup: a `MultiBreedingPipeline` over
//! reproduction, crossover and mutation with `KozaNodeSelector`, one try per
//! operator, no elitism. All randomness comes from the engine's one RNG in a
//! fixed order, so breeding is a pure function of the old population and the
//! RNG state. Each new individual records whether it needs evaluation;
//! copies keep their parent's fitness.

use codegen::{Node, Tree};
use rand::RngExt;

use super::build::{BuildMethod, Primitives};
use super::individual::{EngineRng, Individual};
use super::params::GpParams;
use super::select::select;

/// A breeding operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Operator {
    Reproduction,
    Crossover,
    Mutation,
    /// ECJ's `MutateERCPipeline` (`gp.constant_mutation_prob`).
    ConstantMutation,
}

/// The operator probabilities normalized by their sum, as cumulative
/// thresholds on a uniform draw in [0, 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OperatorChoice {
    reproduction_below: f64,
    crossover_below: f64,
    mutation_below: f64,
}

impl OperatorChoice {
    /// Thresholds for validated parameters (the sum is positive).
    pub(crate) fn new(params: &GpParams) -> OperatorChoice {
        // Constant mutation adds last, so with its default weight 0 the sum
        // and the thresholds are the paper's bit for bit.
        let koza = params.reproduction_prob + params.crossover_prob + params.mutation_prob;
        let total = koza + params.constant_mutation_prob;
        OperatorChoice {
            reproduction_below: params.reproduction_prob / total,
            // Exactly 1.0 when mutation has weight 0, so it is never chosen.
            crossover_below: (params.reproduction_prob + params.crossover_prob) / total,
            // Exactly 1.0 when constant mutation has weight 0.
            mutation_below: koza / total,
        }
    }

    /// One operator pick.
    pub(crate) fn pick(&self, rng: &mut EngineRng) -> Operator {
        let u: f64 = rng.random();
        if u < self.reproduction_below {
            Operator::Reproduction
        } else if u < self.crossover_below {
            Operator::Crossover
        } else if u < self.mutation_below {
            Operator::Mutation
        } else {
            Operator::ConstantMutation
        }
    }
}

/// Node selection: with probability `function_node_prob` a uniformly chosen
/// function node (the root included), otherwise a uniformly chosen leaf. A
/// tree without function nodes gives its root, the only leaf.
pub(crate) fn pick_node(tree: &Tree, function_node_prob: f64, rng: &mut EngineRng) -> usize {
    let want_function = rng.random::<f64>() < function_node_prob;
    let nodes = tree.nodes();
    let functions = nodes.iter().filter(|n| !n.is_terminal()).count();
    let (wanted_terminal, count) = if want_function && functions > 0 {
        (false, functions)
    } else {
        (true, nodes.len() - functions)
    };
    let k = rng.random_range(0..count);
    nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.is_terminal() == wanted_terminal)
        .nth(k)
        .map(|(i, _)| i)
        .expect("k is below the number of matching nodes")
}

/// `into` with the subtree at `at` replaced by the subtree of `from` at
/// `from_at`, or `None` if the result is deeper than `max_depth`.
fn splice(into: &Tree, at: usize, from: &Tree, from_at: usize, max_depth: usize) -> Option<Tree> {
    let child = into.replace_subtree(at, &from.nodes()[from.subtree(from_at)]);
    (child.depth() <= max_depth).then_some(child)
}

/// The children of one crossover; `None` marks a child that exceeded the
/// depth limit (or was not wanted) and is replaced by a copy of its parent.
#[derive(Debug)]
pub(crate) struct Crossed {
    pub(crate) first: Option<Tree>,
    pub(crate) second: Option<Tree>,
}

/// Subtree crossover with one try: a node is selected in each parent, child
/// 1 is `first` with its selected subtree replaced by the one of `second`,
/// child 2 the converse (built only if `want_second`). Each child is checked
/// against `max_depth` on its own.
pub(crate) fn crossover(
    first: &Tree,
    second: &Tree,
    want_second: bool,
    params: &GpParams,
    rng: &mut EngineRng,
) -> Crossed {
    let at_first = pick_node(first, params.function_node_prob, rng);
    let at_second = pick_node(second, params.function_node_prob, rng);
    Crossed {
        first: splice(first, at_first, second, at_second, params.max_depth),
        second: if want_second {
            splice(second, at_second, first, at_first, params.max_depth)
        } else {
            None
        },
    }
}

/// Subtree mutation with one try: the selected subtree is replaced by a
/// fresh GROW tree of depth at most `mutation_max_depth`; `None` if the
/// result is deeper than `max_depth`.
pub(crate) fn mutate(
    parent: &Tree,
    primitives: &Primitives,
    params: &GpParams,
    rng: &mut EngineRng,
) -> Option<Tree> {
    let at = pick_node(parent, params.function_node_prob, rng);
    let fresh = primitives.build(BuildMethod::Grow, params.mutation_max_depth, rng);
    let child = parent.replace_subtree(at, fresh.nodes());
    (child.depth() <= params.max_depth).then_some(child)
}

/// ECJ's `MutateERCPipeline` with its default `mutateERC` (a reset): a node
/// is picked by node selection and every constant in its subtree, in prefix
/// order, gets a fresh ephemeral random constant. The shape never changes,
/// so no depth check is needed.
pub(crate) fn mutate_constants(
    parent: &Tree,
    primitives: &Primitives,
    params: &GpParams,
    rng: &mut EngineRng,
) -> Tree {
    let at = pick_node(parent, params.function_node_prob, rng);
    let mut nodes = parent.nodes().to_vec();
    for node in &mut nodes[parent.subtree(at)] {
        if let Node::Const(_) = node {
            *node = primitives.random_constant(rng);
        }
    }
    Tree::from_prefix(nodes).expect("only constants were replaced by constants")
}

/// How many times each operator was picked while breeding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct OperatorCounts {
    pub(crate) reproduction: usize,
    pub(crate) crossover: usize,
    pub(crate) mutation: usize,
    pub(crate) constant_mutation: usize,
}

/// A bred generation before evaluation.
#[derive(Debug)]
pub(crate) struct Offspring {
    /// The new population; entries listed in `to_evaluate` carry a
    /// placeholder fitness.
    pub(crate) individuals: Vec<Individual>,
    /// Indices of the individuals whose tree differs from their parent's.
    pub(crate) to_evaluate: Vec<usize>,
    /// Operator picks, for tests and diagnostics.
    pub(crate) picks: OperatorCounts,
}

impl Offspring {
    /// Adds a child: a changed tree is queued for evaluation, a missing
    /// child (failed operator) or an unchanged one is a copy of its parent
    /// and keeps its fitness.
    fn push(&mut self, child: Option<Tree>, parent: &Individual) {
        match child {
            Some(tree) if tree != parent.tree => {
                self.to_evaluate.push(self.individuals.len());
                self.individuals.push(Individual {
                    tree,
                    fitness: f64::INFINITY,
                });
            }
            _ => self.individuals.push(parent.clone()),
        }
    }
}

/// Breeds `size` individuals from `parents` (which must not be empty): the
/// whole population, or an island's less its elites.
pub(crate) fn breed(
    parents: &[Individual],
    size: usize,
    params: &GpParams,
    primitives: &Primitives,
    operators: &OperatorChoice,
    rng: &mut EngineRng,
) -> Offspring {
    let mut out = Offspring {
        individuals: Vec::with_capacity(size),
        to_evaluate: Vec::new(),
        picks: OperatorCounts::default(),
    };
    while out.individuals.len() < size {
        match operators.pick(rng) {
            Operator::Reproduction => {
                out.picks.reproduction += 1;
                let winner = &parents[select(parents, params, rng)];
                out.individuals.push(winner.clone());
            }
            Operator::Crossover => {
                out.picks.crossover += 1;
                let first = &parents[select(parents, params, rng)];
                let second = &parents[select(parents, params, rng)];
                let want_second = size - out.individuals.len() >= 2;
                let crossed = crossover(&first.tree, &second.tree, want_second, params, rng);
                out.push(crossed.first, first);
                if want_second {
                    out.push(crossed.second, second);
                }
            }
            Operator::Mutation => {
                out.picks.mutation += 1;
                let parent = &parents[select(parents, params, rng)];
                let child = mutate(&parent.tree, primitives, params, rng);
                out.push(child, parent);
            }
            Operator::ConstantMutation => {
                out.picks.constant_mutation += 1;
                let parent = &parents[select(parents, params, rng)];
                let child = mutate_constants(&parent.tree, primitives, params, rng);
                out.push(Some(child), parent);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::build::initial_trees;

    use rand::SeedableRng;

    fn rng(seed: u64) -> EngineRng {
        EngineRng::seed_from_u64(seed)
    }

    /// A cheap deterministic stand-in for fitness.
    fn fake_fitness(tree: &Tree) -> f64 {
        let mut h = codegen::hash::FNV1A64_OFFSET;
        for node in tree.nodes() {
            let code = match node {
                Node::Const(c) => c.to_bits(),
                Node::Input(s) => 100 + s.index() as u64,
                other => other.arity() as u64 * 7 + other.symbol().map_or(0, |s| s.len() as u64),
            };
            h = codegen::hash::fnv1a64_step(h, code);
        }
        (h >> 11) as f64 / (1u64 << 53) as f64
    }

    fn evaluated(trees: Vec<Tree>) -> Vec<Individual> {
        trees
            .into_iter()
            .map(|tree| {
                let fitness = fake_fitness(&tree);
                Individual { tree, fitness }
            })
            .collect()
    }

    /// All ways to splice a subtree of `donor` into `host`.
    fn is_splice(child: &Tree, host: &Tree, donor: &Tree) -> bool {
        (0..host.len()).any(|i| {
            (0..donor.len())
                .any(|j| host.replace_subtree(i, &donor.nodes()[donor.subtree(j)]) == *child)
        })
    }

    #[test]
    fn operator_shares_match_normalized_probabilities() {
        for mutation_prob in [0.1, 0.3] {
            let params = GpParams {
                population: 500,
                mutation_prob,
                ..GpParams::default()
            };
            let prims = Primitives::new(&params);
            let ops = OperatorChoice::new(&params);
            let mut rng = rng(20);
            let mut population = evaluated(initial_trees(&params, &prims, &mut rng));
            let mut picks = OperatorCounts::default();
            while picks.reproduction + picks.crossover + picks.mutation < 25_000 {
                let bred = breed(
                    &population,
                    params.population,
                    &params,
                    &prims,
                    &ops,
                    &mut rng,
                );
                picks.reproduction += bred.picks.reproduction;
                picks.crossover += bred.picks.crossover;
                picks.mutation += bred.picks.mutation;
                population = evaluated(bred.individuals.into_iter().map(|i| i.tree).collect());
            }
            let total = (picks.reproduction + picks.crossover + picks.mutation) as f64;
            let sum = 0.1 + 0.9 + mutation_prob;
            for (count, weight) in [
                (picks.reproduction, 0.1),
                (picks.crossover, 0.9),
                (picks.mutation, mutation_prob),
            ] {
                let p = weight / sum;
                let sigma = (total * p * (1.0 - p)).sqrt();
                assert!(
                    (count as f64 - total * p).abs() < 4.0 * sigma,
                    "m = {mutation_prob}: {count} picks of {total} for share {p}"
                );
            }
        }
    }

    #[test]
    fn zero_weight_operators_are_never_picked() {
        let params = GpParams {
            mutation_prob: 0.0,
            reproduction_prob: 0.0,
            ..GpParams::default()
        };
        let ops = OperatorChoice::new(&params);
        let mut rng = rng(21);
        assert!((0..10_000).all(|_| ops.pick(&mut rng) == Operator::Crossover));
    }

    #[test]
    fn node_selection_prefers_function_nodes() {
        // (+ R (S P)): functions at 0 and 2, leaves at 1 and 3.
        let tree = codegen::parse("(+ R (S P))").unwrap();
        let mut rng = rng(22);
        let mut counts = [0usize; 4];
        let draws = 40_000;
        for _ in 0..draws {
            counts[pick_node(&tree, 0.9, &mut rng)] += 1;
        }
        for (index, share) in [(0, 0.45), (1, 0.05), (2, 0.45), (3, 0.05)] {
            let expected = draws as f64 * share;
            let sigma = (expected * (1.0 - share)).sqrt();
            assert!(
                (counts[index] as f64 - expected).abs() < 4.0 * sigma,
                "node {index}: {counts:?}"
            );
        }
        let leaf = codegen::parse("V").unwrap();
        assert!((0..100).all(|_| pick_node(&leaf, 0.9, &mut rng) == 0));
        assert!((0..100).all(|_| tree.nodes()[pick_node(&tree, 0.0, &mut rng)].is_terminal()));
    }

    #[test]
    fn crossover_children_are_splices_of_their_parents() {
        let params = GpParams {
            max_depth: 7,
            ..GpParams::default()
        };
        let prims = Primitives::new(&params);
        let mut rng = rng(23);
        let mut rejected = 0;
        for _ in 0..300 {
            let a = prims.ramped_half_and_half(2, 6, &mut rng);
            let b = prims.ramped_half_and_half(2, 6, &mut rng);
            let crossed = crossover(&a, &b, true, &params, &mut rng);
            for (child, host, donor) in [(&crossed.first, &a, &b), (&crossed.second, &b, &a)] {
                match child {
                    Some(child) => {
                        assert!(child.depth() <= 7);
                        assert!(
                            is_splice(child, host, donor),
                            "{} is no splice of {} and {}",
                            codegen::print(child),
                            codegen::print(host),
                            codegen::print(donor)
                        );
                    }
                    None => rejected += 1,
                }
            }
            // Both children exchange the same pair of subtrees: sizes add up.
            if let (Some(c1), Some(c2)) = (&crossed.first, &crossed.second) {
                assert_eq!(c1.len() + c2.len(), a.len() + b.len());
            }
        }
        assert!(
            rejected > 0,
            "the depth limit 7 should reject some children"
        );
        let only_first = crossover(
            &codegen::parse("(+ R P)").unwrap(),
            &codegen::parse("V").unwrap(),
            false,
            &params,
            &mut rng,
        );
        assert!(only_first.second.is_none());
    }

    #[test]
    fn mutation_inserts_a_bounded_grow_tree() {
        let params = GpParams {
            max_depth: 8,
            ..GpParams::default()
        };
        let prims = Primitives::new(&params);
        let mut rng = rng(24);
        let mut rejected = 0;
        for _ in 0..500 {
            let parent = prims.ramped_half_and_half(2, 6, &mut rng);
            match mutate(&parent, &prims, &params, &mut rng) {
                Some(child) => {
                    assert!(child.depth() <= 8);
                    // Some subtree of depth ≤ 5 replaced one of the parent's.
                    let ok = (0..parent.len()).any(|i| {
                        let r = parent.subtree(i);
                        let tail = parent.len() - r.end;
                        child.len() >= r.start + tail
                            && child.nodes()[..r.start] == parent.nodes()[..r.start]
                            && child.nodes()[child.len() - tail..] == parent.nodes()[r.end..]
                            && Tree::from_prefix(
                                child.nodes()[r.start..child.len() - tail].to_vec(),
                            )
                            .is_ok_and(|t| t.depth() <= 5)
                    });
                    assert!(ok, "{}", codegen::print(&child));
                }
                None => rejected += 1,
            }
        }
        assert!(rejected > 0, "the depth limit 8 should reject some mutants");
    }

    #[test]
    fn unchanged_and_failed_children_keep_the_parent_fitness() {
        let params = GpParams {
            population: 300,
            ..GpParams::default()
        };
        let prims = Primitives::new(&params);
        let ops = OperatorChoice::new(&params);
        let mut rng = rng(25);
        let population = evaluated(initial_trees(&params, &prims, &mut rng));
        let bred = breed(
            &population,
            params.population,
            &params,
            &prims,
            &ops,
            &mut rng,
        );
        assert_eq!(bred.individuals.len(), 300);
        for (i, ind) in bred.individuals.iter().enumerate() {
            if !bred.to_evaluate.contains(&i) {
                assert_eq!(
                    ind.fitness,
                    fake_fitness(&ind.tree),
                    "a copy lost its fitness"
                );
                assert!(population.iter().any(|p| p.tree == ind.tree));
            }
        }
        assert!(!bred.to_evaluate.is_empty());
        assert!(
            bred.to_evaluate.len() < 300,
            "reproductions are never evaluated"
        );
    }
}
