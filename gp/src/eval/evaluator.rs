//! Fitness evaluation of GP trees in the closed-loop servo simulation.
//!
//! This is where the GP engine (which knows only the [`Evaluator`] trait) meets
//! the simulator and the controller back ends. The result for a tree is a
//! pure function of the tree, so evaluating in parallel, in lanes, from a
//! cache or with another back end never changes a result.
//!
//! The fitness of a tree is the closed-loop J of its canonical simplified
//! form ([`fitness_tree`]): every back end (interpreter, JIT, emitted Rust)
//! runs that same tree, so all of them reproduce the same J bit for bit. The
//! simplified form matches the raw tree up to floating-point rounding
//! (docs/model.md §11); `servogp eval --raw` simulates the tree as written.
//! Under a symmetry constraint (`gp.symmetry`, docs/model.md §12.2) the
//! evaluator first turns each evolved tree into the tree of the control
//! actually applied ([`Symmetry::applied`]), so that tree's canonical form
//! is what the cache keys and every back end simulates.
//!
//! Two back ends ([`Backend`]):
//! - [`Backend::Interp`], the reference: each canonical tree interpreted
//!   and simulated alone by the scalar loop [`crate::sim::simulate`].
//! - [`Backend::Jit`], the default and the fast path: the batch's distinct
//!   canonical trees not already in the [`FitnessCache`] are compiled by
//!   Cranelift, [`LANES`] per JIT module as pair functions (two trees, two
//!   loops, one `f64x2` function; the modules of one batch compile in
//!   parallel and are freed as soon as their trees are simulated) that read
//!   their open-loop subtrees from columns ([`crate::eval::open_loop`]), and
//!   simulated [`LANES`] at a time in lockstep by [`crate::sim::closed_loop`]
//!   (a chunk of fewer than [`MIN_LANE_TREES`] trees one by one in the
//!   scalar loop, where lanes would cost more). A tree the JIT rejects is
//!   interpreted instead (same bits).

use std::borrow::Borrow;
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use codegen::jit::{JitBatch, JitController, PairBatch, PairController};
use codegen::{Controller, Interpreter, Signals, Symmetry, Tree};
use rayon::prelude::*;

use crate::engine::Evaluator;
use crate::eval::backend::Backend;
use crate::eval::cache::{DEFAULT_CACHE_BYTES, FitnessCache, TreeKey, lock_shared};
use crate::eval::open_loop::{OpenLoopColumns, OpenLoopStore};
use crate::sim::closed_loop::{LANES, LaneControllers, simulate_group, simulate_lanes};
use crate::sim::{Outcome, Scenario, TraceRow, simulate, simulate_traced};

/// The tree whose closed-loop J is a tree's fitness: its canonical simplified form.
pub fn fitness_tree(tree: &Tree) -> Tree {
    codegen::simplify(tree).to_tree()
}

/// Counts of the fast back end's work, for reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CacheStats {
    /// Trees handed to the evaluator.
    pub lookups: u64,
    /// Trees whose J came from the fitness cache.
    pub cache_hits: u64,
    /// Trees whose canonical form occurred earlier in the same batch (simulated once).
    pub duplicates: u64,
    /// Trees actually simulated.
    pub simulated: u64,
}

impl CacheStats {
    /// The share of trees not simulated, (cache hits + duplicates) / lookups (0 before any lookup).
    pub fn hit_rate(&self) -> f64 {
        if self.lookups == 0 {
            0.0
        } else {
            (self.cache_hits + self.duplicates) as f64 / self.lookups as f64
        }
    }
}

/// Simulates trees on the training scenarios and returns their fitness J
/// (on several scenarios, the mean of their J: [`Outcome::mean`]).
#[derive(Debug)]
pub struct SimEvaluator {
    /// The training scenarios, the configured trajectory first.
    scenarios: Vec<Scenario>,
    backend: Backend,
    /// Turns an evolved tree into the tree of the applied control.
    symmetry: Symmetry,
    cache: Mutex<FitnessCache>,
    /// Open-loop columns of each scenario, kept across generations.
    open_loop: Vec<OpenLoopStore>,
    lookups: AtomicU64,
    cache_hits: AtomicU64,
    duplicates: AtomicU64,
    simulated: AtomicU64,
}

