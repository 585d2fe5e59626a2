//! Constant tuning (docs/model.md §13.1): the numeric constants of trees
//! tuned by Nelder–Mead on the closed-loop J, many trees at once.
//!
//! The first `max_constants` constants of a start tree in prefix order are
//! the search's coordinates; argmin's [`NelderMead`] moves them, from
//! fminsearch's initial simplex (5 % of each constant, 0.00025 for a zero),
//! restarting from the best point when it converges with budget left. J is
//! non-smooth (if-else, sine, delays, the penalty), so nothing but J values
//! is used. Each start tree's search runs on its own scoped thread, whose
//! cost function hands its candidate tree to the calling thread and waits;
//! the calling thread evaluates the candidates of all searches in one batch
//! (the evaluator is fastest on batches) and answers them. A search sees
//! only its own J values and evaluation is a pure function of the tree, so
//! a result never depends on the batch or the thread count. Every search
//! keeps its own record of the best point it evaluated, so the result never
//! depends on what argmin returns; tuning keeps a start tree when it finds
//! nothing strictly better than its fitness to beat, so it never makes a
//! tree worse.
//!
//! Damping completion ([`damping_candidates`]) gives a search a second
//! start: the tree with a velocity term in front, its gain picked by a
//! scan, because the damping a proportional controller lacks is a term the
//! tree does not have and no small step of the simplex could add
//! (docs/model.md §13.1).

use std::cell::RefCell;
use std::sync::mpsc::{Receiver, Sender, channel};

use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::neldermead::NelderMead;
use codegen::{Node, Signal, Tree, simplify};

use super::evaluator::{Evaluator, evaluate_checked};

/// How much one tuning may do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TuneSettings {
    /// Evaluations of the closed-loop J one tree's tuning may spend in all
    /// (the start included), and as much again its damping completion;
    /// at least 2.
    pub evaluations: usize,
    /// Constants tuned at most: the first ones in prefix order; at least 1.
    pub max_constants: usize,
    /// Damping completion ([`damping_candidates`], [`tune_constants`]):
    /// a tree it applies to is also tuned from its best damped candidate.
    pub damping: bool,
}

/// The result of tuning one tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuned {
    /// The best tree found: the start tree with tuned constants if that
    /// beat the fitness to beat, else the start tree unchanged.
    pub tree: Tree,
    /// Its J under the evaluator (the fitness to beat if not improved).
    pub fitness: f64,
    /// Evaluations spent.
    pub evaluations: u64,
    /// Whether `fitness` is below the fitness to beat.
    pub improved: bool,
}

/// The initial simplex's step along a constant, relative to it (fminsearch's).
const RELATIVE_STEP: f64 = 0.05;
/// The initial simplex's step along a constant that is 0 (fminsearch's).
const ZERO_STEP: f64 = 0.00025;

/// How many constants tuning `tree` under `settings` moves: the tree's
/// constants, at most `max_constants`, and at most `evaluations − 1`, so
/// that the initial simplex (one point more than constants) fits the budget.
pub fn constants_tuned(tree: &Tree, settings: &TuneSettings) -> usize {
    let constants = tree
        .nodes()
        .iter()
        .filter(|n| matches!(n, Node::Const(_)))
        .count();
    constants
        .min(settings.max_constants)
        .min(settings.evaluations.saturating_sub(1))
}

/// The velocity gains damping completion tries, in this order.
pub const DAMPING_SCAN: [f64; 7] = [-1.0, -3.0, -10.0, -30.0, -100.0, -300.0, -1000.0];

/// Damping completion's candidates for `tree` (a tuning form): the tree
/// with a velocity term in front, `(+ (* c V) tree)`, one per gain `c` of
/// [`DAMPING_SCAN`] (so `c` is the first constant the search moves).
/// `None` when the tree's canonical form already has damping: a
/// current-velocity term of negative coefficient in its linear part.
pub fn damping_candidates(tree: &Tree) -> Option<Vec<Tree>> {
    let damped = simplify(tree)
        .linear
        .iter()
        .any(|t| t.signal == Signal::V && t.delay == 0 && t.coef < 0.0);
    if damped {
        return None;
    }
    let with = |c: f64| {
        let mut nodes = vec![Node::Add, Node::Mul, Node::Const(c), Node::Input(Signal::V)];
        nodes.extend_from_slice(tree.nodes());
        Tree::from_prefix(nodes).expect("a sum of two trees")
    };
    Some(DAMPING_SCAN.iter().map(|&c| with(c)).collect())
}

