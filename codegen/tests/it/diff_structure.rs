//! The structural difference of two trees: subtrees in place, moved and
//! changed, the lists' limit, and depth without recursion.

use codegen::compare::structure::{Change, Move, Side, StructureDiff, structure_diff};
use codegen::{Node, Signal, Tree, parse};
use rand::{RngExt, SeedableRng};
use testkit::TestRng;
use testkit::trees::{GpMethod, gp_tree};

/// The difference of two trees, listing up to `limit` entries, after
/// checking that every node of each side is in exactly one class.
fn structure_limited(a: &Tree, b: &Tree, limit: usize) -> StructureDiff {
    let d = structure_diff(a, b, limit);
    assert_eq!(d.nodes, (a.len(), b.len()));
    assert_eq!(d.in_place + d.moved + d.changed.0, a.len(), "{d:#?}");
    assert_eq!(d.in_place + d.moved + d.changed.1, b.len(), "{d:#?}");
    assert!(d.changes.len() <= limit.min(d.change_count), "{d:#?}");
    assert!(d.moves.len() <= limit.min(d.move_count), "{d:#?}");
    assert_eq!(d.identical(), a == b, "{d:#?}");
    d
}

fn structure(a: &str, b: &str) -> StructureDiff {
    structure_limited(&parse(a).unwrap(), &parse(b).unwrap(), 10)
}

fn side(text: &str, nodes: usize) -> Side {
    Side {
        text: text.to_string(),
        nodes,
    }
}

fn change(at: &str, a: Side, b: Side, changed: (usize, usize)) -> Change {
    Change {
        at: at.to_string(),
        operator_only: false,
        a,
        b,
        changed,
    }
}

#[test]
fn identical_trees_are_all_in_place() {
    let src = "(I (- R P) (S (* 40 V)) (U (S A)))";
    let d = structure(src, src);
    assert!(d.identical());
    assert_eq!((d.in_place, d.moved, d.changed), (11, 0, (0, 0)));
    assert!(d.changes.is_empty() && d.moves.is_empty());
}

#[test]
fn a_changed_leaf_is_one_change_with_both_sides() {
    let d = structure(
        "(I (- R P) (S (* 40 V)) (U (S A)))",
        "(I (- R P) (S (* 41 V)) (U (S A)))",
    );
    assert_eq!(
        d.changes,
        [change("2.1.1", side("40", 1), side("41", 1), (1, 1))]
    );
    assert!(d.moves.is_empty());
    assert_eq!((d.in_place, d.moved, d.changed), (10, 0, (1, 1)));
}

#[test]
fn a_subtree_taken_to_another_operand_is_moved() {
    let d = structure(
        "(+ (* (S (* 40 V)) R) (U P))",
        "(+ (* P R) (U (S (* 40 V))))",
    );
    assert_eq!(
        d.moves,
        [Move {
            mark: 1,
            text: "(S (* 40 V))".to_string(),
            nodes: 4,
            from: "1.1".to_string(),
            to: "2.1".to_string(),
        }]
    );
    // Where it left and where it arrived, the other side has a P.
    assert_eq!(
        d.changes,
        [
            change("1.1", side("#1", 4), side("P", 1), (0, 1)),
            change("2.1", side("P", 1), side("#1", 4), (1, 0)),
        ]
    );
    assert_eq!((d.in_place, d.moved, d.changed), (4, 4, (1, 1)));
}

#[test]
fn swapped_operands_are_moves_and_no_change() {
    let d = structure("(- (* 40 V) (S (+ R P)))", "(- (S (+ R P)) (* 40 V))");
    assert!(d.changes.is_empty(), "{d:#?}");
    let moved: Vec<_> = d
        .moves
        .iter()
        .map(|m| (m.text.as_str(), m.from.as_str(), m.to.as_str()))
        .collect();
    assert_eq!(moved, [("(S (+ R P))", "2", "1"), ("(* 40 V)", "1", "2")]);
    assert_eq!((d.in_place, d.moved, d.changed), (1, 7, (0, 0)));
}

#[test]
fn a_wrapped_subtree_reads_as_its_mark() {
    let d = structure("(* 40 (S (+ R P)))", "(* 40 (U (S (+ R P))))");
    assert_eq!(
        d.changes,
        [change("2", side("#1", 4), side("(U #1)", 5), (0, 1))]
    );
    assert_eq!(
        (d.moves[0].from.as_str(), d.moves[0].to.as_str()),
        ("2", "2.1")
    );
}

