//! Trees for people: a subtree as one s-expression line of bounded width,
//! and a position in a tree as the operand numbers leading to it.
//!
//! A comparison names subtrees of any size, up to whole trees of millions of
//! nodes, yet each must fit on a line of a report. [`compact`] prints the
//! subtree whole when it fits in the width, and otherwise cut at the
//! deepest level that fits: below it every function node is written `…`
//! (its leaves still show), so the top of the subtree keeps its shape.
//! Subtrees the caller marks are written as their mark (`#3`), which names
//! them in another list. Every walk is iterative and stops at the width, so
//! the cost is bounded by the width, not by the tree.

use std::fmt::Write as _;

use crate::lang::sexpr::format_constant;
use crate::lang::tree::{Node, Tree};
use crate::lang::walk;

/// The label of one node: its operator symbol, signal name or constant.
pub fn node_label(node: &Node) -> String {
    match node {
        Node::Const(c) => format_constant(*c),
        Node::Input(s) => s.name().to_string(),
        f => f.symbol().unwrap_or("?").to_string(),
    }
}

/// One past the last node of every node's subtree (prefix order).
fn subtree_ends(nodes: &[Node]) -> Vec<usize> {
    let mut end = vec![0; nodes.len()];
    walk::fold(nodes, |i, node, mut children| {
        let mut e = i + 1;
        for _ in 0..node.arity() {
            e = children.child();
        }
        end[i] = e;
        e
    });
    end
}

/// `tree` as one line of at most `width` characters where its top level
/// fits at all; see [`compact_at`].
pub fn compact(tree: &Tree, width: usize) -> String {
    compact_at(tree.nodes(), &subtree_ends(tree.nodes()), 0, width, |_| {
        None
    })
}

/// The subtree of `nodes` at `root` (`end` from `subtree_ends`) as one
/// line: whole if it fits in `width` characters, else cut at the deepest
/// level that fits, function nodes below it written `…`. A node for which
/// `mark` gives `Some(k)` is written `#k` in place of its subtree. The first
/// level is always shown, even when it is wider.
pub fn compact_at(
    nodes: &[Node],
    end: &[usize],
    root: usize,
    width: usize,
    mark: impl Fn(usize) -> Option<usize>,
) -> String {
    if let Some(whole) = print_cut(nodes, end, root, usize::MAX, width, &mark) {
        return whole;
    }
    let mut best = print_cut(nodes, end, root, 1, usize::MAX, &mark).expect("no width limit");
    for levels in 2.. {
        match print_cut(nodes, end, root, levels, width, &mark) {
            Some(text) => best = text,
            None => break,
        }
    }
    best
}

/// The subtree at `root` with function nodes deeper than `levels` written
/// `…`, or `None` as soon as it grows past `width` characters.
fn print_cut(
    nodes: &[Node],
    end: &[usize],
    root: usize,
    levels: usize,
    width: usize,
    mark: &impl Fn(usize) -> Option<usize>,
) -> Option<String> {
    let mut out = String::new();
    // Operands still to print for each open list.
    let mut open: Vec<usize> = Vec::new();
    let mut i = root;
    while i < end[root] {
        if let Some(left) = open.last_mut() {
            *left -= 1;
            out.push(' ');
        }
        let node = nodes[i];
        if let Some(k) = mark(i) {
            i = end[i];
            let _ = write!(out, "#{k}");
        } else if node.is_terminal() {
            i += 1;
            out.push_str(&node_label(&node));
        } else if open.len() >= levels {
            i = end[i];
            out.push('…');
        } else {
            i += 1;
            open.push(node.arity());
            let _ = write!(out, "({}", node_label(&node));
        }
        while matches!(open.last(), Some(0)) {
            open.pop();
            out.push(')');
        }
        // Counted in characters: `…` is one, and so is every ASCII byte.
        if out.chars().count() > width {
            return None;
        }
    }
    Some(out)
}

/// A position as the operand numbers from the root, first operand 1 (its
/// place in the s-expression's list after the operator): `root`, `2`,
/// `2.1.3`. A path of more than 12 levels shows its first and last five.
pub fn format_path(path: &[u32]) -> String {
    let join = |part: &[u32]| {
        let mut s = String::new();
        for (k, n) in part.iter().enumerate() {
            if k > 0 {
                s.push('.');
            }
            let _ = write!(s, "{n}");
        }
        s
    };
    match path.len() {
        0 => "root".to_string(),
        1..=12 => join(path),
        levels => format!(
            "{}.….{} ({levels} levels)",
            join(&path[..5]),
            join(&path[levels - 5..])
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::sexpr::parse;
    use crate::lang::tree::Signal;

    fn line(src: &str, width: usize) -> String {
        compact(&parse(src).unwrap(), width)
    }

    #[test]
    fn a_tree_that_fits_prints_whole() {
        let src = "(+ (* 27 R) (I (S V) -0.5 C))";
        assert_eq!(line(src, 80), src);
        assert_eq!(line(src, src.len()), src);
    }

    #[test]
    fn a_wide_tree_is_cut_at_the_deepest_level_that_fits() {
        let src = "(+ (* 27 R) (I (S (- V P)) -0.5 C))";
        assert_eq!(line(src, src.len() - 1), "(+ (* 27 R) (I (S …) -0.5 C))");
        assert_eq!(line(src, 25), "(+ (* 27 R) (I … -0.5 C))");
        assert_eq!(line(src, 24), "(+ … …)");
        // The first level shows even when it is wider than asked.
        assert_eq!(line(src, 3), "(+ … …)");
        assert_eq!(line("R", 0), "R");
    }

    #[test]
    fn marked_subtrees_print_as_their_mark() {
        let tree = parse("(+ (* 27 R) (S V))").unwrap();
        let ends = subtree_ends(tree.nodes());
        let text = compact_at(tree.nodes(), &ends, 0, 80, |i| (i == 1).then_some(4));
        assert_eq!(text, "(+ #4 (S V))");
        assert_eq!(compact_at(tree.nodes(), &ends, 4, 80, |_| None), "(S V)");
    }

    #[test]
    fn deep_trees_cost_the_width() {
        let mut nodes = vec![Node::Sin; 1_000_000];
        nodes.push(Node::Input(Signal::V));
        let text = compact(&Tree::from_prefix(nodes).unwrap(), 40);
        assert!(text.chars().count() <= 40, "{text}");
        assert!(text.starts_with("(S (S (S "), "{text}");
        assert!(text.contains('…'), "{text}");
    }

    #[test]
    fn paths_count_operands_from_one() {
        assert_eq!(format_path(&[]), "root");
        assert_eq!(format_path(&[2, 1, 3]), "2.1.3");
        let deep: Vec<u32> = (0..1000).map(|k| 1 + k % 3).collect();
        assert_eq!(format_path(&deep), "1.2.3.1.2.….3.1.2.3.1 (1000 levels)");
    }
}
