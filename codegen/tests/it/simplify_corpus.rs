//! Corpus property test of the simplifier: on thousands of random GP-style
//! trees, the simplified controller must behave like the original (docs/model.md §11),
//! simplification must be idempotent, and it should rarely grow a tree.
//!
//! Trees come from testkit's GP-style builders, seeded and ramped over depths
//! (`testkit::trees::gp_tree`: FULL to depth 8, GROW to depth 17, terminals
//! R C P V A and integer constants 1..=100, all seven functions). Each tree
//! runs on its own random finite input sequence and the outputs are
//! compared cycle by cycle from k = 0. A difference is explained only if it
//! falls in one of two categories (`testkit::classify`), checked
//! independently:
//!
//! - *non-finite*: an intermediate value of either tree was ±∞ or NaN up to
//!   the first differing cycle (then `x − x → 0` and friends legitimately
//!   differ);
//! - *ill-conditioned*: the original or the simplified tree itself changes its
//!   output when the inputs are perturbed by a relative 1e-12, i.e. rounding
//!   noise is amplified (an `I` condition that is rounding noise, `sin` of a
//!   huge argument, cancellation of huge terms); constants are perturbed the
//!   same way, for values that cancel exactly from constants alone.
//!
//! Anything else is *unexplained* and fails the test. The same classifier is
//! shown to catch deliberately wrong rewrites.

use std::fmt::Write as _;

use codegen::{Canonical, Signals, Tree, parse, simplify};
use rand::{RngExt, SeedableRng};
use testkit::TestRng;
use testkit::classify::{Verdict, verdict};
use testkit::inputs::random_finite_inputs;
use testkit::trees::{GpMethod, gp_tree};

/// Trees in the corpus.
const TREES: usize = 12_000;
/// Trees larger than this are drawn again (keeps the test fast).
const MAX_NODES: usize = 4_000;

/// A corpus tree: mostly the paper's initial depths 2..=6, a fifth deeper.
fn corpus_tree(rng: &mut TestRng) -> Tree {
    loop {
        let method = if rng.random_bool(0.5) {
            GpMethod::Full
        } else {
            GpMethod::Grow
        };
        let depth = match (rng.random_bool(0.2), method) {
            (false, _) => rng.random_range(2..=6),
            (true, GpMethod::Full) => rng.random_range(7..=8),
            (true, GpMethod::Grow) => rng.random_range(7..=17),
        };
        let tree = gp_tree(rng, depth, method);
        if tree.len() <= MAX_NODES {
            return tree;
        }
    }
}

#[test]
fn simplified_corpus_behaves_like_the_original() {
    // Separate streams: the corpus must not depend on how many checks ran.
    let mut rng = TestRng::seed_from_u64(0x5eed_c0de);
    let mut check_rng = TestRng::seed_from_u64(0xc4ec_c0de);
    let (mut same, mut non_finite, mut ill, mut unexplained) = (0usize, 0usize, 0usize, 0usize);
    let mut not_idempotent = 0usize;
    let (mut nodes_before, mut nodes_after, mut shrunk_or_kept) = (0usize, 0usize, 0usize);
    let mut examples = String::new();
    // Mutants of the simplified form that must be caught.
    let (mut mutants, mut mutants_caught) = (0usize, 0usize);
    for i in 0..TREES {
        let tree = corpus_tree(&mut rng);
        let inputs = random_finite_inputs(&mut rng);
        let canon = simplify(&tree);
        let simple = canon.to_tree();

        let again = simplify(&simple);
        if again != canon || again.to_string() != canon.to_string() {
            not_idempotent += 1;
            if not_idempotent <= 5 {
                let _ = writeln!(examples, "not idempotent: {tree}\n  {canon}\n  {again}");
            }
        }
        nodes_before += tree.len();
        nodes_after += simple.len();
        shrunk_or_kept += usize::from(simple.len() <= tree.len());

        match verdict(&tree, &simple, &inputs, &mut check_rng) {
            Verdict::Same => same += 1,
            Verdict::NonFinite => non_finite += 1,
            Verdict::IllConditioned => ill += 1,
            Verdict::Unexplained => {
                unexplained += 1;
                if unexplained <= 5 {
                    let _ = writeln!(examples, "unexplained difference: {tree}\n  → {canon}");
                }
            }
        }

        // Every 10th tree with a linear term: delaying that term once more
        // must be caught as an unexplained difference.
        if i % 10 == 0 && !canon.linear.is_empty() {
            let mut wrong: Canonical = canon.clone();
            wrong.linear[0].delay += 1;
            mutants += 1;
            if verdict(&tree, &wrong.to_tree(), &inputs, &mut check_rng) == Verdict::Unexplained {
                mutants_caught += 1;
            }
        }
    }
    let pct = |n: usize| 100.0 * n as f64 / TREES as f64;
    println!(
        "simplifier corpus: {TREES} trees\n  \
         same output: {same} ({:.2} %)\n  \
         differ, non-finite intermediates: {non_finite} ({:.3} %)\n  \
         differ, ill-conditioned (rounding amplified): {ill} ({:.3} %)\n  \
         differ, unexplained: {unexplained} ({:.3} %)\n  \
         not idempotent: {not_idempotent}\n  \
         mean nodes before {:.2}, after {:.2}; after <= before for {:.2} %\n  \
         wrong-delay mutants caught: {mutants_caught}/{mutants}",
        pct(same),
        pct(non_finite),
        pct(ill),
        pct(unexplained),
        nodes_before as f64 / TREES as f64,
        nodes_after as f64 / TREES as f64,
        pct(shrunk_or_kept),
    );
    print!("{examples}");
    assert_eq!(
        unexplained, 0,
        "differences no category explains:\n{examples}"
    );
    assert_eq!(
        not_idempotent, 0,
        "simplification is not idempotent:\n{examples}"
    );
    assert!(
        pct(non_finite + ill) < 2.0,
        "too many trees differ ({non_finite} non-finite, {ill} ill-conditioned)"
    );
    assert!(
        pct(shrunk_or_kept) > 90.0,
        "simplification grew too many trees"
    );
    assert!(
        mutants > 100 && mutants_caught * 100 >= mutants * 95,
        "the comparison misses wrong rewrites: {mutants_caught}/{mutants}"
    );
}

