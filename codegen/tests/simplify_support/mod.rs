//! The simplifier's difference classifier, shared by the corpus test and the
//! differential fuzz target: a difference between a tree and its simplified
//! form is explained only if an intermediate value was non-finite up to that
//! cycle, or if either tree is ill-conditioned there (a relative 1e-12
//! perturbation of its inputs or of its constants changes its output);
//! anything else is unexplained.

#![allow(dead_code, reason = "each user needs a different subset")]

use codegen::{Interpreter, Node, Signals, Tree};
use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Same value up to rounding: NaN matches NaN, infinities must agree.
pub fn close(a: f64, b: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    if a.is_infinite() || b.is_infinite() {
        return a == b;
    }
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

pub fn outputs(tree: &Tree, trace: &[Signals]) -> Vec<f64> {
    let mut it = Interpreter::new(tree);
    trace.iter().map(|s| it.eval(s)).collect()
}

/// For each cycle, whether any intermediate value of `tree` has been
/// non-finite so far (a second evaluator with the same strict semantics that
/// looks at every node's value).
pub fn non_finite_so_far(tree: &Tree, trace: &[Signals]) -> Vec<bool> {
    let nodes = tree.nodes();
    let mut state = vec![0.0f64; tree.delay_count()];
    let mut stack: Vec<f64> = Vec::new();
    let mut seen = false;
    let mut flags = Vec::with_capacity(trace.len());
    for s in trace {
        stack.clear();
        let mut slot = state.len();
        for n in nodes.iter().rev() {
            let v = match *n {
                Node::Const(c) => c,
                Node::Input(sig) => s.get(sig),
                Node::Sin => {
                    let a = stack.pop().expect("operand");
                    codegen::lang::ops::sin(a)
                }
                Node::Delay => {
                    slot -= 1;
                    let a = stack.pop().expect("operand");
                    std::mem::replace(&mut state[slot], a)
                }
                Node::If => {
                    let a = stack.pop().expect("operand");
                    let b = stack.pop().expect("operand");
                    let c = stack.pop().expect("operand");
                    codegen::lang::ops::if_positive(a, b, c)
                }
                op => {
                    let a = stack.pop().expect("operand");
                    let b = stack.pop().expect("operand");
                    match op {
                        Node::Add => a + b,
                        Node::Sub => a - b,
                        Node::Mul => a * b,
                        _ => codegen::lang::ops::div(a, b),
                    }
                }
            };
            seen |= !v.is_finite();
            stack.push(v);
        }
        flags.push(seen);
    }
    flags
}

/// Why a simplified tree's outputs differ from the original's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The outputs agree up to rounding.
    Same,
    NonFinite,
    IllConditioned,
    Unexplained,
}

/// The same trace with every nonzero input scaled by 1 ± 1e-12.
pub fn perturbed(trace: &[Signals], rng: &mut Xoshiro256PlusPlus) -> Vec<Signals> {
    let mut jiggle = |x: f64| x * (1.0 + 1e-12 * rng.random_range(-1.0..1.0));
    trace
        .iter()
        .map(|s| Signals {
            r: jiggle(s.r),
            c: jiggle(s.c),
            p: jiggle(s.p),
            v: jiggle(s.v),
            a: jiggle(s.a),
        })
        .collect()
}

/// The first cycle at which two output sequences differ.
pub fn first_difference(a: &[f64], b: &[f64]) -> Option<usize> {
    a.iter().zip(b).position(|(x, y)| !close(*x, *y))
}

pub fn verdict(
    original: &Tree,
    simple: &Tree,
    trace: &[Signals],
    rng: &mut Xoshiro256PlusPlus,
) -> Verdict {
    let want = outputs(original, trace);
    let got = outputs(simple, trace);
    let Some(k) = first_difference(&want, &got) else {
        return Verdict::Same;
    };
    if non_finite_so_far(original, trace)[k] || non_finite_so_far(simple, trace)[k] {
        return Verdict::NonFinite;
    }
    let shaken = perturbed(trace, rng);
    let sensitive = |tree: &Tree, base: &[f64]| {
        first_difference(base, &outputs(tree, &shaken)).is_some_and(|j| j <= k)
    };
    if sensitive(original, &want) || sensitive(simple, &got) {
        return Verdict::IllConditioned;
    }
    // Constant folding rounds too: a value that cancels exactly to 0 from
    // constants alone (an `I` condition such as (x + 65)/87 at x = −65) is
    // rounding noise the input perturbation cannot reach.
    let constants_sensitive = |tree: &Tree, base: &[f64], rng: &mut Xoshiro256PlusPlus| {
        let shaken = perturbed_constants(tree, rng);
        first_difference(base, &outputs(&shaken, trace)).is_some_and(|j| j <= k)
    };
    if constants_sensitive(original, &want, rng) || constants_sensitive(simple, &got, rng) {
        return Verdict::IllConditioned;
    }
    Verdict::Unexplained
}

/// `tree` with every constant scaled by 1 ± 1e-12.
pub fn perturbed_constants(tree: &Tree, rng: &mut Xoshiro256PlusPlus) -> Tree {
    let nodes = tree
        .nodes()
        .iter()
        .map(|n| match *n {
            Node::Const(c) => Node::Const(c * (1.0 + 1e-12 * rng.random_range(-1.0..1.0))),
            other => other,
        })
        .collect();
    Tree::from_prefix(nodes).expect("same shape as a valid tree")
}

/// A random finite trace in ±2 with exact zeros and small integers mixed in.
pub fn random_trace(rng: &mut Xoshiro256PlusPlus) -> Vec<Signals> {
    let len = rng.random_range(50..=200);
    let mut sample = || match rng.random_range(0..20) {
        0 => 0.0,
        1 => f64::from(rng.random_range(-2..=2i32)),
        _ => rng.random_range(-2.0..2.0),
    };
    (0..len)
        .map(|_| Signals {
            r: sample(),
            c: sample(),
            p: sample(),
            v: sample(),
            a: sample(),
        })
        .collect()
}
