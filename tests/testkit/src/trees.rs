//! Random trees, all built by one prefix-order builder ([`build`]) that asks
//! a rule for the node of each slot: [`random_tree`] aims at a size (the
//! JIT's trees, constants of every IEEE kind), [`grow_tree`] stops at a depth
//! or by chance (the reader's trees), [`gp_tree`] draws like the GP's GROW
//! and FULL (the simplifier's trees, the GP's integer constants). The
//! rewrites at the end turn a tree into a variant of itself.

use codegen::{Node, Signal, Tree};
use rand::RngExt;

use crate::TestRng;

/// The slot the next node fills.
#[derive(Clone, Copy, Debug)]
pub struct Slot {
    /// Depth of the slot, the root's being 1.
    pub depth: usize,
    /// Nodes placed before it.
    pub placed: usize,
    /// Subtrees still to be drawn, this one included.
    pub open: usize,
}

/// The tree whose nodes `choose` picks slot by slot, in prefix order, with
/// an explicit stack of open slots (no recursion, whatever the depth). All
/// children of a node have the same depth, so the slots on the stack are
/// interchangeable and popping them yields prefix order; `choose` draws in
/// that order too.
pub fn build(mut choose: impl FnMut(Slot) -> Node) -> Tree {
    let mut nodes = Vec::new();
    // Depths of the slots still to fill; the top is the next in prefix order.
    let mut pending = vec![1usize];
    while let Some(depth) = pending.pop() {
        let node = choose(Slot {
            depth,
            placed: nodes.len(),
            open: pending.len() + 1,
        });
        nodes.push(node);
        pending.extend(std::iter::repeat_n(depth + 1, node.arity()));
    }
    Tree::from_prefix(nodes).expect("the builder fills every open slot")
}

/// The GP's ephemeral random constant: an integer 1 … 100.
pub fn gp_constant(rng: &mut TestRng) -> f64 {
    f64::from(rng.random_range(1..=100u32))
}

/// A constant for the JIT: integers 1 … 100 like the GP's, and non-integers
/// of every kind (fractions, signed zeros, subnormals, huge values).
pub fn corner_constant(rng: &mut TestRng) -> f64 {
    match rng.random_range(0..10) {
        0..=5 => gp_constant(rng),
        6 => rng.random_range(-10.0..10.0),
        7 => [0.0, -0.0, 5e-324, -2.5e-310][rng.random_range(0..4)],
        8 => [1e300, -1e300, 1e-300, 1.5e308][rng.random_range(0..4)],
        _ => rng.random_range(-1e3..1e3),
    }
}

/// A constant from one of the classes that print differently, NaNs (with a
/// random payload and sign) and infinities included.
pub fn printable_constant(rng: &mut TestRng) -> f64 {
    match rng.random_range(0..12) {
        0..=3 => gp_constant(rng),
        4 => -gp_constant(rng),
        5 => rng.random_range(-1000.0..1000.0),
        6 => {
            if rng.random_bool(0.5) {
                0.0
            } else {
                -0.0
            }
        }
        7 => rng.random_range(-1.0..1.0) * 1e-300,
        8 => rng.random_range(-1.0..1.0) * 1e300,
        9 => f64::from_bits(rng.random_range(1..1u64 << 52)), // subnormal
        10 => [f64::INFINITY, f64::NEG_INFINITY][rng.random_range(0..2)],
        _ => f64::from_bits(0x7ff0_0000_0000_0001 | rng.random::<u64>()),
    }
}

/// One of the seven functions, uniformly.
pub fn random_function(rng: &mut TestRng) -> Node {
    Node::FUNCTIONS[rng.random_range(0..Node::FUNCTIONS.len())]
}

/// A terminal: one of R C P V A, or (a fair coin) a constant from `constant`.
pub fn random_terminal(rng: &mut TestRng, constant: fn(&mut TestRng) -> f64) -> Node {
    if rng.random_bool(0.5) {
        Node::Input(Signal::ALL[rng.random_range(0..Signal::ALL.len())])
    } else {
        Node::Const(constant(rng))
    }
}