/// The candidates of `tree`'s damping completion under `settings`: `None`
/// when completion is off, the budget leaves no room for a scan and a
/// search (two evaluations after it), or [`damping_candidates`] finds
/// damping already.
pub fn completion_of(tree: &Tree, settings: &TuneSettings) -> Option<Vec<Tree>> {
    let room = settings.evaluations >= DAMPING_SCAN.len() + 2;
    (settings.damping && room)
        .then(|| damping_candidates(tree))
        .flatten()
}

/// Tunes each start tree `(tree, fitness to beat)`. With damping
/// completion, a tree [`damping_candidates`] applies to is also tuned from
/// a second start: its candidates are evaluated in one batch first, and
/// the one of lowest J (the earlier among equals) is tuned with the rest
/// of the tree's budget, beside the tree itself. Per tree the better
/// improvement is kept (the tree's own start first among equals) and the
/// evaluations of both starts and the scan are counted. `on_round` is
/// called after each batch of evaluations with the evaluations spent so
/// far in all.
///
/// # Panics
///
/// If the evaluator breaks its contract by returning a different number
/// of fitnesses than trees (as [`super::Engine::step`] does).
pub fn tune_constants(
    evaluator: &dyn Evaluator,
    starts: &[(Tree, f64)],
    settings: &TuneSettings,
    on_round: &mut dyn FnMut(u64),
) -> Vec<Tuned> {
    // The scans, one batch for all trees; a scan leaves the search at
    // least two evaluations (a start and one more point).
    let scan = DAMPING_SCAN.len();
    let scanned: Vec<Option<Vec<Tree>>> = starts
        .iter()
        .map(|(tree, _)| completion_of(tree, settings))
        .collect();
    let candidates: Vec<&Tree> = scanned.iter().flatten().flatten().collect();
    let mut scan_js = if candidates.is_empty() {
        Vec::new()
    } else {
        let js = evaluate_checked(evaluator, &candidates);
        on_round(js.len() as u64);
        js
    }
    .into_iter();
    let spent_on_scans = candidates.len() as u64;

    let mut all: Vec<(Tree, f64)> = Vec::new();
    let mut budgets: Vec<usize> = Vec::new();
    let mut owners: Vec<usize> = Vec::new();
    for (owner, ((tree, to_beat), scanned)) in starts.iter().zip(scanned).enumerate() {
        all.push((tree.clone(), *to_beat));
        budgets.push(settings.evaluations);
        owners.push(owner);
        if let Some(trees) = scanned {
            let js: Vec<f64> = scan_js.by_ref().take(trees.len()).collect();
            let lowest = (0..trees.len())
                .min_by(|&a, &b| nan_last(js[a]).total_cmp(&nan_last(js[b])))
                .expect("a scan has candidates");
            let mut best = trees;
            all.push((best.swap_remove(lowest), *to_beat));
            budgets.push(settings.evaluations - scan);
            owners.push(owner);
        }
    }
    let mut best: Vec<Option<Tuned>> = vec![None; starts.len()];
    let mut offset_rounds = |spent: u64| on_round(spent_on_scans + spent);
    let tuned = tune_each(evaluator, &all, &budgets, settings, &mut offset_rounds);
    for ((owner, tuned), budget) in owners.into_iter().zip(tuned).zip(&budgets) {
        best[owner] = Some(match best[owner].take() {
            None => tuned,
            Some(kept) => {
                // The completion's start, after its scan.
                let evaluations =
                    kept.evaluations + tuned.evaluations + (settings.evaluations - budget) as u64;
                let winner = if tuned.improved && tuned.fitness < kept.fitness {
                    tuned
                } else {
                    kept
                };
                Tuned {
                    evaluations,
                    ..winner
                }
            }
        });
    }
    best.into_iter()
        .map(|t| t.expect("every tree has its own start"))
        .collect()
}

/// J for comparisons, NaN counted as +∞ (as tuning counts it).
fn nan_last(j: f64) -> f64 {
    if j.is_nan() { f64::INFINITY } else { j }
}

