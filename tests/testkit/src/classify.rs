//! The simplifier's difference classifier, shared by the corpus test, the
//! data-driven cases ([`close`]) and the differential fuzz target: a
//! difference between a tree and its simplified form is explained only if
//! an intermediate value was non-finite up to that cycle, or if either tree
//! is ill-conditioned there (a relative 1e-12 perturbation of its inputs or
//! of its constants changes its output); anything else is unexplained.

use codegen::{Interpreter, Node, Signals, Tree};
use rand::RngExt;

use crate::TestRng;
use crate::trees::map_constants;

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

/// The interpreter's outputs of `tree`, one per cycle of `inputs`.
pub fn outputs(tree: &Tree, inputs: &[Signals]) -> Vec<f64> {
    let mut it = Interpreter::new(tree);
    inputs.iter().map(|s| it.eval(s)).collect()
}

/// For each cycle, whether any intermediate value of `tree` has been
/// non-finite so far (a second evaluator with the same strict semantics that
/// looks at every node's value).
pub fn non_finite_so_far(tree: &Tree, inputs: &[Signals]) -> Vec<bool> {
    let nodes = tree.nodes();
    let mut state = vec![0.0f64; tree.delay_count()];
    let mut stack: Vec<f64> = Vec::new();
    let mut seen = false;
    let mut flags = Vec::with_capacity(inputs.len());
    for s in inputs {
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
    /// They differ after an intermediate value of either tree was ±∞ or NaN.
    NonFinite,
    /// They differ where a rounding-sized change of the inputs or of the
    /// constants changes either tree's output.
    IllConditioned,
    /// Nothing explains the difference: the simplification is wrong.
    Unexplained,
}

/// The same input sequence with every nonzero input scaled by 1 ± 1e-12.
pub fn perturbed(inputs: &[Signals], rng: &mut TestRng) -> Vec<Signals> {
    let mut jiggle = |x: f64| x * (1.0 + 1e-12 * rng.random_range(-1.0..1.0));
    inputs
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

/// Why the outputs of `simple` differ from those of `original` over
/// `inputs`, judged at the first differing cycle; `rng` draws the
/// perturbations.
pub fn verdict(original: &Tree, simple: &Tree, inputs: &[Signals], rng: &mut TestRng) -> Verdict {
    let want = outputs(original, inputs);
    let got = outputs(simple, inputs);
    let Some(k) = first_difference(&want, &got) else {
        return Verdict::Same;
    };
    if non_finite_so_far(original, inputs)[k] || non_finite_so_far(simple, inputs)[k] {
        return Verdict::NonFinite;
    }
    let shaken = perturbed(inputs, rng);
    let sensitive = |tree: &Tree, base: &[f64]| {
        first_difference(base, &outputs(tree, &shaken)).is_some_and(|j| j <= k)
    };
    if sensitive(original, &want) || sensitive(simple, &got) {
        return Verdict::IllConditioned;
    }
    // Constant folding rounds too: a value that cancels exactly to 0 from
    // constants alone (an `I` condition such as (x + 65)/87 at x = −65) is
    // rounding noise the input perturbation cannot reach.
    let constants_sensitive = |tree: &Tree, base: &[f64], rng: &mut TestRng| {
        let shaken = perturbed_constants(tree, rng);
        first_difference(base, &outputs(&shaken, inputs)).is_some_and(|j| j <= k)
    };
    if constants_sensitive(original, &want, rng) || constants_sensitive(simple, &got, rng) {
        return Verdict::IllConditioned;
    }
    Verdict::Unexplained
}

/// `tree` with every constant scaled by 1 ± 1e-12.
pub fn perturbed_constants(tree: &Tree, rng: &mut TestRng) -> Tree {
    map_constants(tree, |c| c * (1.0 + 1e-12 * rng.random_range(-1.0..1.0)))
}