#[test]
fn a_changed_operator_keeps_its_operands_in_place() {
    let d = structure("(+ (* 40 V) (S R))", "(- (* 40 V) (U R))");
    assert_eq!(
        d.changes,
        [
            Change {
                operator_only: true,
                ..change("root", side("+", 1), side("-", 1), (1, 1))
            },
            Change {
                operator_only: true,
                ..change("2", side("S", 1), side("U", 1), (1, 1))
            },
        ]
    );
    assert_eq!((d.in_place, d.changed), (4, (2, 2)));
    // Operators of different arities make a changed place; an operand at
    // the same position, here the first, is still in place.
    let d = structure("(+ (* 40 V) R)", "(S (* 40 V))");
    assert_eq!(
        d.changes,
        [change(
            "root",
            side("(+ (* 40 V) R)", 5),
            side("(S (* 40 V))", 4),
            (2, 1)
        )]
    );
    assert_eq!((d.in_place, d.moved), (3, 0));
}

/// A sum of `leaves` constants, `first`, `first + 1`, …, as a balanced tree.
fn sum_of_constants(first: u32, leaves: u32) -> Tree {
    let mut level: Vec<Tree> = (first..first + leaves)
        .map(|c| Tree::leaf(Node::Const(f64::from(c))))
        .collect();
    while level.len() > 1 {
        level = level
            .chunks(2)
            .map(|pair| match pair {
                [x, y] => Tree::apply(Node::Add, &[x, y]),
                [x] => x.clone(),
                _ => unreachable!(),
            })
            .collect();
    }
    level.pop().unwrap()
}

#[test]
fn the_lists_stop_at_the_limit_and_the_counts_do_not() {
    let d = structure_limited(&sum_of_constants(1, 16), &sum_of_constants(101, 16), 10);
    assert_eq!((d.change_count, d.changes.len()), (16, 10));
    assert_eq!((d.in_place, d.changed), (15, (16, 16)));
    assert!(d.changes.iter().all(|c| c.a.nodes == 1 && c.b.nodes == 1));
}

#[test]
fn a_large_side_is_one_short_line() {
    let big = sum_of_constants(1, 200);
    let d = structure_limited(&big, &Tree::leaf(Node::Input(Signal::P)), 10);
    let [c] = d.changes.as_slice() else {
        panic!("{d:#?}")
    };
    assert_eq!(
        (c.at.as_str(), c.a.nodes, c.b.text.as_str()),
        ("root", 399, "P")
    );
    assert!(c.a.text.chars().count() <= 64, "{}", c.a.text);
    assert!(
        c.a.text.starts_with("(+ (+ ") && c.a.text.contains('…'),
        "{}",
        c.a.text
    );
}

#[test]
fn a_deep_tree_is_compared_without_recursion() {
    let chain = |leaf: Signal| {
        let mut nodes = vec![Node::Sin; 200_000];
        nodes.push(Node::Input(leaf));
        Tree::from_prefix(nodes).unwrap()
    };
    let d = structure_limited(&chain(Signal::V), &chain(Signal::P), 10);
    assert_eq!(
        d.changes,
        [change(
            "1.1.1.1.1.….1.1.1.1.1 (200000 levels)",
            side("V", 1),
            side("P", 1),
            (1, 1)
        )]
    );
    assert_eq!(d.in_place, 200_000);
    assert!(structure_limited(&chain(Signal::V), &chain(Signal::V), 10).identical());
}

#[test]
fn random_pairs_and_edited_copies_keep_the_classes_whole() {
    let mut rng = TestRng::seed_from_u64(16);
    for _ in 0..300 {
        let a = gp_tree(&mut rng, 7, GpMethod::Grow);
        let b = gp_tree(&mut rng, 7, GpMethod::Grow);
        structure_limited(&a, &b, 4);
        // A copy of `a` with one subtree replaced by one of `b`.
        let at = rng.random_range(0..a.len());
        let from = rng.random_range(0..b.len());
        let edited = a.replace_subtree(at, &b.nodes()[b.subtree(from)]);
        let d = structure_limited(&a, &edited, 4);
        assert!(d.identical() || d.change_count + d.move_count > 0, "{d:#?}");
        assert!(structure_limited(&a, &a, 4).identical());
    }
}
