//! A multi-line outline of a tree: one node per line, indented by depth.
//!
//! The one-line s-expression is hard to compare by eye and a line diff of it
//! is useless; with one node per line a unified diff (see [`crate::compare::diff`])
//! points at the changed subtree. The printer is iterative, so any depth
//! works; past [`MAX_INDENT_LEVELS`] levels the indentation stops growing and
//! the depth is written as a number instead, so the output stays linear in
//! the tree's size.

use std::fmt::Write as _;

use crate::lang::sexpr::format_constant;
use crate::lang::tree::{Node, Tree};

/// Indentation grows two spaces per level up to this depth.
pub const MAX_INDENT_LEVELS: usize = 32;

/// The label of one node: its operator symbol, signal name or constant.
pub fn node_label(node: &Node) -> String {
    match node {
        Node::Const(c) => format_constant(*c),
        Node::Input(s) => s.name().to_string(),
        f => f.symbol().unwrap_or("?").to_string(),
    }
}

/// The outline of `tree`, every line ending in `\n`. For example
/// `(+ (* 27 R) (U V))` prints as
///
/// ```text
/// +
///   *
///     27
///     R
///   U
///     V
/// ```
pub fn pretty(tree: &Tree) -> String {
    let mut out = String::with_capacity(tree.len() * 8);
    // Children still to print for each open function node.
    let mut open: Vec<usize> = Vec::new();
    for node in tree.nodes() {
        while matches!(open.last(), Some(0)) {
            open.pop();
        }
        let depth = open.len();
        for _ in 0..depth.min(MAX_INDENT_LEVELS) {
            out.push_str("  ");
        }
        if depth > MAX_INDENT_LEVELS {
            let _ = write!(out, "[depth {depth}] ");
        }
        out.push_str(&node_label(node));
        out.push('\n');
        if let Some(remaining) = open.last_mut() {
            *remaining -= 1;
        }
        if node.arity() > 0 {
            open.push(node.arity());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::sexpr::parse;

    #[test]
    fn one_node_per_line_indented_by_depth() {
        let tree = parse("(+ (* 27 R) (I (S V) -0.5 C))").unwrap();
        assert_eq!(
            pretty(&tree),
            "+\n  *\n    27\n    R\n  I\n    S\n      V\n    -0.5\n    C\n"
        );
    }

    #[test]
    fn deep_trees_stay_linear() {
        let mut nodes = vec![Node::Sin; 100_000];
        nodes.push(Node::Input(crate::lang::tree::Signal::V));
        let text = pretty(&Tree::from_prefix(nodes).unwrap());
        assert_eq!(text.lines().count(), 100_001);
        assert!(text.ends_with("[depth 100000] V\n"));
        assert!(text.len() < 100_001 * (2 * MAX_INDENT_LEVELS + 20));
    }
}