#[test]
fn deliberately_wrong_rewrites_are_caught() {
    // (original, a wrong "simplification" of it)
    let wrong = [
        ("(U (+ 5 R))", "(+ 5 (U R))"),     // U(c) taken as c
        ("(/ R R)", "1"),                   // x/x taken as 1 (wrong at R = 0)
        ("(I P R C)", "R"),                 // a live branch dropped
        ("(- (U R) (U (U R)))", "0"),       // nested delays not counted
        ("(* 3 (- R P))", "(- (* 3 R) P)"), // a product not distributed
        ("(/ R 3)", "(* 0.3 R)"),           // a wrong reciprocal
        ("(U (S V))", "(S V)"),             // a delay lost in N
        ("(U (U 5))", "(U 5)"),             // a delayed constant delayed once
    ];
    let mut rng = TestRng::seed_from_u64(7);
    let mut inputs = random_finite_inputs(&mut rng);
    // One all-zero cycle, so that protected division is exercised for sure.
    inputs[3] = Signals::default();
    for (original, bad) in wrong {
        let (o, b) = (parse(original).unwrap(), parse(bad).unwrap());
        assert_eq!(
            verdict(&o, &b, &inputs, &mut rng),
            Verdict::Unexplained,
            "{original} → {bad} went unnoticed"
        );
        // And the real simplifier gets each of them right.
        assert_eq!(
            verdict(&o, &simplify(&o).to_tree(), &inputs, &mut rng),
            Verdict::Same,
            "{original}"
        );
    }
}

#[test]
fn known_legitimate_differences_land_in_their_categories() {
    let mut rng = TestRng::seed_from_u64(11);
    let inputs = random_finite_inputs(&mut rng);
    // x − x → 0, where x overflows to ∞ on finite inputs (∞ − ∞ is NaN).
    let overflow = parse("(- (/ (* 1e300 R) (* 1e-300 P)) (/ (* 1e300 R) (* 1e-300 P)))").unwrap();
    let simple = simplify(&overflow);
    assert_eq!(simple.to_string(), "0");
    assert_eq!(
        verdict(&overflow, &simple.to_tree(), &inputs, &mut rng),
        Verdict::NonFinite
    );
    // sin of a huge argument amplifies a last-place change from reassociation.
    let chaotic = parse("(S (* 1e17 (* 3 (- R P))))").unwrap();
    let simple = simplify(&chaotic);
    assert_eq!(
        verdict(&chaotic, &simple.to_tree(), &inputs, &mut rng),
        Verdict::IllConditioned,
        "{simple}"
    );
}
