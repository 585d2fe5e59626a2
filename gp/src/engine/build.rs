//! Random tree construction: ECJ's GROW and FULL builders, ramped
//! half-and-half, and the duplicate-avoiding initial population (docs/model.md §9).
//!
//! Trees are built directly in prefix order with an explicit stack of open
//! child slots, so a build never recurses. Each slot remembers its depth; as
//! all children of a node have the same depth, the slots are
//! interchangeable and popping them in stack order yields prefix order. The
//! random draws happen in prefix order too, as in ECJ's recursive builders.

use std::collections::HashSet;

use codegen::{Node, Signal, Tree};
use rand::RngExt;

use super::individual::EngineRng;
use super::params::GpParams;

/// How a random tree is grown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuildMethod {
    /// Every primitive (function or terminal) is equally likely at every
    /// node above the depth limit; the limit forces terminals.
    Grow,
    /// Only functions above the depth limit, only terminals at it, so every
    /// leaf sits exactly at the limit.
    Full,
}

/// The primitive set: the seven functions of Table 1, the configured input
/// signals and the ephemeral random constant, which counts as one terminal.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitives {
    terminals: Vec<Signal>,
    const_min: i64,
    const_max: i64,
}

impl Primitives {
    /// The primitive set of `params` (assumed validated: `const_min ≤ const_max`).
    pub fn new(params: &GpParams) -> Primitives {
        Primitives::from_parts(params.terminals.clone(), params.const_min, params.const_max)
    }

    /// A primitive set from its parts; an empty constant range is read as
    /// the single constant `const_min`.
    pub fn from_parts(terminals: Vec<Signal>, const_min: i64, const_max: i64) -> Primitives {
        Primitives {
            terminals,
            const_min,
            const_max: const_max.max(const_min),
        }
    }

    /// Number of terminals, the constant counting as one.
    fn terminal_count(&self) -> usize {
        self.terminals.len() + 1
    }

    /// A fresh ephemeral random constant: a uniform integer in
    /// `const_min..=const_max`, exact as `f64` (validation bounds it by 2^53).
    pub fn random_constant(&self, rng: &mut EngineRng) -> Node {
        Node::Const(rng.random_range(self.const_min..=self.const_max) as f64)
    }

    /// The terminal with number `index` in `0..terminal_count()`; the last
    /// number is the constant, drawn now.
    fn terminal(&self, index: usize, rng: &mut EngineRng) -> Node {
        match self.terminals.get(index) {
            Some(&signal) => Node::Input(signal),
            None => self.random_constant(rng),
        }
    }

    /// A uniformly chosen terminal.
    fn random_terminal(&self, rng: &mut EngineRng) -> Node {
        let index = rng.random_range(0..self.terminal_count());
        self.terminal(index, rng)
    }

    /// A uniformly chosen function.
    fn random_function(rng: &mut EngineRng) -> Node {
        Node::FUNCTIONS[rng.random_range(0..Node::FUNCTIONS.len())]
    }

    /// A primitive chosen uniformly among functions and terminals together.
    fn random_primitive(&self, rng: &mut EngineRng) -> Node {
        let functions = Node::FUNCTIONS.len();
        let index = rng.random_range(0..functions + self.terminal_count());
        if index < functions {
            Node::FUNCTIONS[index]
        } else {
            self.terminal(index - functions, rng)
        }
    }

    /// A random tree of depth at most `max_depth` (exactly `max_depth` for
    /// FULL). A `max_depth` of 0 is treated as 1.
    pub fn build(&self, method: BuildMethod, max_depth: usize, rng: &mut EngineRng) -> Tree {
        let mut nodes = Vec::new();
        // Depths of the child slots still to fill; the top is the next node
        // in prefix order.
        let mut open_slots: Vec<usize> = vec![1];
        while let Some(depth) = open_slots.pop() {
            let node = if depth >= max_depth {
                self.random_terminal(rng)
            } else {
                match method {
                    BuildMethod::Grow => self.random_primitive(rng),
                    BuildMethod::Full => Self::random_function(rng),
                }
            };
            nodes.push(node);
            open_slots.extend(std::iter::repeat_n(depth + 1, node.arity()));
        }
        Tree::from_prefix(nodes)
            .expect("the builder fills every open slot, so the tree is complete")
    }

