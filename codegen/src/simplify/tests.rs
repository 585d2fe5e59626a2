//! Unit tests of the simplifier's public surface that the data-driven cases
//! do not cover: the report formats and inputs nested a million levels deep.

use expect_test::expect;

use super::simplify;
use crate::lang::interp::Interpreter;
use crate::lang::sexpr::parse;
use crate::lang::tree::{Node, Signal, Signals, Tree};

fn canon(src: &str) -> super::Canonical {
    simplify(&parse(src).expect("test expression parses"))
}

#[test]
fn difference_equation_lists_constant_linear_terms_and_remainder() {
    let c = canon("(+ 3 (+ (- (* 600 (- R P)) (* 40 (U V))) (U (S V))))");
    expect![[r#"
        u[k] = 3 + 600·R[k] - 600·P[k] - 40·V[k-1] + N[k]
        N[k] = (U (S V))"#]]
    .assert_eq(&c.difference_equation());
    expect!["u[k] = -2·C[k-2] + A[k]"]
        .assert_eq(&canon("(- A (U (U (* 2 C))))").difference_equation());
    expect!["u[k] = -0"].assert_eq(&canon("(* -0 5)").difference_equation());
}

#[test]
fn linear_table_is_aligned() {
    let c = canon("(+ 3 (- (* 600 (- R P)) (* 40 (U V))))");
    expect![[r#"
        signal  delay  coefficient
        1           -            3
        R           0          600
        P           0         -600
        V           1          -40
    "#]]
    .assert_eq(&c.linear_table());
    assert!(c.is_affine());
    assert!(!canon("(U 5)").is_affine());
}

/// A tree `op(op(…op(leaf)…))` given as prefix nodes `wrap` repeated `depth` times.
fn chain(wrap: &[Node], depth: usize, leaf: Node) -> Tree {
    let mut nodes = Vec::with_capacity(wrap.len() * depth + 1);
    for _ in 0..depth {
        nodes.extend_from_slice(wrap);
    }
    nodes.push(leaf);
    Tree::from_prefix(nodes).expect("chain is a complete tree")
}

#[test]
fn million_level_trees_do_not_overflow_and_stay_canonical() {
    const DEPTH: usize = 1_000_000;
    let r = Node::Input(Signal::R);
    let v = Node::Input(Signal::V);
    // Nested delays count: z^-1000000 R.
    let c = simplify(&chain(&[Node::Delay], DEPTH, r));
    assert_eq!(c.linear.len(), 1);
    assert_eq!(c.linear[0].delay, DEPTH as u32);
    assert_eq!(c.node_count(), DEPTH + 1);
    // R + U(R + U(R + …)): a million distinct delays, built Horner-style again.
    let c = simplify(&chain(&[Node::Add, r, Node::Delay], DEPTH, r));
    assert_eq!(c.linear.len(), DEPTH + 1);
    assert_eq!(c.to_tree().len(), 3 * DEPTH + 1);
    // A chain of sines stays one atom and keeps its shape.
    let sines = chain(&[Node::Sin], DEPTH, v);
    let c = simplify(&sines);
    assert_eq!(c.nonlinear.as_ref(), Some(&sines));
    // A left-deep chain (- (- (- V P) P) …): V − 1000000·P.
    let mut nodes = vec![Node::Sub; DEPTH];
    nodes.push(v);
    nodes.extend(std::iter::repeat_n(Node::Input(Signal::P), DEPTH));
    let c = simplify(&Tree::from_prefix(nodes).expect("complete"));
    assert!(c.is_affine());
    assert_eq!(c.linear.len(), 2);
    assert_eq!(c.linear[0].coef, -(DEPTH as f64));
    // Idempotence holds at this depth too.
    let again = simplify(&c.to_tree());
    assert_eq!(again, c);
}

#[test]
fn simplified_form_tracks_the_original_from_the_first_cycle() {
    let src = "(+ (I (U P) (U (+ 5 R)) (U (+ 5 R))) (* 3 (- (S (U (U V))) C)))";
    let tree = parse(src).expect("parses");
    let simple = simplify(&tree).to_tree();
    let mut a = Interpreter::new(&tree);
    let mut b = Interpreter::new(&simple);
    for k in 0..20 {
        let x = k as f64 * 0.37 - 2.0;
        let s = Signals {
            r: x,
            c: -x * 0.5,
            p: (x * 1.3).sin(),
            v: x * x - 1.0,
            a: 0.0,
        };
        let (ya, yb) = (a.eval(&s), b.eval(&s));
        assert!(
            (ya - yb).abs() <= 1e-12 * ya.abs().max(1.0),
            "k = {k}: {ya} vs {yb}"
        );
    }
}

#[test]
fn delayed_constants_live_in_the_nonlinear_part() {
    let c = canon("(U (+ 5 (* 2 R)))");
    assert_eq!(c.constant, 0.0);
    assert_eq!(
        c.linear,
        vec![super::LinearTerm {
            signal: Signal::R,
            delay: 1,
            coef: 2.0
        }]
    );
    assert_eq!(c.nonlinear, Some(parse("(U 5)").expect("parses")));
    expect![[r#"
        u[k] = 2·R[k-1] + N[k]
        N[k] = (U 5)"#]]
    .assert_eq(&c.difference_equation());
    // The tree shares the delay between the linear and the nonlinear part.
    expect!["(U (+ 5 (* 2 R)))"].assert_eq(&c.to_string());
    assert_eq!(c.node_count(), 6);
}

#[test]
fn canonical_fields_follow_the_invariants() {
    let c = canon("(+ (* 3 (- (U C) P)) (+ (S V) (* 2 (- (U R) (U C)))))");
    let keys: Vec<(Signal, u32)> = c.linear.iter().map(|t| (t.signal, t.delay)).collect();
    assert_eq!(keys, vec![(Signal::R, 1), (Signal::C, 1), (Signal::P, 0)]);
    assert!(c.linear.iter().all(|t| t.coef != 0.0));
    assert_eq!(c.nonlinear, Some(parse("(S V)").expect("parses")));
}