/// A tree of at most about `max_nodes` nodes over all seven functions, with
/// [`corner_constant`]s. Half the trees branch freely (and often stay
/// small), half are filled up to their target size.
pub fn random_tree(rng: &mut TestRng, max_nodes: usize) -> Tree {
    let target = rng.random_range(1..=max_nodes.max(1));
    let function_probability = if rng.random_bool(0.5) { 0.6 } else { 0.9 };
    build(|slot| {
        let room = slot.placed + slot.open < target;
        if room && rng.random_bool(function_probability) {
            random_function(rng)
        } else {
            random_terminal(rng, corner_constant)
        }
    })
}

/// A GROW-like tree: each slot is a terminal with probability `leaf` or at
/// depth `max_depth`, otherwise a function; constants from `constant`.
pub fn grow_tree(
    rng: &mut TestRng,
    max_depth: usize,
    leaf: f64,
    constant: fn(&mut TestRng) -> f64,
) -> Tree {
    build(|slot| {
        if slot.depth >= max_depth || rng.random_bool(leaf) {
            random_terminal(rng, constant)
        } else {
            random_function(rng)
        }
    })
}

/// How [`gp_tree`] fills the slots above its depth limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpMethod {
    /// Any primitive, function or terminal, equally likely.
    Grow,
    /// Functions only, so every leaf sits at the depth limit.
    Full,
}

/// A tree as the GP's GROW or FULL builder draws it (ECJ's: the primitives
/// are the seven functions, R C P V A and the ephemeral constant, which
/// counts as one terminal; terminals only at `max_depth`), with
/// [`gp_constant`]s. The GP's own builder, `gp::engine::build`, is out of
/// reach here: testkit knows codegen only, so that codegen's tests can use it.
pub fn gp_tree(rng: &mut TestRng, max_depth: usize, method: GpMethod) -> Tree {
    let functions = Node::FUNCTIONS.len();
    let terminals = Signal::ALL.len() + 1;
    build(|slot| {
        let pick = if slot.depth >= max_depth {
            functions + rng.random_range(0..terminals)
        } else {
            match method {
                GpMethod::Full => rng.random_range(0..functions),
                GpMethod::Grow => rng.random_range(0..functions + terminals),
            }
        };
        match pick.checked_sub(functions) {
            None => Node::FUNCTIONS[pick],
            Some(terminal) => match Signal::ALL.get(terminal) {
                Some(&signal) => Node::Input(signal),
                None => Node::Const(gp_constant(rng)),
            },
        }
    })
}

/// `tree` with every node replaced by `rewrite` of it, in prefix order; the
/// rewrite must keep each node's arity.
pub fn map_nodes(tree: &Tree, rewrite: impl FnMut(Node) -> Node) -> Tree {
    let nodes = tree.nodes().iter().copied().map(rewrite).collect();
    Tree::from_prefix(nodes).expect("a rewrite that keeps arities keeps the shape")
}

/// `tree` with every constant `c` replaced by `rewrite(c)`.
pub fn map_constants(tree: &Tree, mut rewrite: impl FnMut(f64) -> f64) -> Tree {
    map_nodes(tree, |node| match node {
        Node::Const(c) => Node::Const(rewrite(c)),
        other => other,
    })
}

/// `tree` with the GP's constants in place of its own: a tree the GP could
/// have built, on which the simplifier is held to rounding.
pub fn with_gp_constants(rng: &mut TestRng, tree: &Tree) -> Tree {
    map_constants(tree, |_| gp_constant(rng))
}

/// `tree` with each signal turned into R with probability `p`, so that it
/// holds subtrees of R alone.
pub fn mostly_reference(rng: &mut TestRng, tree: &Tree, p: f64) -> Tree {
    map_nodes(tree, |node| match node {
        Node::Input(_) if rng.random_bool(p) => Node::Input(Signal::R),
        other => other,
    })
}
