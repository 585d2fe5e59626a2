//! The post-order walk over a prefix arena: children before parents, with
//! an explicit stack, so no tree depth can overflow the call stack.
//!
//! Every pass that computes a node from its children walks this way: the
//! interpreter's compilation to postfix, the open-loop analysis and
//! columns, the simplifier's rules pass, the emitter, and the JIT's layout
//! and lowering. They differ only in the order of a node's children:
//!
//! - [`fold`] (and [`try_fold`]) walks in the *interpreter's order*, last
//!   child first. In prefix order that post-order is exactly the array read
//!   backwards, so it needs no stack of nodes, only one of the children's
//!   values, which [`Operands`] hands over first child first. The emitted
//!   Rust writes its statements in this order, so it is the interpreter's.
//! - [`walk`] lets a [`Visitor`] choose each node's child order and skip a
//!   subtree whose value it already knows, with a stack of open nodes; the
//!   JIT emits children holding a sine first, then by register need, and
//!   reuses identical subtrees.

use std::convert::Infallible;

use crate::lang::tree::Node;

/// The values of a node's children, handed to a [`fold`] visitor first
/// child first.
#[derive(Debug)]
pub struct Operands<'s, V>(std::iter::Rev<std::vec::Drain<'s, V>>);

impl<V> Operands<'_, V> {
    /// The next child's value: the first child's on the first call.
    ///
    /// # Panics
    /// If called more often than the node has children.
    pub fn child(&mut self) -> V {
        self.0
            .next()
            .expect("a visitor takes at most one value per child")
    }
}

