//! Symmetry constraints as tree transforms (docs/model.md §12.2): the tree
//! whose output is the control actually applied, given the evolved tree g.
//!
//! With [`Symmetry::Odd`] the applied control is the odd part of g,
//! `u(x) = (g(x) − g(−x)) / 2`, where `−x` negates every input signal
//! (R, C, P, V, A, and so also their delayed values). As a tree that is
//! [`odd_part`]`(g) = (* 0.5 (- g g'))` with `g' =` [`mirrored`]`(g)`, g with
//! every signal leaf `s` replaced by `(* -1 s)`: `−1·s` is IEEE-exact
//! negation (the sign of a zero included), so g' computes on x exactly what
//! g computes on −x, and each half has its own delay nodes, so its own
//! state. Subtracting in the other order negates exactly (round to nearest
//! is symmetric) and so does halving, hence `u(−x) = −u(x)` bit for bit,
//! except for the sign of a zero output (`a − a` is +0 in either order) and
//! the sign and payload of a NaN. The transform is pure and knows
//! nothing of the GP: the GP evolves g and evaluates [`Symmetry::applied`].

use std::borrow::Cow;

use crate::lang::tree::{Node, Tree};

/// A symmetry the applied control is given by construction (`gp.symmetry`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Symmetry {
    /// None: the applied control is the tree itself (the paper's GP).
    #[default]
    None,
    /// Odd: the applied control is the tree's [`odd_part`], so `u(−x) = −u(x)`.
    Odd,
}

impl Symmetry {
    /// Whether this is [`Symmetry::None`], the default.
    pub fn is_none(&self) -> bool {
        *self == Symmetry::None
    }

    /// The name used in configuration files (`"none"`, `"odd"`).
    pub fn name(self) -> &'static str {
        match self {
            Symmetry::None => "none",
            Symmetry::Odd => "odd",
        }
    }

    /// The tree whose output is the applied control when `tree` is the
    /// evolved one: `tree` itself, or its [`odd_part`].
    pub fn applied(self, tree: &Tree) -> Cow<'_, Tree> {
        match self {
            Symmetry::None => Cow::Borrowed(tree),
            Symmetry::Odd => Cow::Owned(odd_part(tree)),
        }
    }
}

/// The constant that negates a signal exactly: `(* -1 s)` is `−s`.
const NEGATE: f64 = -1.0;

/// `tree` with every signal leaf `s` replaced by `(* -1 s)`: on inputs x it
/// computes, bit for bit, what `tree` computes on −x (constants and
/// functions unchanged, delay nodes where they were).
pub fn mirrored(tree: &Tree) -> Tree {
    let signals = tree
        .nodes()
        .iter()
        .filter(|n| matches!(n, Node::Input(_)))
        .count();
    let mut nodes = Vec::with_capacity(tree.len() + 2 * signals);
    for &node in tree.nodes() {
        if let Node::Input(_) = node {
            nodes.extend([Node::Mul, Node::Const(NEGATE)]);
        }
        nodes.push(node);
    }
    Tree::from_prefix(nodes).expect("a leaf replaced by a complete subtree keeps the tree complete")
}

/// The odd part of `tree`, `(* 0.5 (- tree (mirrored tree)))`: its output is
/// `(g(x) − g(−x)) / 2` for g = `tree`.
pub fn odd_part(tree: &Tree) -> Tree {
    let difference = Tree::apply(Node::Sub, &[tree, &mirrored(tree)]);
    Tree::apply(Node::Mul, &[&Tree::leaf(Node::Const(0.5)), &difference])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::sexpr::{parse, print};

    #[test]
    fn the_transform_is_spelled_out() {
        let g = parse("(+ (* 3 R) (U (S V)))").unwrap();
        assert_eq!(print(&mirrored(&g)), "(+ (* 3 (* -1 R)) (U (S (* -1 V))))");
        assert_eq!(
            print(&odd_part(&g)),
            "(* 0.5 (- (+ (* 3 R) (U (S V))) (+ (* 3 (* -1 R)) (U (S (* -1 V))))))"
        );
        // A tree without signals is constant, so its odd part is 0.
        assert_eq!(print(&mirrored(&parse("(U 5)").unwrap())), "(U 5)");
        assert!(matches!(Symmetry::None.applied(&g), Cow::Borrowed(t) if *t == g));
        assert_eq!(*Symmetry::Odd.applied(&g), odd_part(&g));
        assert!(Symmetry::default().is_none() && !Symmetry::Odd.is_none());
        assert_eq!(
            (Symmetry::None.name(), Symmetry::Odd.name()),
            ("none", "odd")
        );
        // The text form parses back to the same tree, so best.sexp holds it exactly.
        let odd = odd_part(&g);
        assert_eq!(parse(&print(&odd)).unwrap(), odd);
    }
}