impl SimEvaluator {
    /// An evaluator for `scenario` using `backend`.
    pub fn new(scenario: Scenario, backend: Backend) -> SimEvaluator {
        SimEvaluator::for_training(vec![scenario], backend)
    }

    /// An evaluator whose fitness is the mean J over `scenarios` (see
    /// [`Scenario::training`]; at least one), using `backend`.
    pub fn for_training(scenarios: Vec<Scenario>, backend: Backend) -> SimEvaluator {
        assert!(!scenarios.is_empty(), "an evaluator needs a scenario");
        SimEvaluator {
            open_loop: scenarios.iter().map(OpenLoopStore::for_scenario).collect(),
            scenarios,
            backend,
            symmetry: Symmetry::None,
            cache: Mutex::new(FitnessCache::new(DEFAULT_CACHE_BYTES)),
            lookups: AtomicU64::new(0),
            cache_hits: AtomicU64::new(0),
            duplicates: AtomicU64::new(0),
            simulated: AtomicU64::new(0),
        }
    }

    /// The evaluator for evolved trees whose applied control has `symmetry`
    /// (the default is [`Symmetry::None`], the tree itself).
    pub fn with_symmetry(mut self, symmetry: Symmetry) -> SimEvaluator {
        self.symmetry = symmetry;
        self
    }

    /// The tree of the control applied for the evolved `tree` (`tree` itself
    /// without a symmetry constraint).
    pub fn applied<'t>(&self, tree: &'t Tree) -> std::borrow::Cow<'t, Tree> {
        self.symmetry.applied(tree)
    }

    /// The tree simulated for the evolved `tree`: the canonical form of its applied tree.
    fn simulated_tree(&self, tree: &Tree) -> Tree {
        fitness_tree(&self.applied(tree))
    }

    /// The first training scenario, the configured trajectory's.
    pub fn scenario(&self) -> &Scenario {
        &self.scenarios[0]
    }

    /// Every training scenario, the configured trajectory's first.
    pub fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    /// The back end in use.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// What the fitness cache has done so far (all zero for the reference back end).
    pub fn cache_stats(&self) -> CacheStats {
        CacheStats {
            lookups: self.lookups.load(Ordering::Relaxed),
            cache_hits: self.cache_hits.load(Ordering::Relaxed),
            duplicates: self.duplicates.load(Ordering::Relaxed),
            simulated: self.simulated.load(Ordering::Relaxed),
        }
    }

    /// The full outcome (J, MSE, zero crossings) of one evolved tree: its
    /// applied tree simulated in its canonical form (over several
    /// scenarios, their [`Outcome::mean`]).
    pub fn outcome(&self, tree: &Tree) -> Outcome {
        training_outcome(&self.scenarios, &self.simulated_tree(tree), self.backend)
    }

    /// The fast path: canonical forms, cache, duplicates simulated once, JIT + lanes in parallel.
    fn evaluate_fast(&self, trees: &[&Tree]) -> Vec<f64> {
        let canonical: Vec<Tree> = trees
            .par_iter()
            .with_max_len(1)
            .map(|t| self.simulated_tree(t))
            .collect();
        let keys: Vec<TreeKey> = canonical.par_iter().map(TreeKey::of).collect();
        // Each tree's J is known (cached) or will be the outcome of slot s of
        // the batch; a canonical tree that occurs twice is simulated once.
        enum Source {
            Known(f64),
            Slot(usize),
        }
        let mut slot_of: HashMap<&TreeKey, usize> = HashMap::new();
        let mut to_simulate: Vec<usize> = Vec::new();
        let sources: Vec<Source> = {
            let mut cache = lock_shared(&self.cache);
            keys.iter()
                .enumerate()
                .map(|(i, key)| match cache.get(key) {
                    Some(j) => Source::Known(j),
                    None => match slot_of.entry(key) {
                        Entry::Occupied(slot) => Source::Slot(*slot.get()),
                        Entry::Vacant(slot) => {
                            slot.insert(to_simulate.len());
                            to_simulate.push(i);
                            Source::Slot(to_simulate.len() - 1)
                        }
                    },
                })
                .collect()
        };
        let batch: Vec<&Tree> = to_simulate.iter().map(|&i| &canonical[i]).collect();
        let sets: Vec<(&Scenario, &OpenLoopStore)> =
            self.scenarios.iter().zip(&self.open_loop).collect();
        let outcomes = simulate_parallel_with(&sets, &batch);
        {
            let mut cache = lock_shared(&self.cache);
            for (&i, outcome) in to_simulate.iter().zip(&outcomes) {
                cache.insert(keys[i].clone(), outcome.j);
            }
        }
        let cache_hits = sources
            .iter()
            .filter(|s| matches!(s, Source::Known(_)))
            .count();
        let count = |n: usize| n as u64;
        self.lookups
            .fetch_add(count(trees.len()), Ordering::Relaxed);
        self.cache_hits
            .fetch_add(count(cache_hits), Ordering::Relaxed);
        self.duplicates.fetch_add(
            count(trees.len() - cache_hits - to_simulate.len()),
            Ordering::Relaxed,
        );
        self.simulated
            .fetch_add(count(to_simulate.len()), Ordering::Relaxed);
        sources
            .iter()
            .map(|source| match *source {
                Source::Known(j) => j,
                Source::Slot(s) => outcomes[s].j,
            })
            .collect()
    }
}

