//! Open-loop subtrees: subtrees that are functions of the cycle alone.
//!
//! A subtree whose only signal is the reference R (constants and delays
//! allowed) does not depend on the feedback: it has the same value at cycle
//! k in every closed loop that runs on the same trajectory, whatever the
//! plant does, since R_k is fixed in advance and, under strict semantics,
//! its `U` nodes start from 0 and see the same inputs every cycle. Evolved
//! trees hold many such *open-loop subtrees*, often under `sin` (16 % of
//! the sine calls the pair functions of late-generation trees make), so the
//! fitness evaluator computes each distinct one once per trajectory, as its
//! *open-loop column* of K values, and the pair JIT loads the value of
//! cycle k instead of recomputing it in every loop.
//!
//! [`open_loop_column`] evaluates a subtree a whole column at a time, with
//! the operations of [`crate::lang::ops`] in the interpreter's operand order, so
//! each value is the interpreter's bit for bit (the tests check it).

use std::collections::HashSet;
use std::ops::Range;

use crate::lang::ops::{self, Binary};
use crate::lang::tree::{Node, Signal, Tree};
use crate::lang::walk;

/// The most columns [`open_loop_column`] may hold at once for a subtree
/// [`open_loop_subtrees`] returns (each is a whole column, e.g. 80 kB for
/// 10 000 cycles), so that no tree shape can make it allocate without bound.
pub const MAX_HELD_COLUMNS: u32 = 16;

/// The maximal subtrees of `tree` that read no signal but R, are not leaves
/// and evaluate within [`MAX_HELD_COLUMNS`], as prefix ranges in order;
/// none contains another.
pub fn open_loop_subtrees(tree: &Tree) -> Vec<Range<usize>> {
    let nodes = tree.nodes();
    let n = nodes.len();
    // One walk in the interpreter's order gives every subtree's facts
    // (children are finished last first, each on top of its later siblings).
    let mut facts = vec![SubtreeFacts::default(); n];
    walk::fold(nodes, |i, node, mut children| {
        let arity = node.arity();
        let mut own = SubtreeFacts {
            end: i + 1,
            only_r: match node {
                Node::Input(s) => s == Signal::R,
                _ => true,
            },
            columns: 1,
        };
        for j in 0..arity {
            let child: SubtreeFacts = children.child();
            own.only_r &= child.only_r;
            own.end = child.end;
            // Child j (0 = first) is evaluated above the arity − 1 − j later ones.
            own.columns = own
                .columns
                .max(child.columns.saturating_add((arity - 1 - j) as u32));
        }
        facts[i] = own;
        own
    });
    let mut found = Vec::new();
    let mut i = 0;
    while i < n {
        let SubtreeFacts {
            end,
            only_r,
            columns,
        } = facts[i];
        if only_r && nodes[i].arity() > 0 && columns <= MAX_HELD_COLUMNS {
            found.push(i..end);
            i = end;
        } else {
            i += 1;
        }
    }
    found
}

/// What [`open_loop_subtrees`] knows of each subtree.
#[derive(Clone, Copy, Debug, Default)]
struct SubtreeFacts {
    /// One past its last node.
    end: usize,
    /// Whether it reads no signal but R.
    only_r: bool,
    /// The most columns [`open_loop_column`] holds at once evaluating it.
    columns: u32,
}

/// The subtrees [`open_loop_subtrees`] finds in `trees`, each distinct one
/// once (constants compared bitwise), in order of first appearance.
pub fn distinct_open_loop_subtrees(trees: &[&Tree]) -> Vec<Tree> {
    let mut seen: HashSet<Tree> = HashSet::new();
    let mut found = Vec::new();
    for tree in trees {
        for range in open_loop_subtrees(tree) {
            let subtree = tree.subtree_tree(range.start);
            if !seen.contains(&subtree) {
                seen.insert(subtree.clone());
                found.push(subtree);
            }
        }
    }
    found
}

/// A column of values over the cycles; a constant stays symbolic.
enum Column {
    Const(f64),
    Values(Vec<f64>),
}

impl Column {
    fn at(&self, k: usize) -> f64 {
        match self {
            Column::Const(c) => *c,
            Column::Values(v) => v[k],
        }
    }
}

/// The open-loop column of `subtree`: its values at cycles `0..reference.len()` of a closed loop
/// whose reference signal is `reference` (R_k = `reference[k]`, delays 0 at
/// cycle 0): the interpreter's outputs, bit for bit.
///
/// # Panics
/// If `subtree` reads a signal other than R (a caller's error: pass only
/// what [`open_loop_subtrees`] returns).
pub fn open_loop_column(subtree: &Tree, reference: &[f64]) -> Vec<f64> {
    let cycles = reference.len();
    // The interpreter's order, so every operation sees the interpreter's operands.
    let root = walk::fold(subtree.nodes(), |_, node, mut operands| match node {
        Node::Const(c) => Column::Const(c),
        Node::Input(Signal::R) => Column::Values(reference.to_vec()),
        // The message keeps its original wording, like every message.
        Node::Input(s) => panic!("a reference trace reads only R, not {}", s.name()),
        Node::Sin => {
            let x = operands.child();
            map(cycles, &[&x], |v| ops::sin(v[0]))
        }
        Node::Delay => {
            // U: 0 at cycle 0, then the child's value one cycle late.
            let x = operands.child();
            let mut delayed = Vec::with_capacity(cycles);
            delayed.extend((0..cycles).map(|k| if k == 0 { 0.0 } else { x.at(k - 1) }));
            Column::Values(delayed)
        }
        Node::If => {
            let a = operands.child();
            let b = operands.child();
            let c = operands.child();
            map(cycles, &[&a, &b, &c], |v| {
                ops::if_positive(v[0], v[1], v[2])
            })
        }
        Node::Add | Node::Sub | Node::Mul | Node::Div => {
            let a = operands.child();
            let b = operands.child();
            let op = Binary::of(node).expect("a binary node");
            map(cycles, &[&a, &b], |v| op.apply(v[0], v[1]))
        }
    });
    match root {
        Column::Const(c) => vec![c; cycles],
        Column::Values(v) => v,
    }
}