    /// Ramped half-and-half: a fair coin picks GROW or FULL, then the depth
    /// limit is drawn uniformly from `min_depth..=max_depth` (ECJ's
    /// `HalfBuilder`, coin first).
    pub fn ramped_half_and_half(
        &self,
        min_depth: usize,
        max_depth: usize,
        rng: &mut EngineRng,
    ) -> Tree {
        let method = if rng.random::<f64>() < 0.5 {
            BuildMethod::Grow
        } else {
            BuildMethod::Full
        };
        let depth = rng.random_range(min_depth..=max_depth.max(min_depth));
        self.build(method, depth, rng)
    }
}

/// The trees of generation 0: ramped half-and-half, each duplicate of an
/// earlier tree redrawn up to `params.duplicate_retries` times and then
/// accepted (ECJ's `Subpopulation.populate`).
pub fn initial_trees(params: &GpParams, primitives: &Primitives, rng: &mut EngineRng) -> Vec<Tree> {
    fresh_trees(params.population, params, primitives, rng)
}

/// `count` trees built as generation 0's are (an island restarted from
/// random trees is built the same way).
pub fn fresh_trees(
    count: usize,
    params: &GpParams,
    primitives: &Primitives,
    rng: &mut EngineRng,
) -> Vec<Tree> {
    let mut trees = Vec::with_capacity(count);
    let mut seen: HashSet<Tree> = HashSet::with_capacity(count);
    for _ in 0..count {
        let mut attempt = 0;
        let tree = loop {
            let tree =
                primitives.ramped_half_and_half(params.init_min_depth, params.init_max_depth, rng);
            if !seen.contains(&tree) || attempt >= params.duplicate_retries {
                break tree;
            }
            attempt += 1;
        };
        seen.insert(tree.clone());
        trees.push(tree);
    }
    trees
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn rng(seed: u64) -> EngineRng {
        EngineRng::seed_from_u64(seed)
    }

    fn na_primitives() -> Primitives {
        Primitives::new(&GpParams::default())
    }

    /// Depth of every node, root = 1 (codegen's `depth_at` per node).
    fn leaf_depths(tree: &Tree) -> Vec<usize> {
        tree.terminal_indices()
            .into_iter()
            .map(|i| tree.depth_at(i))
            .collect()
    }

    #[test]
    fn full_trees_are_complete_to_the_drawn_depth() {
        let prims = na_primitives();
        let mut rng = rng(1);
        for depth in 1..=7 {
            for _ in 0..200 {
                let tree = prims.build(BuildMethod::Full, depth, &mut rng);
                assert_eq!(tree.depth(), depth);
                assert!(
                    leaf_depths(&tree).iter().all(|&d| d == depth),
                    "a FULL leaf above the limit in {}",
                    codegen::print(&tree)
                );
            }
        }
    }

    #[test]
    fn grow_trees_never_exceed_the_limit_and_vary_in_shape() {
        let prims = na_primitives();
        let mut rng = rng(2);
        for depth in 1..=7 {
            let mut reached = false;
            let mut shallow_leaf = false;
            for _ in 0..500 {
                let tree = prims.build(BuildMethod::Grow, depth, &mut rng);
                assert!(tree.depth() <= depth);
                reached |= tree.depth() == depth;
                shallow_leaf |= leaf_depths(&tree).iter().any(|&d| d < depth);
            }
            assert!(reached, "GROW never reached depth {depth}");
            assert_eq!(shallow_leaf, depth > 1, "GROW must stop early sometimes");
        }
    }

    #[test]
    fn grow_picks_functions_and_terminals_uniformly() {
        // With depth 2 the root is any of 7 functions + 4 signals + constant.
        let prims = na_primitives();
        let mut rng = rng(3);
        let draws = 24_000;
        let lone_terminals = (0..draws)
            .filter(|_| prims.build(BuildMethod::Grow, 2, &mut rng).len() == 1)
            .count();
        let p = 5.0 / 12.0;
        let sigma = (draws as f64 * p * (1.0 - p)).sqrt();
        assert!((lone_terminals as f64 - draws as f64 * p).abs() < 4.0 * sigma);
    }

    #[test]
    fn constants_are_integers_in_range_covering_both_ends() {
        let prims = Primitives::from_parts(vec![Signal::R], -3, 4);
        let mut rng = rng(4);
        let mut seen = HashSet::new();
        for _ in 0..2000 {
            let tree = prims.build(BuildMethod::Grow, 4, &mut rng);
            for node in tree.nodes() {
                if let Node::Const(c) = node {
                    assert_eq!(c.fract(), 0.0, "constant {c} is not an integer");
                    assert!((-3.0..=4.0).contains(c), "constant {c} out of range");
                    seen.insert(*c as i64);
                }
            }
        }
        assert_eq!(seen, (-3..=4).collect::<HashSet<i64>>());
    }

    #[test]
    fn ramped_half_and_half_mixes_methods_and_depths() {
        let prims = na_primitives();
        let mut rng = rng(5);
        let mut depths = HashSet::new();
        let mut full = 0;
        let draws = 4000;
        for _ in 0..draws {
            let tree = prims.ramped_half_and_half(2, 6, &mut rng);
            assert!((1..=6).contains(&tree.depth()));
            depths.insert(tree.depth());
            let leaves = leaf_depths(&tree);
            if tree.depth() >= 2 && leaves.iter().all(|&d| d == tree.depth()) {
                full += 1;
            }
        }
        assert_eq!(depths, (1..=6).collect::<HashSet<usize>>());
        // FULL half plus the GROW trees that happen to be complete.
        assert!(full > draws * 45 / 100 && full < draws * 75 / 100, "{full}");
    }

    fn tiny_params(retries: usize, population: usize, max_depth: usize) -> GpParams {
        GpParams {
            population,
            duplicate_retries: retries,
            init_min_depth: 1,
            init_max_depth: max_depth,
            terminals: vec![Signal::R],
            const_min: 1,
            const_max: 1,
            ..GpParams::default()
        }
    }

    fn distinct(trees: &[Tree]) -> usize {
        trees.iter().collect::<HashSet<_>>().len()
    }

    #[test]
    fn duplicates_are_retried_in_generation_zero() {
        let mut rng = rng(6);
        // Without retries the tiny set yields duplicates at once ...
        let params = tiny_params(0, 12, 2);
        let trees = initial_trees(&params, &Primitives::new(&params), &mut rng);
        assert!(distinct(&trees) < trees.len());
        // ... with them every tree is new.
        let params = tiny_params(100, 12, 2);
        let trees = initial_trees(&params, &Primitives::new(&params), &mut rng);
        assert_eq!(distinct(&trees), 12);
    }

    #[test]
    fn duplicates_are_accepted_once_retries_run_out() {
        // Depth 1 allows only the trees `R` and `1`.
        let params = tiny_params(100, 5, 1);
        let trees = initial_trees(&params, &Primitives::new(&params), &mut rng(7));
        assert_eq!(trees.len(), 5);
        assert_eq!(distinct(&trees), 2);
    }

    #[test]
    fn building_is_a_pure_function_of_the_rng_state() {
        let prims = na_primitives();
        let a: Vec<Tree> = (0..50)
            .scan(rng(8), |r, _| Some(prims.ramped_half_and_half(2, 6, r)))
            .collect();
        let b: Vec<Tree> = (0..50)
            .scan(rng(8), |r, _| Some(prims.ramped_half_and_half(2, 6, r)))
            .collect();
        assert_eq!(a, b);
    }
}