impl Evaluator for SimEvaluator {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        match self.backend {
            // One tree per task: simulations cost about the same, and rayon's
            // work stealing evens out the rest.
            Backend::Interp => trees
                .par_iter()
                .with_max_len(1)
                .map(|t| self.outcome(t).j)
                .collect(),
            Backend::Jit => self.evaluate_fast(trees),
        }
    }

    /// The nodes of the simplified applied tree, the size every report calls "simplified".
    fn complexity(&self, trees: &[&Tree]) -> Vec<usize> {
        trees
            .par_iter()
            .with_max_len(1)
            .map(|t| self.simulated_tree(t).len())
            .collect()
    }

    /// The simplified applied tree: its constants are the gains that act
    /// (the linear part's coefficients and the remainder's constants).
    fn tuning_form(&self, tree: &Tree) -> Tree {
        self.simulated_tree(tree)
    }
}

/// A compiled controller, or the interpreter for a tree the JIT rejected.
#[derive(Debug)]
enum LaneController<'a> {
    Jit(JitController<'a>),
    Interp(Interpreter),
}

impl Controller for LaneController<'_> {
    #[inline]
    fn reset(&mut self) {
        match self {
            LaneController::Jit(c) => c.reset(),
            LaneController::Interp(c) => c.reset(),
        }
    }

    #[inline]
    fn step(&mut self, inputs: &Signals) -> f64 {
        match self {
            LaneController::Jit(c) => c.step(inputs),
            LaneController::Interp(c) => c.step(inputs),
        }
    }
}

/// One tree exactly as given (not simplified) on each of `scenarios`, on
/// `backend`'s path, as one outcome ([`Outcome::mean`]).
fn training_outcome(scenarios: &[Scenario], tree: &Tree, backend: Backend) -> Outcome {
    let outcomes: Vec<Outcome> = scenarios
        .iter()
        .map(|scn| simulate_with(scn, tree, backend))
        .collect();
    Outcome::mean(&outcomes)
}

/// One tree exactly as given (not simplified), on `backend`'s path.
pub fn simulate_with(scn: &Scenario, tree: &Tree, backend: Backend) -> Outcome {
    match backend {
        Backend::Interp => simulate(scn, &mut Interpreter::new(tree)),
        Backend::Jit => simulate_fastest(scn, &[tree])[0],
    }
}

/// [`simulate_with`] recording the trace (the scalar loop with `backend`'s controller).
pub fn simulate_traced_with(
    scn: &Scenario,
    tree: &Tree,
    backend: Backend,
) -> (Outcome, Vec<TraceRow>) {
    let compiled = match backend {
        Backend::Interp => None,
        Backend::Jit => JitBatch::compile(&[tree]).ok(),
    };
    match &compiled {
        Some(batch) => simulate_traced(scn, &mut batch.function(0).controller()),
        None => simulate_traced(scn, &mut Interpreter::new(tree)),
    }
}

/// The trees of `trees`, by reference (the paths take owned trees or references).
fn tree_refs<T: Borrow<Tree>>(trees: &[T]) -> Vec<&Tree> {
    trees.iter().map(|t| t.borrow()).collect()
}

