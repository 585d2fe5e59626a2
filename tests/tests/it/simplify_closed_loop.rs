//! The simplified form keeps a controller's closed-loop behaviour: on random
//! ramped half-and-half trees and on every committed champion, J of the
//! canonical form matches J of the raw tree within a relative 1e-6 (compared
//! on the tracking error, without the zero-crossing penalty), except
//! for chaotic controllers, whose J moves by more than that under a
//! rounding-sized change of the reference slope and the inertia or of their
//! own constants (they amplify any rounding difference, in the plant, in
//! their own feedback through C, or by cancellation).
//!
//! Sized by `testkit::long_tests`: a sample of 400 trees, or with long tests
//! the full corpus of 10 000.

use codegen::{Interpreter, Tree};
use gp::engine::EngineRng;
use gp::engine::build::Primitives;
use gp::sim::params::ServoParams;
use gp::sim::{Scenario, simulate};
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use testkit::trees::map_constants;

#[derive(Debug, PartialEq)]
enum Verdict {
    Same,
    Chaotic,
    Wrong,
}

/// The tracking part of J: the penalty's 1e6 would hide differences in it.
fn j_of(scenario: &Scenario, tree: &Tree) -> f64 {
    simulate(scenario, &mut Interpreter::new(tree)).mse
}

fn close(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
        || (a.is_finite() && b.is_finite() && (a - b).abs() <= 1e-6 * a.abs().max(b.abs()))
}

fn verdict(scenario: &Scenario, probes: &[Scenario], tree: &Tree) -> Verdict {
    let raw = j_of(scenario, tree);
    let simplified = j_of(scenario, &gp::eval::fitness_tree(tree));
    if close(raw, simplified) {
        return Verdict::Same;
    }
    // Chaotic: the raw tree's own J is not stable under rounding-sized
    // changes (one part in 10^12, either way) of the slope and the inertia or
    // of its own constants. Stick-slip makes this common: a difference in the
    // last bit can move a break-away by a sub-step, and the runs part.
    let shaken = |factor: f64| map_constants(tree, |c| c * factor);
    let unstable = probes.iter().any(|p| !close(raw, j_of(p, tree)))
        || [1.0 + 1e-12, 1.0 - 1e-12]
            .into_iter()
            .any(|f| !close(raw, j_of(scenario, &shaken(f))));
    if unstable {
        Verdict::Chaotic
    } else {
        Verdict::Wrong
    }
}

/// The servo with its slope and inertia moved by one part in 10^12, each way.
fn probes(params: &ServoParams) -> Vec<Scenario> {
    [1.0 + 1e-12, 1.0 - 1e-12]
        .into_iter()
        .flat_map(|f| {
            let mut slope = params.clone();
            slope.trajectory.slope *= f;
            let mut inertia = params.clone();
            inertia.plant.inertia *= f;
            [slope, inertia]
        })
        .map(|p| Scenario::new(&p).unwrap())
        .collect()
}

fn corpus(count: usize) -> Vec<Tree> {
    let primitives = Primitives::from_parts(codegen::Signal::ALL.to_vec(), 1, 100);
    let mut rng = EngineRng::seed_from_u64(2022);
    (0..count)
        .map(|i| {
            // GROW reaches depth 17 without exploding; FULL stays moderate.
            if i % 3 == 0 {
                primitives.ramped_half_and_half(2, 8, &mut rng)
            } else {
                let depth = rng.random_range(2..=17);
                primitives.build(gp::engine::build::BuildMethod::Grow, depth, &mut rng)
            }
        })
        .collect()
}

#[test]
fn simplified_controllers_keep_their_closed_loop_j() {
    let count = if testkit::long_tests() { 10_000 } else { 400 };
    let params = ServoParams::default();
    let scenario = Scenario::new(&params).unwrap();
    let probes = probes(&params);

    let mut trees = corpus(count);
    let manifest = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../generated/controllers.toml"
    ))
    .unwrap();
    let champions = gp::export::Manifest::from_toml(&manifest)
        .unwrap()
        .champions;
    assert!(!champions.is_empty());
    trees.extend(champions.iter().map(|c| codegen::parse(&c.expr).unwrap()));

    let verdicts: Vec<Verdict> = trees
        .par_iter()
        .map(|t| verdict(&scenario, &probes, t))
        .collect();
    let count_of = |v: Verdict| verdicts.iter().filter(|x| **x == v).count();
    let (same, chaotic, wrong) = (
        count_of(Verdict::Same),
        count_of(Verdict::Chaotic),
        count_of(Verdict::Wrong),
    );
    let before: usize = trees.iter().map(Tree::len).sum();
    let after: usize = trees
        .iter()
        .map(|t| codegen::simplify(t).node_count())
        .sum();
    eprintln!(
        "{} trees: {same} same J, {chaotic} chaotic, {wrong} wrong; mean nodes {:.1} -> {:.1}",
        trees.len(),
        before as f64 / trees.len() as f64,
        after as f64 / trees.len() as f64
    );
    for (t, v) in trees.iter().zip(&verdicts) {
        assert_ne!(
            *v,
            Verdict::Wrong,
            "simplification changed the closed-loop J of {t}"
        );
    }
    assert!(
        chaotic * 50 <= trees.len(),
        "more than 2 % chaotic: {chaotic}"
    );
    // The champions the project ships must match exactly.
    for (c, v) in champions.iter().zip(&verdicts[count..]) {
        assert_eq!(*v, Verdict::Same, "champion {}", c.name);
    }
}