/// `f` of the operands cycle by cycle; constant operands give a constant.
fn map(cycles: usize, operands: &[&Column], f: impl Fn(&[f64]) -> f64) -> Column {
    let mut args = [0.0; 3];
    if operands.iter().all(|c| matches!(c, Column::Const(_))) {
        for (arg, c) in args.iter_mut().zip(operands) {
            *arg = c.at(0);
        }
        return Column::Const(f(&args[..operands.len()]));
    }
    let values = (0..cycles)
        .map(|k| {
            for (arg, c) in args.iter_mut().zip(operands) {
                *arg = c.at(k);
            }
            f(&args[..operands.len()])
        })
        .collect();
    Column::Values(values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::controller::Controller;
    use crate::lang::interp::Interpreter;
    use crate::lang::sexpr::parse;
    use crate::lang::tree::Signals;

    fn subtrees(expr: &str) -> Vec<String> {
        let tree = parse(expr).unwrap();
        open_loop_subtrees(&tree)
            .into_iter()
            .map(|r| crate::lang::sexpr::print(&tree.subtree_tree(r.start)))
            .collect()
    }

    #[test]
    fn finds_the_maximal_non_leaf_subtrees_of_r_alone() {
        assert_eq!(
            subtrees("(+ (S (* 2 R)) (- P (U (S R))))"),
            ["(S (* 2 R))", "(U (S R))"]
        );
        assert_eq!(subtrees("(* (+ R 1) (U 3))"), ["(* (+ R 1) (U 3))"]);
        assert!(subtrees("(+ R P)").is_empty());
        assert!(subtrees("R").is_empty());
        assert_eq!(subtrees("(I P (S R) R)"), ["(S R)"]);
    }

    /// `depth` additions nested in the first operand, each adding `leaf`.
    fn left_chain(depth: usize, leaf: &str) -> String {
        let mut expr = leaf.to_string();
        for _ in 0..depth {
            expr = format!("(+ {expr} {leaf})");
        }
        expr
    }

    #[test]
    fn the_columns_an_evaluation_holds_are_bounded() {
        // A chain growing to the left holds one column per level; growing to
        // the right, two at most.
        let deep = left_chain(40, "(S R)");
        let found = subtrees(&deep);
        assert!(!found.is_empty() && found.iter().all(|s| s.len() < deep.len()));
        for s in &found {
            assert!(s.matches('+').count() <= MAX_HELD_COLUMNS as usize);
        }
        let mut right = "R".to_string();
        for _ in 0..40 {
            right = format!("(+ (S R) {right})");
        }
        assert_eq!(subtrees(&right), [right.clone()]);
        let reference: Vec<f64> = (0..50).map(|k| k as f64 * 0.01).collect();
        let tree = parse(&found[0]).unwrap();
        let mut interpreter = Interpreter::new(&tree);
        for (k, &r) in reference.iter().enumerate() {
            let want = interpreter.step(&Signals {
                r,
                ..Signals::default()
            });
            assert_eq!(
                open_loop_column(&tree, &reference)[k].to_bits(),
                want.to_bits()
            );
        }
    }

    #[test]
    fn open_loop_columns_are_the_interpreters_values() {
        let reference: Vec<f64> = (0..200)
            .map(|k| match k {
                17 => f64::NAN,
                40 => 0.0,
                41 => -0.0,
                _ => 0.013 * k as f64 - 0.7,
            })
            .collect();
        for expr in [
            "(S (* 2 R))",
            "(U (U (S R)))",
            "(/ 1 (U R))",
            "(/ R (- R R))",
            "(I (- R 0.5) (S R) (U (* R R)))",
            "(+ (U 3) (S 4))",
            "(* (S 2) 3)",
            "(I R 1 (/ R 0))",
        ] {
            let tree = parse(expr).unwrap();
            let column = open_loop_column(&tree, &reference);
            let mut interpreter = Interpreter::new(&tree);
            for (k, &r) in reference.iter().enumerate() {
                let inputs = Signals {
                    r,
                    c: 9.0,
                    p: -3.0,
                    v: 1.0,
                    a: 2.0,
                };
                let expected = interpreter.step(&inputs);
                assert_eq!(
                    column[k].to_bits(),
                    expected.to_bits(),
                    "{expr} at cycle {k}"
                );
            }
        }
    }

    #[test]
    #[should_panic(expected = "reads only R")]
    fn another_signal_is_a_callers_error() {
        open_loop_column(&parse("(+ R P)").unwrap(), &[0.0]);
    }
}