/// The reference path: each tree interpreted and simulated by the scalar loop, in order.
pub fn simulate_reference<T: Borrow<Tree>>(scn: &Scenario, trees: &[T]) -> Vec<Outcome> {
    trees
        .iter()
        .map(|t| simulate(scn, &mut Interpreter::new(t.borrow())))
        .collect()
}

/// JIT-compiled trees (one module for all) with the scalar loop, in order.
pub fn simulate_jit_scalar<T: Borrow<Tree>>(scn: &Scenario, trees: &[T]) -> Vec<Outcome> {
    let refs = tree_refs(trees);
    match JitBatch::compile(&refs) {
        Ok(batch) => batch
            .functions()
            .map(|f| simulate(scn, &mut f.controller()))
            .collect(),
        Err(_) => simulate_reference(scn, &refs),
    }
}

/// The fastest path on the current thread: [`LANES`] trees per JIT module,
/// simulated in lockstep, the columns of their open-loop subtrees computed
/// once for the call (a last chunk of fewer than [`MIN_LANE_TREES`] trees
/// in the scalar loop).
pub fn simulate_fastest<T: Borrow<Tree>>(scn: &Scenario, trees: &[T]) -> Vec<Outcome> {
    let refs = tree_refs(trees);
    let store = OpenLoopStore::for_scenario(scn);
    refs.chunks(LANES)
        .flat_map(|chunk| simulate_chunk(&[(scn, &store)], chunk))
        .collect()
}

/// The fastest path on all rayon threads: chunks of [`LANES`] trees compiled and simulated in parallel.
pub fn simulate_fastest_parallel<T: Borrow<Tree> + Sync>(
    scn: &Scenario,
    trees: &[T],
) -> Vec<Outcome> {
    simulate_parallel_with(&[(scn, &OpenLoopStore::for_scenario(scn))], trees)
}

/// [`simulate_fastest_parallel`] on several training scenarios (see
/// [`Scenario::training`]): each chunk compiled once and simulated on every
/// scenario, one outcome per tree ([`Outcome::mean`]).
pub fn simulate_training_parallel<T: Borrow<Tree> + Sync>(
    scenarios: &[Scenario],
    trees: &[T],
) -> Vec<Outcome> {
    let stores: Vec<OpenLoopStore> = scenarios.iter().map(OpenLoopStore::for_scenario).collect();
    let sets: Vec<(&Scenario, &OpenLoopStore)> = scenarios.iter().zip(&stores).collect();
    simulate_parallel_with(&sets, trees)
}

/// [`simulate_fastest_parallel`] on each scenario of `sets` with the
/// open-loop columns kept in its store, as one outcome per tree
/// ([`Outcome::mean`]).
fn simulate_parallel_with<T: Borrow<Tree> + Sync>(
    sets: &[(&Scenario, &OpenLoopStore)],
    trees: &[T],
) -> Vec<Outcome> {
    let refs = tree_refs(trees);
    // Smaller chunks when the batch is small, so both threads get work.
    let threads = rayon::current_num_threads().max(1);
    let chunk = refs.len().div_ceil(threads).clamp(1, LANES);
    let parts: Vec<Vec<Outcome>> = refs
        .par_chunks(chunk)
        .with_max_len(1)
        .map(|c| simulate_chunk(sets, c))
        .collect();
    parts.into_iter().flatten().collect()
}

/// The fewest trees a chunk simulates in lockstep lanes; a smaller chunk
/// runs each tree in the scalar loop. A lane group advances all [`LANES`]
/// plants whatever its trees: on an AVX-512 Xeon it costs about as much as
/// six scalar plants, and `servogp bench --limit N --threads 1` broke even
/// between 6 and 8 trees (one tree: 15 times slower in lanes). Every path
/// gives the same bits, so this changes only speed.
pub const MIN_LANE_TREES: usize = 8;