/// Computes a value for every node of the complete prefix expression
/// `nodes`, children before parents in the interpreter's order (last child
/// first), and returns the root's. `visit(index, node, operands)` gets the
/// values of the node's children in [`Operands`], first child first.
pub fn fold<V>(nodes: &[Node], mut visit: impl FnMut(usize, Node, Operands<'_, V>) -> V) -> V {
    match try_fold::<V, Infallible>(nodes, |index, node, operands| {
        Ok(visit(index, node, operands))
    }) {
        Ok(value) => value,
        Err(never) => match never {},
    }
}

/// [`fold`] with a visitor that can fail: the first error ends the walk.
pub fn try_fold<V, E>(
    nodes: &[Node],
    mut visit: impl FnMut(usize, Node, Operands<'_, V>) -> Result<V, E>,
) -> Result<V, E> {
    // Reading the prefix array backwards finishes the last child's subtree
    // first, so a node's children are the top values, its first on top.
    let mut values: Vec<V> = Vec::new();
    for (index, &node) in nodes.iter().enumerate().rev() {
        let first_child = values
            .len()
            .checked_sub(node.arity())
            .expect("a complete prefix expression finishes every child before its parent");
        let value = visit(index, node, Operands(values.drain(first_child..).rev()))?;
        values.push(value);
    }
    Ok(values
        .pop()
        .expect("a complete prefix expression has a root"))
}

/// What a [`walk`] asks of the pass that drives it.
pub trait Visitor {
    /// The prefix indices of the children of `node` in the order to walk
    /// them; the first `arity` entries are used.
    fn child_order(&self, node: usize, arity: usize) -> [u32; 3];
    /// Called before the subtree at `node` is walked; `false` skips it (its
    /// value is already known).
    fn enter(&mut self, node: usize) -> bool;
    /// Called once every child of `node` has been walked or skipped.
    fn leave(&mut self, node: usize);
}

/// A node whose children are being walked, in the order chosen for them.
struct Frame {
    node: u32,
    order: [u32; 3],
    arity: u8,
    next: u8,
}

impl Frame {
    fn new(nodes: &[Node], visitor: &impl Visitor, node: u32) -> Frame {
        let arity = nodes[node as usize].arity();
        Frame {
            node,
            order: visitor.child_order(node as usize, arity),
            arity: arity as u8,
            next: 0,
        }
    }
}

/// Walks the subtree of `nodes` rooted at `root` in post-order, each
/// node's children in the order [`Visitor::child_order`] gives, skipping
/// every subtree [`Visitor::enter`] declines.
pub fn walk(nodes: &[Node], root: usize, visitor: &mut impl Visitor) {
    if !visitor.enter(root) {
        return;
    }
    let mut stack = vec![Frame::new(nodes, &*visitor, root as u32)];
    while let Some(top) = stack.last_mut() {
        if top.next < top.arity {
            let child = top.order[top.next as usize];
            top.next += 1;
            if visitor.enter(child as usize) {
                stack.push(Frame::new(nodes, &*visitor, child));
            }
            continue;
        }
        let node = top.node as usize;
        stack.pop();
        visitor.leave(node);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::sexpr::{parse, print};
    use crate::lang::tree::{Signal, Tree};

    /// The tree rebuilt bottom-up as text: the fold hands children over in
    /// natural order whatever order it visits them in.
    fn rebuilt(tree: &Tree) -> String {
        fold(tree.nodes(), |_, node, mut operands| match node.arity() {
            0 => print(&Tree::leaf(node)),
            arity => {
                let children: Vec<String> = (0..arity).map(|_| operands.child()).collect();
                format!("({} {})", node.symbol().unwrap(), children.join(" "))
            }
        })
    }

    #[test]
    fn fold_visits_in_the_interpreters_order_and_hands_children_first_to_last() {
        let tree = parse("(+ (* R 2) (I P (S V) C))").unwrap();
        let mut order = Vec::new();
        fold(tree.nodes(), |index, _, _| order.push(index));
        assert_eq!(order, [8, 7, 6, 5, 4, 3, 2, 1, 0]);
        assert_eq!(rebuilt(&tree), "(+ (* R 2) (I P (S V) C))");
        let failed: Result<(), &str> =
            try_fold(
                tree.nodes(),
                |index, _, _| if index == 4 { Err("stop") } else { Ok(()) },
            );
        assert_eq!(failed, Err("stop"));
    }

    /// Records the walk, children in reverse order, skipping every `S`.
    struct Recorder<'t> {
        tree: &'t Tree,
        left: Vec<usize>,
    }

    impl Visitor for Recorder<'_> {
        fn child_order(&self, node: usize, arity: usize) -> [u32; 3] {
            let mut order = [0u32; 3];
            for (slot, child) in order
                .iter_mut()
                .zip(self.tree.children(node).into_iter().rev())
            {
                *slot = child as u32;
            }
            debug_assert_eq!(self.tree.children(node).len(), arity);
            order
        }
        fn enter(&mut self, node: usize) -> bool {
            !matches!(self.tree.nodes()[node], Node::Sin)
        }
        fn leave(&mut self, node: usize) {
            self.left.push(node);
        }
    }

    #[test]
    fn walk_follows_the_chosen_order_and_skips_what_is_known() {
        let tree = parse("(+ (* R 2) (I P (S V) C))").unwrap();
        let mut recorder = Recorder {
            tree: &tree,
            left: Vec::new(),
        };
        walk(tree.nodes(), 0, &mut recorder);
        assert_eq!(recorder.left, [8, 5, 4, 3, 2, 1, 0]);
    }

    #[test]
    fn deep_trees_do_not_overflow() {
        let mut nodes = vec![Node::Delay; 1_000_000];
        nodes.push(Node::Input(Signal::R));
        let tree = Tree::from_prefix(nodes).unwrap();
        let mut count = 0usize;
        let depth = fold(tree.nodes(), |_, node, mut operands| {
            count += 1;
            if node.arity() == 0 {
                1
            } else {
                operands.child() + 1
            }
        });
        assert_eq!((depth, count), (1_000_001, 1_000_001));
        let mut chain = Chain(0);
        walk(tree.nodes(), 0, &mut chain);
        assert_eq!(chain.0, 1_000_001);
    }

    /// Counts the nodes of a chain of unary nodes.
    struct Chain(usize);

    impl Visitor for Chain {
        fn child_order(&self, node: usize, _arity: usize) -> [u32; 3] {
            [node as u32 + 1, 0, 0]
        }
        fn enter(&mut self, _node: usize) -> bool {
            true
        }
        fn leave(&mut self, _node: usize) {
            self.0 += 1;
        }
    }
}
