//! Pair functions (`PairBatch`) against the reference interpreter: each
//! loop's output must be the interpreter's, bit for bit, NaN payloads
//! included, whatever the two trees share (nothing, subtrees, delays, or
//! everything) and whatever each loop's inputs are.

use codegen::jit::PairBatch;
use codegen::open_loop::distinct_open_loop_subtrees;
use codegen::{Signals, Tree};
use rand::{RngExt, SeedableRng};
use testkit::TestRng;
use testkit::inputs::corner_inputs;
use testkit::jit::assert_pair_matches;
use testkit::trees::{mostly_reference, random_tree};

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
        let inputs = [
            corner_inputs(&mut rng, cycles),
            corner_inputs(&mut rng, cycles),
        ];
        assert_pair_matches(&mut batch.controller(i), *pair_trees, &inputs, &[]);
    }
}

#[test]
fn traced_subtrees_match_interpreter() {
    let mut rng = TestRng::seed_from_u64(42);
    let mut traced_total = 0;
    for _ in 0..60 {
        let a = random_tree(&mut rng, 80);
        let a = mostly_reference(&mut rng, &a, 0.7);
        let b = partner(&mut rng, &a, 80);
        let b = mostly_reference(&mut rng, &b, 0.7);
        let traced = distinct_open_loop_subtrees(&[&a, &b]);
        traced_total += traced.len();
        let traced_refs: Vec<&Tree> = traced.iter().collect();
        let batch = PairBatch::compile_reading_open_loop(&[[&a, &b]], &traced_refs).unwrap();
        assert_eq!(batch.open_loop_count(), traced.len());
        let mut inputs = [corner_inputs(&mut rng, 30), corner_inputs(&mut rng, 30)];
        let [first, second] = &mut inputs;
        for (s0, s1) in first.iter().zip(second.iter_mut()) {
            s1.r = s0.r;
        }
        assert_pair_matches(&mut batch.controller(0), [&a, &b], &inputs, &traced_refs);
    }
    assert!(traced_total > 50, "only {traced_total} traced subtrees");
}

#[test]
#[should_panic(expected = "trace row")]
fn a_short_trace_row_is_refused() {
    let a = codegen::parse("(+ (S R) P)").unwrap();
    let traced = codegen::parse("(S R)").unwrap();
    let batch = PairBatch::compile_reading_open_loop(&[[&a, &a]], &[&traced]).unwrap();
    let signals = Signals::default();
    batch.controller(0).step([&signals, &signals], &[]);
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
    let inputs = [corner_inputs(&mut rng, 50), corner_inputs(&mut rng, 50)];
    assert_pair_matches(&mut batch.controller(0), [&a, &b], &inputs, &[]);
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

#[test]
fn traced_values_come_from_the_row() {
    // The row, not the subtree, gives the value: (S R) read as 5 and as −1.
    let a = codegen::parse("(+ (S R) P)").unwrap();
    let b = codegen::parse("(* (S R) (U (S R)))").unwrap();
    let traced = codegen::parse("(S R)").unwrap();
    let batch = PairBatch::compile_reading_open_loop(&[[&a, &b]], &[&traced]).unwrap();
    let mut pair = batch.controller(0);
    let signals = Signals {
        p: 2.0,
        ..Signals::default()
    };
    assert_eq!(pair.step([&signals, &signals], &[5.0]), [7.0, 0.0]);
    assert_eq!(pair.step([&signals, &signals], &[-1.0]), [1.0, -5.0]);
}

#[test]
fn protected_division_by_signed_zero_and_nan_matches_interpreter() {
    // A divisor of either sign of zero gives +0, a NaN operand gives NaN,
    // any other divisor is IEEE division.
    let (a, b) = (
        codegen::parse("(/ R P)").unwrap(),
        codegen::parse("(/ P R)").unwrap(),
    );
    let batch = PairBatch::compile(&[[&a, &b]]).unwrap();
    let sig = |r: f64, p: f64| Signals {
        r,
        p,
        ..Signals::default()
    };
    let nan = f64::from_bits(0xfff8_dead_beef_0001);
    let loop0 = vec![
        sig(1.0, 0.0),
        sig(-1.0, -0.0),
        sig(0.0, 0.0),
        sig(1.0, nan),
        sig(6.0, 2.0),
    ];
    let loop1 = vec![
        sig(-0.0, 3.0),
        sig(nan, 0.0),
        sig(0.0, -0.0),
        sig(2.0, 8.0),
        sig(f64::INFINITY, -0.0),
    ];
    let got: Vec<[f64; 2]> = {
        let mut pair = batch.controller(0);
        loop0
            .iter()
            .zip(&loop1)
            .map(|(x, y)| pair.step([x, y], &[]))
            .collect()
    };
    assert_eq!(got[0][0].to_bits(), 0.0f64.to_bits(), "1 / +0");
    assert_eq!(got[1][0].to_bits(), 0.0f64.to_bits(), "-1 / -0");
    assert_eq!(got[0][1].to_bits(), 0.0f64.to_bits(), "3 / -0");
    assert_eq!(
        got[4][1].to_bits(),
        (-0.0f64).to_bits(),
        "-0 / inf, unprotected"
    );
    assert!(got[1][1].is_nan() && got[3][0].is_nan());
    assert_pair_matches(&mut batch.controller(0), [&a, &b], &[loop0, loop1], &[]);
}

#[test]
fn the_census_counts_what_the_pair_function_runs() {
    let a = codegen::parse("(+ (S (* R P)) (/ V (U C)))").unwrap();
    let b = codegen::parse("(I R (S (* R P)) C)").unwrap();
    let unit = codegen::jit::Latencies {
        arithmetic: 1.0,
        division: 10.0,
        compare_select: 2.0,
        sine: 100.0,
        load: 0.0,
    };
    let census = codegen::jit::census_pairs(&[[&a, &b]], &[], &unit).unwrap();
    let c = census[0];
    // (* R P) and its sine are shared; the sine runs on both lanes.
    assert_eq!(
        (
            c.arithmetic,
            c.divisions,
            c.if_else,
            c.sine_calls,
            c.delays,
            c.inputs
        ),
        (2, 1, 1, 2, 1, 4)
    );
    // The longest chain: the mul, a sine, the add.
    assert_eq!((c.critical_path, c.sines_on_critical_path), (102.0, 1));
}