/// Compiles up to [`LANES`] trees into one JIT module, as pair functions
/// (an odd last tree paired with itself, its second root then costing
/// nothing) that read the chunk's open-loop subtrees from their columns,
/// and simulates them in lockstep; fewer than [`MIN_LANE_TREES`] trees are
/// simulated one by one in the scalar loop instead. The trees are compiled
/// once and simulated on each scenario of `sets` (with its open-loop
/// columns), the outcomes combined per tree ([`Outcome::mean`]).
fn simulate_chunk(sets: &[(&Scenario, &OpenLoopStore)], trees: &[&Tree]) -> Vec<Outcome> {
    let scenarios: Vec<&Scenario> = sets.iter().map(|&(scn, _)| scn).collect();
    if trees.len() < MIN_LANE_TREES {
        return simulate_singles(&scenarios, trees, Plants::Scalar);
    }
    // Consecutive trees: pairing by shared subtrees measured no faster.
    let lanes: Vec<[usize; 2]> = (0..trees.len())
        .step_by(2)
        .map(|i| [i, (i + 1).min(trees.len() - 1)])
        .collect();
    let pairs: Vec<[&Tree; 2]> = lanes.iter().map(|&[i, j]| [trees[i], trees[j]]).collect();
    // The subtrees depend on the trees alone, so every scenario's columns
    // come in the same order and one compiled batch reads any of them.
    let columns: Vec<OpenLoopColumns> = sets
        .iter()
        .map(|&(_, store)| OpenLoopColumns::of(trees, store))
        .collect();
    match PairBatch::compile_reading_open_loop(&pairs, &columns[0].subtrees()) {
        Ok(batch) => mean_per_tree(
            sets.iter()
                .zip(&columns)
                .map(|(&(scn, _), open_loop)| {
                    let mut group = PairedLanes {
                        pairs: (0..batch.len()).map(|p| batch.controller(p)).collect(),
                        lanes: lanes.clone(),
                        count: trees.len(),
                        open_loop,
                    };
                    simulate_group(scn, &mut group)
                })
                .collect(),
        ),
        Err(_) => simulate_singles(&scenarios, trees, Plants::Lanes),
    }
}

/// The outcome of each tree over several scenarios, from the outcomes of
/// all trees on each scenario ([`Outcome::mean`]; one scenario's as they are).
fn mean_per_tree(mut per_scenario: Vec<Vec<Outcome>>) -> Vec<Outcome> {
    if per_scenario.len() == 1 {
        return per_scenario.pop().expect("one scenario");
    }
    (0..per_scenario[0].len())
        .map(|tree| {
            let outcomes: Vec<Outcome> = per_scenario.iter().map(|o| o[tree]).collect();
            Outcome::mean(&outcomes)
        })
        .collect()
}

/// How [`simulate_singles`] runs the plants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Plants {
    /// In lockstep, [`LANES`] at a time.
    Lanes,
    /// One loop at a time, in the scalar loop.
    Scalar,
}

/// Each tree compiled alone, or interpreted where the JIT rejects it (e.g.
/// over its node limit, or in a chunk the pair JIT rejects), and simulated
/// on each of `scenarios` (the outcomes combined per tree).
fn simulate_singles(scenarios: &[&Scenario], trees: &[&Tree], plants: Plants) -> Vec<Outcome> {
    let singles: Vec<Option<JitBatch>> =
        trees.iter().map(|t| JitBatch::compile(&[t]).ok()).collect();
    let mut controllers: Vec<LaneController<'_>> = trees
        .iter()
        .zip(&singles)
        .map(|(t, b)| match b {
            Some(batch) => LaneController::Jit(batch.function(0).controller()),
            None => LaneController::Interp(Interpreter::new(t)),
        })
        .collect();
    mean_per_tree(
        scenarios
            .iter()
            .map(|scn| match plants {
                Plants::Lanes => simulate_lanes(scn, &mut controllers),
                Plants::Scalar => controllers.iter_mut().map(|c| simulate(scn, c)).collect(),
            })
            .collect(),
    )
}

/// Lanes run by pair functions: pair `p` drives lanes `lanes[p]` (both the
/// same lane for a tree paired with itself), reading the rows of `open_loop`.
struct PairedLanes<'a> {
    pairs: Vec<PairController<'a>>,
    lanes: Vec<[usize; 2]>,
    count: usize,
    open_loop: &'a OpenLoopColumns,
}

