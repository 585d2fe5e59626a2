//! Pair functions (`PairBatch`) against the reference interpreter: each
//! loop's output must be the interpreter's, bit for bit, NaN payloads
//! included, whatever the two trees share (nothing, subtrees, delays, or
//! everything) and whatever each loop's inputs are.

mod jit_support;

use codegen::jit::{PairBatch, PairController};
use codegen::{Controller, Interpreter, Signals, Tree, print};
use jit_support::{TestRng, random_trace, random_tree};
use rand::{RngExt, SeedableRng};

/// A second tree for `a`: unrelated, equal, one of its subtrees, or `a`
/// with one subtree replaced (so most of it is shared).
fn partner(rng: &mut TestRng, a: &Tree, max_nodes: usize) -> Tree {
    match rng.random_range(0..4) {
        0 => random_tree(rng, max_nodes),
        1 => a.clone(),
        2 => a.subtree_tree(rng.random_range(0..a.len())),
        _ => {
            let at = rng.random_range(0..a.len());
            let graft = random_tree(rng, 12);
            a.replace_subtree(at, graft.nodes())
        }
    }
}

/// Steps `pair` (compiled from `a` and `b`) and two interpreters over the
/// two loops' traces, twice with a reset between, comparing bits.
fn assert_pair_matches(
    pair: &mut PairController<'_>,
    trees: [&Tree; 2],
    traces: &[Vec<Signals>; 2],
) {
    let mut interps = trees.map(Interpreter::new);
    for round in 0..2 {
        for (k, (s0, s1)) in traces[0].iter().zip(&traces[1]).enumerate() {
            let got = pair.step([s0, s1]);
            for (lane, signals) in [s0, s1].into_iter().enumerate() {
                let want = interps[lane].step(signals);
                assert_eq!(
                    got[lane].to_bits(),
                    want.to_bits(),
                    "lane {lane}, round {round}, k = {k}: {:e} vs interpreter {want:e}\n a {}\n b {}",
                    got[lane],
                    print(trees[0]),
                    print(trees[1]),
                );
            }
        }
        pair.reset();
        interps.iter_mut().for_each(|it| it.reset());
    }
}

fn check_pairs(seed: u64, pairs: usize, max_nodes: usize, cycles: usize) {
    let mut rng = TestRng::seed_from_u64(seed);
    let trees: Vec<[Tree; 2]> = (0..pairs)
        .map(|_| {
            let a = random_tree(&mut rng, max_nodes);
            let b = partner(&mut rng, &a, max_nodes);
            if rng.random_bool(0.5) { [a, b] } else { [b, a] }
        })
        .collect();
    let refs: Vec<[&Tree; 2]> = trees.iter().map(|[a, b]| [a, b]).collect();
    let batch = PairBatch::compile(&refs).unwrap();
    for (i, pair_trees) in refs.iter().enumerate() {
        let traces = [
            random_trace(&mut rng, cycles),
            random_trace(&mut rng, cycles),
        ];
        assert_pair_matches(&mut batch.controller(i), *pair_trees, &traces);
    }
}

#[test]
fn random_pairs_match_interpreter() {
    for seed in 0..8 {
        check_pairs(seed, 40, 60, 24);
    }
}

#[test]
fn large_pairs_match_interpreter() {
    check_pairs(100, 12, 600, 40);
}

#[test]
fn shared_delays_keep_their_own_history() {
    // Both trees hold (U (U R)) and a delayed sine; the second also twice.
    let a = codegen::parse("(+ (U (U R)) (S (U P)))").unwrap();
    let b = codegen::parse("(* (U (U R)) (- (U (U R)) (S (U P))))").unwrap();
    let batch = PairBatch::compile(&[[&a, &b]]).unwrap();
    let mut rng = TestRng::seed_from_u64(7);
    let traces = [random_trace(&mut rng, 50), random_trace(&mut rng, 50)];
    assert_pair_matches(&mut batch.controller(0), [&a, &b], &traces);
}

/// `call` instructions (sine calls) in the pair function of `a` and `b`.
fn sine_calls(a: &str, b: &str) -> usize {
    let (a, b) = (codegen::parse(a).unwrap(), codegen::parse(b).unwrap());
    let listing = codegen::jit::disassemble_pair([&a, &b], &Default::default()).unwrap();
    assert!(
        !listing.contains("fmadd") && !listing.contains("fmsub") && !listing.contains("fnm"),
        "fused multiply-add in\n{listing}"
    );
    listing
        .lines()
        .filter(|l| l.trim_start().starts_with("call"))
        .count()
}

#[test]
fn sines_are_called_once_per_lane_that_needs_them() {
    // A sine both trees hold runs on both lanes; a tree's own sine on its lane only.
    assert_eq!(
        sine_calls("(+ (S (* R P)) (S V))", "(- (S (* R P)) (S C))"),
        4
    );
    // Shared subtrees with delays are computed once per pair.
    assert_eq!(sine_calls("(S (U (* R P)))", "(* 2 (S (U (* R P))))"), 2);
    // Equal trees: each sine once per lane.
    assert_eq!(sine_calls("(S (S V))", "(S (S V))"), 4);
    // A subtree of the other tree.
    assert_eq!(sine_calls("(S (S V))", "(S V)"), 3);
}