/// Tunes each start tree `(tree, fitness to beat)` from itself alone,
/// each with its own budget of evaluations.
fn tune_each(
    evaluator: &dyn Evaluator,
    starts: &[(Tree, f64)],
    budgets: &[usize],
    settings: &TuneSettings,
    on_round: &mut dyn FnMut(u64),
) -> Vec<Tuned> {
    let searches: Vec<Option<Search<'_>>> = starts
        .iter()
        .zip(budgets)
        .map(|((tree, _), &evaluations)| {
            let own = TuneSettings {
                evaluations,
                ..*settings
            };
            Search::of(tree, &own)
        })
        .collect();
    let found = std::thread::scope(|scope| {
        let (requests, inbox) = channel::<Request>();
        let mut replies: Vec<Option<Sender<f64>>> = vec![None; starts.len()];
        let mut handles = Vec::new();
        for (index, search) in searches.iter().enumerate() {
            let Some(search) = search else { continue };
            let (reply, answers) = channel();
            replies[index] = Some(reply);
            let link = Link {
                index,
                requests: requests.clone(),
                answers,
            };
            handles.push((index, scope.spawn(move || search.run(link))));
        }
        drop(requests);
        coordinate(evaluator, &inbox, &replies, handles.len(), on_round);
        let mut found: Vec<Option<Found>> = vec![None; starts.len()];
        for (index, handle) in handles {
            match handle.join() {
                Ok(f) => found[index] = Some(f),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        found
    });
    starts
        .iter()
        .zip(searches)
        .zip(found)
        .map(|(((tree, to_beat), search), found)| match (search, found) {
            (Some(search), Some(f)) if f.fitness < *to_beat => Tuned {
                tree: search.tree_with(&f.point),
                fitness: f.fitness,
                evaluations: f.evaluations,
                improved: true,
            },
            (_, found) => Tuned {
                tree: tree.clone(),
                fitness: *to_beat,
                evaluations: found.map_or(0, |f| f.evaluations),
                improved: false,
            },
        })
        .collect()
}

/// The calling thread's part: waits until each of the `running` searches
/// has submitted its next candidate or finished, evaluates the candidates
/// in one batch, answers each, reports the round; until all are finished.
fn coordinate(
    evaluator: &dyn Evaluator,
    inbox: &Receiver<Request>,
    replies: &[Option<Sender<f64>>],
    mut running: usize,
    on_round: &mut dyn FnMut(u64),
) {
    let mut spent = 0u64;
    while running > 0 {
        let mut round: Vec<(usize, Option<Tree>)> = Vec::with_capacity(running);
        while round.len() < running {
            match inbox.recv() {
                Ok(Request::Candidate { index, tree }) => round.push((index, tree)),
                Ok(Request::Finished) => running -= 1,
                // Every search is gone (cannot happen: each says it finished).
                Err(_) => running = round.len(),
            }
        }
        if round.is_empty() {
            break;
        }
        // In start order, so a round's batch does not depend on arrival order.
        round.sort_by_key(|&(index, _)| index);
        let trees: Vec<&Tree> = round.iter().filter_map(|(_, t)| t.as_ref()).collect();
        let mut fitness = if trees.is_empty() {
            Vec::new()
        } else {
            evaluate_checked(evaluator, &trees)
        };
        fitness.reverse();
        for (index, tree) in &round {
            let j = match tree {
                Some(_) => fitness.pop().expect("one fitness per tree"),
                None => f64::INFINITY,
            };
            if let Some(reply) = &replies[*index] {
                // A search that has gone away needs no answer.
                let _ = reply.send(j);
            }
        }
        spent += round.len() as u64;
        on_round(spent);
    }
}

/// What a search thread tells the calling thread.
enum Request {
    /// Its next candidate, to be answered with its J; `None` for a point
    /// with a non-finite constant, which counts as an evaluation of +∞
    /// (such a tree could be neither printed nor stored) but is not simulated.
    Candidate { index: usize, tree: Option<Tree> },
    /// It will submit nothing more.
    Finished,
}

/// A search thread's end of the channels.
struct Link {
    index: usize,
    requests: Sender<Request>,
    answers: Receiver<f64>,
}

impl Link {
    /// The J of `tree` from the calling thread; `None` once it is gone.
    fn ask(&self, tree: Option<Tree>) -> Option<f64> {
        let request = Request::Candidate {
            index: self.index,
            tree,
        };
        self.requests.send(request).ok()?;
        self.answers.recv().ok()
    }
}

impl Drop for Link {
    /// Says the search is finished however its thread ends, so the calling
    /// thread never waits for a candidate that will not come.
    fn drop(&mut self) {
        let _ = self.requests.send(Request::Finished);
    }
}

/// One start tree's search: where its tuned constants are and where they start.
#[derive(Debug)]
struct Search<'t> {
    tree: &'t Tree,
    /// Node indices of the tuned constants, in prefix order.
    slots: Vec<usize>,
    /// Their values in the start tree.
    start: Vec<f64>,
    budget: u64,
}

/// The best point a search evaluated, its J, and the evaluations it spent.
#[derive(Clone, Debug)]
struct Found {
    point: Vec<f64>,
    fitness: f64,
    evaluations: u64,
}

impl<'t> Search<'t> {
    /// The search for `tree`, or `None` when it has no constant to tune.
    fn of(tree: &'t Tree, settings: &TuneSettings) -> Option<Search<'t>> {
        let dims = constants_tuned(tree, settings);
        if dims == 0 {
            return None;
        }
        let (slots, start) = tree
            .nodes()
            .iter()
            .enumerate()
            .filter_map(|(i, n)| match n {
                Node::Const(c) => Some((i, *c)),
                _ => None,
            })
            .take(dims)
            .unzip();
        Some(Search {
            tree,
            slots,
            start,
            budget: settings.evaluations as u64,
        })
    }

    /// The start tree with the tuned constants set to `point`.
    fn tree_with(&self, point: &[f64]) -> Tree {
        let mut nodes = self.tree.nodes().to_vec();
        for (&slot, &c) in self.slots.iter().zip(point) {
            nodes[slot] = Node::Const(c);
        }
        Tree::from_prefix(nodes).expect("the start tree's shape with other constants")
    }

    /// Nelder–Mead from the start, restarted from the best point while it
    /// converges with budget left and the last run improved on the best (a
    /// run from the same point would repeat the last one exactly).
    fn run(&self, link: Link) -> Found {
        let progress = RefCell::new(Progress {
            link,
            budget: self.budget,
            spent: 0,
            best: None,
            init_calls: 0,
            known: None,
            gone: false,
        });
        let mut from = self.start.clone();
        loop {
            let best_before = progress.borrow().best_fitness();
            let simplex = initial_simplex(&from);
            progress.borrow_mut().begin(simplex.len());
            let cost = Cost {
                search: self,
                progress: &progress,
            };
            // An error is the spent budget (or the calling thread gone); the
            // best point is in `progress` either way.
            let converged = Executor::new(cost, NelderMead::new(simplex)).run().is_ok();
            let mut p = progress.borrow_mut();
            let improved = p.best_fitness() < best_before;
            if !converged || p.gone || p.spent >= p.budget || !improved {
                break;
            }
            let (point, fitness) = p.best.clone().expect("an improved run has a best");
            p.known = Some(fitness);
            from = point;
        }
        let p = progress.into_inner();
        let (point, fitness) = p.best.unwrap_or((self.start.clone(), f64::INFINITY));
        Found {
            point,
            fitness,
            evaluations: p.spent,
        }
    }
}

/// fminsearch's initial simplex around `x`: `x`, then `x` with each
/// coordinate in turn moved by 5 % of itself (by 0.00025 if it is 0).
fn initial_simplex(x: &[f64]) -> Vec<Vec<f64>> {
    let mut simplex = vec![x.to_vec()];
    for i in 0..x.len() {
        let mut vertex = x.to_vec();
        vertex[i] = if x[i] == 0.0 {
            ZERO_STEP
        } else {
            x[i] + RELATIVE_STEP * x[i].abs()
        };
        simplex.push(vertex);
    }
    simplex
}

/// What a search has done so far, shared by its cost function's calls.
struct Progress {
    link: Link,
    budget: u64,
    spent: u64,
    /// The best point evaluated and its J; the earliest among equal J.
    best: Option<(Vec<f64>, f64)>,
    /// Calls of the current run's initial simplex still to come: argmin
    /// unwraps them, so they must not fail.
    init_calls: usize,
    /// The J of the current run's first vertex, when it is the best point
    /// already evaluated (a restart), so it is not evaluated again.
    known: Option<f64>,
    /// The calling thread went away: every further J is a placeholder.
    gone: bool,
}

impl Progress {
    fn best_fitness(&self) -> f64 {
        self.best.as_ref().map_or(f64::INFINITY, |b| b.1)
    }

    /// A run with a simplex of `vertices` points starts.
    fn begin(&mut self, vertices: usize) {
        self.init_calls = vertices;
    }
}

/// The cost function argmin calls: J of the start tree with the point's constants.
struct Cost<'s, 't> {
    search: &'s Search<'t>,
    progress: &'s RefCell<Progress>,
}

impl CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, point: &Vec<f64>) -> Result<f64, ArgminError> {
        let mut p = self.progress.borrow_mut();
        let in_init = p.init_calls > 0;
        if in_init {
            p.init_calls -= 1;
            if let Some(known) = p.known.take() {
                return Ok(known);
            }
        }
        if p.gone || p.spent >= p.budget {
            // The initial simplex must be completed: its points past the
            // budget get a J that is never recorded; any later call ends the run.
            return if in_init {
                Ok(f64::INFINITY)
            } else {
                Err(ArgminError::msg("the evaluation budget is spent"))
            };
        }
        let tree = point
            .iter()
            .all(|c| c.is_finite())
            .then(|| self.search.tree_with(point));
        let Some(j) = p.link.ask(tree) else {
            p.gone = true;
            return if in_init {
                Ok(f64::INFINITY)
            } else {
                Err(ArgminError::msg("tuning was abandoned"))
            };
        };
        p.spent += 1;
        let j = if j.is_nan() { f64::INFINITY } else { j };
        if p.best.as_ref().is_none_or(|b| j < b.1) {
            p.best = Some((point.clone(), j));
        }
        Ok(j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Damping completion's candidates for `expr`, printed.
    fn candidates(expr: &str) -> Option<Vec<String>> {
        damping_candidates(&tree(expr)).map(|ts| ts.iter().map(Tree::to_string).collect())
    }

    #[test]
    fn damping_candidates_put_each_scanned_gain_on_v_in_front() {
        let got = candidates("(* 105 (- R P))").unwrap();
        let want: Vec<String> = DAMPING_SCAN
            .iter()
            .map(|c| format!("(+ (* {} V) (* 105 (- R P)))", c))
            .collect();
        assert_eq!(got, want);
        // V in the nonlinear part, delayed only, or with a positive
        // coefficient: still no damping term.
        assert!(candidates("(+ (U V) (S V))").is_some());
        assert!(candidates("(+ (* 2 V) (* 9 (- R P)))").is_some());
    }

    #[test]
    fn damping_candidates_leave_a_tree_with_a_velocity_term_alone() {
        assert_eq!(candidates("(- (* 9 (- R P)) (* 2 V))"), None);
        assert_eq!(candidates("(- (S R) (* 2 (+ V C)))"), None);
    }

    /// The constants of `tree` in prefix order.
    fn constants(tree: &Tree) -> Vec<f64> {
        tree.nodes()
            .iter()
            .filter_map(|n| match n {
                Node::Const(c) => Some(*c),
                _ => None,
            })
            .collect()
    }

    fn tree(text: &str) -> Tree {
        codegen::parse(text).unwrap()
    }

    /// J = 0.5 + Σ wᵢ (cᵢ − tᵢ)² over the constants, with targets and
    /// weights that depend on the tree's length (so trees differ), +∞ where
    /// the first constant exceeds `wall`, NaN where it is below `nan_below`;
    /// counts every tree and every batch.
    struct Fake {
        wall: f64,
        nan_below: f64,
        calls: Mutex<Vec<usize>>,
    }

    impl Fake {
        fn new() -> Fake {
            Fake {
                wall: f64::INFINITY,
                nan_below: f64::NEG_INFINITY,
                calls: Mutex::new(Vec::new()),
            }
        }

        fn target(tree: &Tree, i: usize) -> f64 {
            [5.5, -2.25, 0.125, 40.0, -7.0][i % 5] + tree.len() as f64 * 0.5
        }

        fn j(&self, tree: &Tree) -> f64 {
            let c = constants(tree);
            if c[0] > self.wall {
                return f64::INFINITY;
            }
            if c[0] < self.nan_below {
                return f64::NAN;
            }
            0.5 + c
                .iter()
                .enumerate()
                .map(|(i, &x)| (i + 1) as f64 * (x - Fake::target(tree, i)).powi(2))
                .sum::<f64>()
        }

        fn evaluated(&self) -> usize {
            self.calls.lock().unwrap().iter().sum()
        }

        fn batches(&self) -> Vec<usize> {
            self.calls.lock().unwrap().clone()
        }
    }

    impl Evaluator for Fake {
        fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
            self.calls.lock().unwrap().push(trees.len());
            trees.iter().map(|t| self.j(t)).collect()
        }
    }

    fn settings(evaluations: usize, max_constants: usize) -> TuneSettings {
        TuneSettings {
            evaluations,
            max_constants,
            damping: false,
        }
    }

    /// Tunes `trees` each against its own J; returns the results and the rounds reported.
    fn tune(fake: &Fake, trees: &[Tree], s: TuneSettings) -> (Vec<Tuned>, Vec<u64>) {
        let starts: Vec<(Tree, f64)> = trees.iter().map(|t| (t.clone(), fake.j(t))).collect();
        let mut rounds = Vec::new();
        let tuned = tune_constants(fake, &starts, &s, &mut |n| rounds.push(n));
        (tuned, rounds)
    }

    /// Trees of different shapes and constant counts.
    fn corpus() -> Vec<Tree> {
        [
            "(* 30 (- R P))",
            "(+ (* 3 R) (* 7 P))",
            "(- (* 600 (- R P)) (* 40 V))",
            "(+ (* 0 R) (I (- R P) 10 (- 0 10)))",
            "(+ (* 1 R) (+ (* 2 P) (* 3 V)))",
        ]
        .iter()
        .map(|s| tree(s))
        .collect()
    }

    /// With completion each tree is tuned from its own start and, after
    /// the scan, from its best candidate exactly as each would be alone
    /// with the budget left: the evaluations add up, the better
    /// improvement is kept, and a tree it does not apply to is tuned as
    /// without it.
    #[test]
    fn completion_is_a_scan_and_two_searches_and_keeps_the_better() {
        let fake = Fake::new();
        let trees = corpus();
        let with = TuneSettings {
            damping: true,
            ..settings(60, 8)
        };
        let (both, rounds) = tune(&fake, &trees, with);
        let mut completed = 0;
        for (tree, got) in trees.iter().zip(&both) {
            let to_beat = fake.j(tree);
            let (own, _) = tune(&fake, std::slice::from_ref(tree), settings(60, 8));
            let Some(scan) = damping_candidates(tree) else {
                assert_eq!(got, &own[0], "{tree}: no completion, as without it");
                continue;
            };
            completed += 1;
            let lowest = scan
                .iter()
                .min_by(|a, b| fake.j(a).total_cmp(&fake.j(b)))
                .unwrap();
            let start = [(lowest.clone(), to_beat)];
            let left = settings(60 - DAMPING_SCAN.len(), 8);
            let other = tune_constants(&fake, &start, &left, &mut |_| {});
            let (own, other) = (&own[0], &other[0]);
            let scanned = DAMPING_SCAN.len() as u64;
            assert_eq!(
                got.evaluations,
                own.evaluations + scanned + other.evaluations,
                "{tree}"
            );
            let want = if other.improved && other.fitness < own.fitness {
                other
            } else {
                own
            };
            assert_eq!(
                (&got.tree, got.fitness),
                (&want.tree, want.fitness),
                "{tree}"
            );
            assert_eq!(got.improved, want.improved, "{tree}");
        }
        assert!(completed >= 2, "the corpus has trees completion applies to");
        // The scans are the first round.
        assert_eq!(rounds[0], (completed * DAMPING_SCAN.len()) as u64);
        let spent: u64 = both.iter().map(|t| t.evaluations).sum();
        assert_eq!(*rounds.last().unwrap(), spent);
    }

    #[test]
    fn finds_the_minimum_of_a_quadratic() {
        let fake = Fake::new();
        let start = tree("(+ (* 3 R) (* 7 P))");
        let (tuned, _) = tune(&fake, std::slice::from_ref(&start), settings(400, 8));
        let t = &tuned[0];
        assert!(t.improved);
        let c = constants(&t.tree);
        for (i, &x) in c.iter().enumerate() {
            let want = Fake::target(&start, i);
            assert!((x - want).abs() < 1e-4, "constant {i}: {x} is not {want}");
        }
        assert!(t.fitness - 0.5 < 1e-8, "J {}", t.fitness);
        assert_eq!(t.fitness.to_bits(), fake.j(&t.tree).to_bits());
        // The shape is kept; only the constants change.
        assert_eq!(t.tree.len(), start.len());
        for (a, b) in t.tree.nodes().iter().zip(start.nodes()) {
            assert_eq!(matches!(a, Node::Const(_)), matches!(b, Node::Const(_)));
            if !matches!(a, Node::Const(_)) {
                assert!(a.same(b));
            }
        }
    }

    #[test]
    fn stays_out_of_an_infinite_region_and_counts_nan_as_infinite() {
        // The first target of these trees is 5.5 + 3.5 = 9.
        let start = tree("(+ (* 3 R) (* 7 P))");
        let wall = Fake {
            wall: 8.0,
            ..Fake::new()
        };
        let nan = Fake {
            nan_below: 10.0,
            ..Fake::new()
        };
        for (fake, from, lo, hi) in [
            (&wall, &start, 7.9, 8.0),
            (&nan, &tree("(+ (* 12 R) (* 7 P))"), 10.0, 10.1),
        ] {
            let (tuned, _) = tune(fake, std::slice::from_ref(from), settings(300, 8));
            let t = &tuned[0];
            assert!(t.improved && t.fitness.is_finite(), "{t:?}");
            let c = constants(&t.tree);
            assert!((lo..=hi).contains(&c[0]), "against the edge: {}", c[0]);
            assert!((c[1] - Fake::target(from, 1)).abs() < 1e-2, "{}", c[1]);
            assert_eq!(t.fitness.to_bits(), fake.j(&t.tree).to_bits());
        }
    }

    #[test]
    fn never_returns_worse_than_the_fitness_to_beat() {
        let fake = Fake::new();
        let start = tree("(- (* 600 (- R P)) (* 40 V))");
        // Nothing reaches J = 0.4: the start comes back as it was.
        for to_beat in [0.4, f64::NEG_INFINITY] {
            let mut rounds = 0;
            let tuned = tune_constants(
                &fake,
                &[(start.clone(), to_beat)],
                &settings(50, 8),
                &mut |_| rounds += 1,
            );
            let t = &tuned[0];
            assert!(!t.improved);
            assert_eq!(t.tree, start);
            assert_eq!(t.fitness.to_bits(), to_beat.to_bits());
            assert_eq!(t.evaluations, 50);
            assert!(rounds > 0);
        }
        // Against a fitness to beat above the start's J, the best point
        // found counts as improved; against the best J itself, it does not.
        let tuned = tune_constants(
            &fake,
            &[(start.clone(), 1e6)],
            &settings(50, 8),
            &mut |_| {},
        );
        assert!(tuned[0].improved && tuned[0].fitness < 1e6);
        let tuned = tune_constants(
            &fake,
            &[(start.clone(), 0.5)],
            &settings(50, 8),
            &mut |_| {},
        );
        assert!(!tuned[0].improved);
        assert_eq!(tuned[0].tree, start);
    }

    #[test]
    fn respects_the_budget_exactly() {
        for budget in [2, 3, 5, 17, 60] {
            let fake = Fake {
                // A region that keeps the simplex from converging early.
                wall: 4.0,
                ..Fake::new()
            };
            let trees = corpus();
            let (tuned, rounds) = tune(&fake, &trees, settings(budget, 8));
            let total: u64 = tuned.iter().map(|t| t.evaluations).sum();
            assert_eq!(total as usize, fake.evaluated(), "budget {budget}");
            assert_eq!(rounds.last().copied(), Some(total), "budget {budget}");
            assert!(rounds.windows(2).all(|w| w[0] < w[1]));
            for (t, start) in tuned.iter().zip(&trees) {
                assert!(t.evaluations <= budget as u64);
                // With a budget too small to converge in, every evaluation is spent.
                if budget <= 17 {
                    assert_eq!(t.evaluations, budget as u64, "{start}, budget {budget}");
                }
            }
            // Every batch holds at most one candidate per start tree, and
            // the first holds every start tree itself.
            let batches = fake.batches();
            assert_eq!(batches[0], trees.len());
            assert!(batches.iter().all(|&n| n <= trees.len()));
        }
    }

    #[test]
    fn restarts_use_the_budget_and_never_lose_the_best() {
        let fake = Fake::new();
        let start = tree("(* 30 (- R P))");
        let mut last = f64::INFINITY;
        for budget in [10, 40, 160] {
            let (tuned, _) = tune(&fake, std::slice::from_ref(&start), settings(budget, 8));
            assert!(tuned[0].fitness <= last, "budget {budget}");
            last = tuned[0].fitness;
        }
        assert!(last - 0.5 < 1e-12, "J {last}");
    }

    #[test]
    fn tuning_together_equals_tuning_alone_bit_for_bit() {
        let trees = corpus();
        for s in [settings(60, 8), settings(25, 2)] {
            let together = tune(&Fake::new(), &trees, s).0;
            for (i, t) in trees.iter().enumerate() {
                let alone = tune(&Fake::new(), std::slice::from_ref(t), s).0;
                assert_eq!(alone[0], together[i], "tree {i}");
                assert_eq!(alone[0].fitness.to_bits(), together[i].fitness.to_bits());
                assert_eq!(alone[0].tree, together[i].tree, "tree {i}, bitwise");
            }
            // Twice in one batch, and in another order: the same again.
            let mut shuffled: Vec<Tree> = trees.iter().rev().cloned().collect();
            shuffled.push(trees[0].clone());
            let again = tune(&Fake::new(), &shuffled, s).0;
            for (i, t) in again.iter().enumerate() {
                let original = if i == trees.len() {
                    0
                } else {
                    trees.len() - 1 - i
                };
                assert_eq!(*t, together[original], "shuffled {i}");
            }
        }
    }

    #[test]
    fn a_tree_without_constants_is_returned_unchanged() {
        let fake = Fake::new();
        let start = tree("(- R (U P))");
        let mut rounds = 0;
        let tuned = tune_constants(
            &fake,
            &[(start.clone(), 3.0)],
            &settings(100, 8),
            &mut |_| rounds += 1,
        );
        assert_eq!(
            tuned,
            vec![Tuned {
                tree: start,
                fitness: 3.0,
                evaluations: 0,
                improved: false,
            }]
        );
        assert_eq!((fake.evaluated(), rounds), (0, 0));
        // Nothing at all to tune.
        assert!(tune_constants(&fake, &[], &settings(100, 8), &mut |_| {}).is_empty());
    }

    #[test]
    fn only_the_first_constants_within_the_caps_move() {
        let start = tree("(+ (* 1 R) (+ (* 2 P) (+ (* 3 V) (+ (* 4 C) (* 5 R)))))");
        let before = constants(&start);
        for (s, dims) in [
            (settings(100, 3), 3),
            (settings(3, 8), 2),
            (settings(2, 8), 1),
            (settings(100, 8), 5),
        ] {
            assert_eq!(constants_tuned(&start, &s), dims);
            let fake = Fake::new();
            let (tuned, _) = tune(&fake, std::slice::from_ref(&start), s);
            let after = constants(&tuned[0].tree);
            assert!(tuned[0].improved, "{s:?}");
            assert_eq!(&after[dims..], &before[dims..], "{s:?}");
            assert!(after[..dims].iter().zip(&before).any(|(a, b)| a != b));
            assert!(tuned[0].evaluations <= s.evaluations as u64);
        }
        // Settings below the documented minimums tune nothing rather than fail.
        for s in [settings(1, 8), settings(0, 8), settings(100, 0)] {
            assert_eq!(constants_tuned(&start, &s), 0);
            let (tuned, _) = tune(&Fake::new(), std::slice::from_ref(&start), s);
            assert!(!tuned[0].improved && tuned[0].evaluations == 0);
        }
    }

    #[test]
    fn the_initial_simplex_is_fminsearchs() {
        let simplex = initial_simplex(&[2.0, 0.0, -40.0]);
        assert_eq!(
            simplex,
            vec![
                vec![2.0, 0.0, -40.0],
                vec![2.1, 0.0, -40.0],
                vec![2.0, 0.00025, -40.0],
                vec![2.0, 0.0, -38.0],
            ]
        );
    }

    #[test]
    fn tuned_constants_round_trip_through_print_and_json() {
        let trees = corpus();
        let tuned = tune(&Fake::new(), &trees, settings(80, 8)).0;
        let mut checked = 0;
        for t in tuned.iter().filter(|t| t.improved) {
            let back = codegen::parse(&codegen::print(&t.tree)).unwrap();
            assert_eq!(back, t.tree, "print/parse of {}", t.tree);
            let json: Tree =
                serde_json::from_str(&serde_json::to_string(&t.tree).unwrap()).unwrap();
            assert_eq!(json, t.tree, "JSON of {}", t.tree);
            checked += constants(&t.tree)
                .iter()
                .filter(|c| c.fract() != 0.0)
                .count();
        }
        assert!(checked > 0, "some tuned constants are not integers");
    }

    #[test]
    fn awkward_real_constants_survive_json_bit_for_bit() {
        let awkward = [
            0.1 + 0.2,
            1e-300,
            5e-324,
            123456.789e10,
            -0.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            2.0f64.powi(-1074) * 3.0,
            1.0 / 3.0,
            9_007_199_254_740_992.0 - 1.0,
            0.30000000000000004,
            f64::from_bits(0x000F_FFFF_FFFF_FFFF),
            // serde_json without `float_roundtrip` reads these one ulp off.
            1.0715660391465826e-75,
            -1.81996730402717e-179,
            -1.603964615428183e143,
            -9.643915712060552e-234,
        ];
        let mut nodes = Vec::new();
        for _ in 1..awkward.len() {
            nodes.push(Node::Add);
        }
        nodes.extend(awkward.iter().map(|&c| Node::Const(c)));
        let tree = Tree::from_prefix(nodes).unwrap();
        let text = serde_json::to_string(&tree).unwrap();
        let back: Tree = serde_json::from_str(&text).unwrap();
        assert_eq!(back, tree, "{text}");
        let printed = codegen::parse(&codegen::print(&tree)).unwrap();
        assert_eq!(printed, tree);
        // Each constant alone, as a bare JSON number, and a sweep of bit
        // patterns (without the feature about a third of them come back wrong).
        let mut bits = 0x9E37_79B9_7F4A_7C15u64;
        let sweep = std::iter::from_fn(|| {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            Some(f64::from_bits(bits))
        });
        for c in awkward
            .into_iter()
            .chain(sweep.filter(|c| c.is_finite()).take(20_000))
        {
            let back: f64 = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
            assert_eq!(back.to_bits(), c.to_bits(), "{c:e}");
        }
    }
}