impl LaneControllers for PairedLanes<'_> {
    fn lanes(&self) -> usize {
        self.count
    }

    fn reset(&mut self) {
        self.pairs.iter_mut().for_each(PairController::reset);
    }

    #[inline]
    fn step(&mut self, cycle: usize, inputs: &[Signals], done: &[bool], outputs: &mut [f64]) {
        let row = self.open_loop.row(cycle);
        for (pair, &[i, j]) in self.pairs.iter_mut().zip(&self.lanes) {
            if done[i] && done[j] {
                continue;
            }
            let [x, y] = pair.step([&inputs[i], &inputs[j]], row);
            outputs[i] = x;
            if j != i {
                outputs[j] = y;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::params::ServoParams;

    fn trees() -> Vec<Tree> {
        [
            "(- (* 600 (- R P)) (* 40 V))",
            "(+ (* 27 (- R P)) (U (S V)))",
            "(- (* 600 (- R P)) (* 40 V))",
            "(/ 1 (- P P))",
            "(* 1000 (- R P))",
            "(I (- R P) 10 (- 0 10))",
            "(+ (- (* 600 (- R P)) (* 40 V)) 0)",
        ]
        .iter()
        .map(|s| codegen::parse(s).unwrap())
        .collect()
    }

    /// The usual trees, and some with open-loop subtrees (read from columns).
    fn trees_with_open_loop_parts() -> Vec<Tree> {
        let mut trees = trees();
        trees.extend(
            [
                "(+ (* 20 (- (S (* 3 R)) P)) (* (U (S R)) (- R V)))",
                "(- (* 500 (- (U (U R)) P)) (/ V (S (+ R 1))))",
                "(* (S (* 3 R)) (I (- (U R) P) 8 (- 0 8)))",
            ]
            .iter()
            .map(|s| codegen::parse(s).unwrap()),
        );
        trees
    }

    /// Every path of the fast back end on `scenarios` against the mean of
    /// the reference outcomes on each, bit for bit.
    fn assert_paths_give_the_reference(scenarios: &[Scenario]) {
        let trees = trees_with_open_loop_parts();
        let refs: Vec<&Tree> = trees.iter().collect();
        // Enough trees for the chunk to run in lanes.
        assert!(refs.len() >= MIN_LANE_TREES);
        let small = &refs[..MIN_LANE_TREES - 1];
        let per_scenario: Vec<Vec<Outcome>> = scenarios
            .iter()
            .map(|scn| simulate_reference(scn, &refs))
            .collect();
        let reference = mean_per_tree(per_scenario);
        let stores: Vec<OpenLoopStore> =
            scenarios.iter().map(OpenLoopStore::for_scenario).collect();
        let sets: Vec<(&Scenario, &OpenLoopStore)> = scenarios.iter().zip(&stores).collect();
        let plain: Vec<&Scenario> = scenarios.iter().collect();
        for (name, count, outcomes) in [
            ("pairs", refs.len(), simulate_chunk(&sets, &refs)),
            (
                "singles in lanes",
                refs.len(),
                simulate_singles(&plain, &refs, Plants::Lanes),
            ),
            (
                "singles, scalar",
                refs.len(),
                simulate_singles(&plain, &refs, Plants::Scalar),
            ),
            (
                "a chunk too small for lanes",
                small.len(),
                simulate_chunk(&sets, small),
            ),
            (
                "in parallel",
                refs.len(),
                simulate_parallel_with(&sets, &refs),
            ),
        ] {
            assert_eq!(outcomes.len(), count, "{name}");
            for (i, (got, want)) in outcomes.iter().zip(&reference).enumerate() {
                assert_eq!(got.bits(), want.bits(), "{name}, tree {i}");
            }
        }
    }

    #[test]
    fn pairs_and_singles_give_the_reference_outcomes() {
        assert_paths_give_the_reference(&[Scenario::new(&ServoParams::default()).unwrap()]);
    }

    #[test]
    fn several_training_trajectories_give_the_mean_of_their_outcomes() {
        let servo = ServoParams {
            extra_trajectories: vec![
                crate::sim::params::TrajectoryParams {
                    slope: 0.05,
                    ..Default::default()
                },
                crate::sim::params::TrajectoryParams {
                    kind: crate::sim::params::TrajectoryKind::CompositeA,
                    ..Default::default()
                },
            ],
            ..ServoParams::default()
        };
        let training = Scenario::training(&servo).unwrap();
        assert_eq!(training.len(), 3);
        assert_eq!(training[2].cycles(), 16_000, "composite (a) lasts 16 s");
        assert_paths_give_the_reference(&training);
        // Through the evaluator, on both back ends, with J the mean of each J.
        let trees = trees_with_open_loop_parts();
        let refs: Vec<&Tree> = trees.iter().collect();
        let fast = SimEvaluator::for_training(training.clone(), Backend::Jit).evaluate(&refs);
        let reference =
            SimEvaluator::for_training(training.clone(), Backend::Interp).evaluate(&refs);
        for (i, tree) in trees.iter().enumerate() {
            let each: Vec<f64> = training
                .iter()
                .map(|scn| SimEvaluator::new(scn.clone(), Backend::Interp).evaluate(&[tree])[0])
                .collect();
            let mean = each.iter().sum::<f64>() / 3.0;
            assert_eq!(fast[i].to_bits(), mean.to_bits(), "tree {i}");
            assert_eq!(reference[i].to_bits(), mean.to_bits(), "tree {i}");
        }
        // The same trajectory twice is the paper's fitness exactly.
        let once = Scenario::new(&ServoParams::default()).unwrap();
        let twice = SimEvaluator::for_training(vec![once.clone(), once.clone()], Backend::Jit)
            .evaluate(&refs);
        let single = SimEvaluator::new(once, Backend::Jit).evaluate(&refs);
        assert_eq!(
            twice.iter().map(|j| j.to_bits()).collect::<Vec<_>>(),
            single.iter().map(|j| j.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn back_ends_agree_and_cache_counts_hits() {
        let scn = Scenario::new(&ServoParams::default()).unwrap();
        let trees = trees();
        let refs: Vec<&Tree> = trees.iter().collect();
        let reference = SimEvaluator::new(scn.clone(), Backend::Interp).evaluate(&refs);
        let fast = SimEvaluator::new(scn, Backend::Jit);
        let first = fast.evaluate(&refs);
        let second = fast.evaluate(&refs);
        for i in 0..trees.len() {
            assert_eq!(reference[i].to_bits(), first[i].to_bits(), "tree {i}");
            assert_eq!(reference[i].to_bits(), second[i].to_bits(), "tree {i}");
        }
        // Trees 0, 2 and 6 share a canonical form: 5 distinct out of 7, then all cached.
        let stats = fast.cache_stats();
        assert_eq!(stats.lookups, 14);
        assert_eq!(stats.simulated, 5);
        assert_eq!(stats.duplicates, 2);
        assert_eq!(stats.cache_hits, 7);
    }

    #[test]
    fn under_a_symmetry_every_back_end_simulates_the_applied_tree() {
        let scn = Scenario::new(&ServoParams::default()).unwrap();
        let evolved = trees();
        let applied: Vec<Tree> = evolved
            .iter()
            .map(codegen::lang::symmetry::odd_part)
            .collect();
        let want = SimEvaluator::new(scn.clone(), Backend::Interp)
            .evaluate(&applied.iter().collect::<Vec<_>>());
        let refs: Vec<&Tree> = evolved.iter().collect();
        for backend in [Backend::Interp, Backend::Jit] {
            let odd = SimEvaluator::new(scn.clone(), backend).with_symmetry(Symmetry::Odd);
            let got = odd.evaluate(&refs);
            for i in 0..evolved.len() {
                assert_eq!(got[i].to_bits(), want[i].to_bits(), "{backend:?}, tree {i}");
                assert_eq!(odd.outcome(&evolved[i]).j.to_bits(), want[i].to_bits());
            }
            assert_eq!(*odd.applied(&evolved[1]), applied[1]);
        }
        // What is simulated changes: (* 1000 (- R P)) is odd, an offset of 1 is not.
        let plain = SimEvaluator::new(scn.clone(), Backend::Interp);
        let odd = SimEvaluator::new(scn, Backend::Interp).with_symmetry(Symmetry::Odd);
        for (expr, same) in [
            ("(* 1000 (- R P))", true),
            ("(+ 1 (* 1000 (- R P)))", false),
        ] {
            let tree = codegen::parse(expr).unwrap();
            let (j, j_odd) = (plain.outcome(&tree).j, odd.outcome(&tree).j);
            assert_eq!(
                j.to_bits() == j_odd.to_bits(),
                same,
                "{expr}: {j:e}, odd {j_odd:e}"
            );
        }
    }
}
