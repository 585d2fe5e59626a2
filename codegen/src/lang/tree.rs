//! Controller expression trees as flat prefix-order arenas.
//!
//! A tree is a `Vec<Node>` in prefix order: a node is followed by its
//! children's subtrees, left to right. A subtree is therefore a contiguous
//! range, so crossover is a splice and evaluation is one linear pass from the
//! end. Every walk here is iterative: trees nested a million levels deep
//! never overflow the stack.

use std::fmt;
use std::ops::{Index, Range};

/// One of the controller inputs (docs/model.md §8, Table 1).
///
/// Adding an input means a variant here (and in [`Signal::ALL`] and
/// [`Signals`]) and one match arm per back end; arrays of per-signal values
/// are `[T; Signal::COUNT]`, indexed by [`Signal::index`].
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum Signal {
    /// Reference position `R_k`.
    R,
    /// Previous applied (clamped) control `C_k = u*_{k-1}`.
    C,
    /// Position reading `P_k`.
    P,
    /// Velocity reading `V_k`.
    V,
    /// Acceleration reading `A_k`.
    A,
}

impl Signal {
    /// The number of signals.
    pub const COUNT: usize = 5;

    /// All signals in their canonical order: `Signal::ALL[s.index()] == s`.
    pub const ALL: [Signal; Signal::COUNT] =
        [Signal::R, Signal::C, Signal::P, Signal::V, Signal::A];

    /// The one-letter name used in s-expressions.
    pub fn name(self) -> &'static str {
        match self {
            Signal::R => "R",
            Signal::C => "C",
            Signal::P => "P",
            Signal::V => "V",
            Signal::A => "A",
        }
    }

    /// Parses a one-letter signal name.
    pub fn from_name(s: &str) -> Option<Signal> {
        Signal::ALL.into_iter().find(|sig| sig.name() == s)
    }

    /// Index into [`Signals::as_array`] and every `[T; Signal::COUNT]`.
    #[inline]
    pub const fn index(self) -> usize {
        self as usize
    }
}

// `Signal::ALL` lists every signal once, at its index.
const _: () = {
    let mut i = 0;
    while i < Signal::COUNT {
        assert!(Signal::ALL[i].index() == i);
        i += 1;
    }
};

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The values of the inputs in one control cycle (`signals[Signal::P]` is
/// the position reading).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Signals {
    pub r: f64,
    pub c: f64,
    pub p: f64,
    pub v: f64,
    pub a: f64,
}

impl Signals {
    /// The value of one signal.
    #[inline]
    pub fn get(&self, s: Signal) -> f64 {
        self[s]
    }

    /// The signals in [`Signal::ALL`] order.
    #[inline]
    pub fn as_array(&self) -> [f64; Signal::COUNT] {
        [self.r, self.c, self.p, self.v, self.a]
    }
}

impl Index<Signal> for Signals {
    type Output = f64;

    #[inline]
    fn index(&self, s: Signal) -> &f64 {
        match s {
            Signal::R => &self.r,
            Signal::C => &self.c,
            Signal::P => &self.p,
            Signal::V => &self.v,
            Signal::A => &self.a,
        }
    }
}

/// A node of the controller language (docs/model.md §8, Table 1).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Node {
    /// `(+ a b)`.
    Add,
    /// `(- a b)`.
    Sub,
    /// `(* a b)`.
    Mul,
    /// `(/ a b)`: protected division, 0 when `b == 0`.
    Div,
    /// `(I a b c)`: `b` if `a > 0`, else `c` (NaN `a` gives `c`).
    If,
    /// `(S a)`: `sin(a)`.
    Sin,
    /// `(U a)`: unit delay, the child's value of the previous cycle, 0 at k = 0.
    Delay,
    /// A numeric constant (the GP creates integers 1..=100).
    Const(f64),
    /// One of the inputs.
    Input(Signal),
}

impl Node {
    /// Number of children.
    #[inline]
    pub fn arity(&self) -> usize {
        match self {
            Node::Add | Node::Sub | Node::Mul | Node::Div => 2,
            Node::If => 3,
            Node::Sin | Node::Delay => 1,
            Node::Const(_) | Node::Input(_) => 0,
        }
    }

    /// True for leaves (constants and inputs).
    #[inline]
    pub fn is_terminal(&self) -> bool {
        self.arity() == 0
    }

    /// The operator symbol of a function node, `None` for leaves.
    pub fn symbol(&self) -> Option<&'static str> {
        Some(match self {
            Node::Add => "+",
            Node::Sub => "-",
            Node::Mul => "*",
            Node::Div => "/",
            Node::If => "I",
            Node::Sin => "S",
            Node::Delay => "U",
            Node::Const(_) | Node::Input(_) => return None,
        })
    }

    /// The function node named by `symbol`, if any.
    pub fn from_symbol(symbol: &str) -> Option<Node> {
        Some(match symbol {
            "+" => Node::Add,
            "-" => Node::Sub,
            "*" => Node::Mul,
            "/" => Node::Div,
            "I" => Node::If,
            "S" => Node::Sin,
            "U" => Node::Delay,
            _ => return None,
        })
    }

    /// The seven function nodes, in Table 1 order.
    pub const FUNCTIONS: [Node; 7] = [
        Node::Add,
        Node::Sub,
        Node::Mul,
        Node::Div,
        Node::If,
        Node::Sin,
        Node::Delay,
    ];

    /// The node's [`NodeKey`].
    #[inline]
    pub fn key(self) -> NodeKey {
        match self {
            Node::Add => NodeKey::function(0),
            Node::Sub => NodeKey::function(1),
            Node::Mul => NodeKey::function(2),
            Node::Div => NodeKey::function(3),
            Node::If => NodeKey::function(4),
            Node::Sin => NodeKey::function(5),
            Node::Delay => NodeKey::function(6),
            // Bits, so that 0 and -0 (and NaN payloads) stay distinct.
            Node::Const(c) => NodeKey {
                tag: NodeKey::CONST,
                payload: c.to_bits(),
            },
            Node::Input(s) => NodeKey {
                tag: NodeKey::INPUT,
                payload: s.index() as u64,
            },
        }
    }

    /// Bitwise equality, so that `Const(NaN) == Const(NaN)` and `0 != -0`.
    #[inline]
    pub fn same(&self, other: &Node) -> bool {
        self.key() == other.key()
    }
}

/// A node as a tag and a payload: the one encoding of a node that every
/// structural hash and exact comparison of nodes is built on.
///
/// Tags 0–6 are the function nodes in Table 1 order ([`Node::FUNCTIONS`])
/// with payload 0; [`NodeKey::CONST`] is a constant, its payload the bit
/// pattern (so 0 and −0, and NaN payloads, stay distinct);
/// [`NodeKey::INPUT`] an input, its payload the [`Signal::index`]. Two nodes
/// have equal keys exactly when [`Node::same`] holds, and the derived order
/// (tag, then payload) is the order the simplifier sorts operands by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeKey {
    /// Which kind of node.
    pub tag: u8,
    /// A constant's bits, an input's signal index, 0 otherwise.
    pub payload: u64,
}

impl NodeKey {
    /// The tag of a constant.
    pub const CONST: u8 = 7;
    /// The tag of an input.
    pub const INPUT: u8 = 8;

    const fn function(tag: u8) -> NodeKey {
        NodeKey { tag, payload: 0 }
    }

    /// Appends the key as words to a tree's word sequence: one word per
    /// node (an input's signal index above the tag byte), then a constant's
    /// bit pattern. With fixed arities in prefix order the sequence is
    /// injective, so comparing two trees' words compares the trees.
    pub fn push_words(self, words: &mut Vec<u64>) {
        let tag = u64::from(self.tag);
        match self.tag {
            NodeKey::CONST => words.extend([tag, self.payload]),
            NodeKey::INPUT => words.push(tag | (self.payload << 8)),
            _ => words.push(tag),
        }
    }
}

/// A controller expression tree in prefix order.
///
/// Invariant: `nodes` is a single complete prefix expression (checked by
/// [`Tree::from_prefix`]; the parser and the GP operators maintain it).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Vec<Node>", into = "Vec<Node>")]
pub struct Tree {
    nodes: Vec<Node>,
}

impl PartialEq for Tree {
    fn eq(&self, other: &Self) -> bool {
        same_nodes(&self.nodes, &other.nodes)
    }
}

/// Whether two node sequences are node for node the same, constants
/// bitwise ([`Node::same`]); `Tree`'s equality.
pub fn same_nodes(a: &[Node], b: &[Node]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.same(y))
}

impl Eq for Tree {}

impl std::hash::Hash for Tree {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        for n in &self.nodes {
            n.key().hash(state);
        }
    }
}

/// Why a node sequence is not a single complete prefix expression.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TreeError {
    /// The sequence is empty.
    #[error("empty tree")]
    Empty,
    /// The expression ends before the node at `index` has all its children.
    #[error("incomplete tree: node {index} is missing children")]
    Incomplete { index: usize },
    /// A complete expression ends at `index`, but more nodes follow.
    #[error("trailing nodes after the complete tree ending at node {index}")]
    Trailing { index: usize },
}

impl TryFrom<Vec<Node>> for Tree {
    type Error = TreeError;
    fn try_from(nodes: Vec<Node>) -> Result<Self, TreeError> {
        Tree::from_prefix(nodes)
    }
}

impl From<Tree> for Vec<Node> {
    fn from(t: Tree) -> Vec<Node> {
        t.nodes
    }
}

impl Tree {
    /// Checks that `nodes` is one complete prefix expression.
    pub fn from_prefix(nodes: Vec<Node>) -> Result<Tree, TreeError> {
        if nodes.is_empty() {
            return Err(TreeError::Empty);
        }
        // `need` counts the subtrees still to be read.
        let mut need = 1usize;
        for (i, n) in nodes.iter().enumerate() {
            if need == 0 {
                return Err(TreeError::Trailing { index: i - 1 });
            }
            need = need - 1 + n.arity();
        }
        if need != 0 {
            // Find the last node whose children are not all present.
            return Err(TreeError::Incomplete {
                index: last_open_node(&nodes),
            });
        }
        Ok(Tree { nodes })
    }

    /// A one-node tree.
    pub fn leaf(node: Node) -> Tree {
        assert!(node.is_terminal(), "Tree::leaf needs a terminal");
        Tree { nodes: vec![node] }
    }

    /// A tree `op(children...)`; panics if the arity does not match.
    pub fn apply(op: Node, children: &[&Tree]) -> Tree {
        assert_eq!(op.arity(), children.len(), "arity mismatch for {op:?}");
        let mut nodes = Vec::with_capacity(1 + children.iter().map(|c| c.len()).sum::<usize>());
        nodes.push(op);
        for c in children {
            nodes.extend_from_slice(&c.nodes);
        }
        Tree { nodes }
    }

    /// The nodes in prefix order.
    #[inline]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Number of nodes.
    #[inline]
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a tree has at least one node.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The root node.
    pub fn root(&self) -> Node {
        self.nodes[0]
    }

    /// The range of the subtree rooted at `index`.
    pub fn subtree(&self, index: usize) -> Range<usize> {
        subtree_end(&self.nodes, index)
    }

    /// The subtree rooted at `index`, as a tree of its own.
    pub fn subtree_tree(&self, index: usize) -> Tree {
        Tree {
            nodes: self.nodes[self.subtree(index)].to_vec(),
        }
    }

    /// The start indices of the children of the node at `index`.
    pub fn children(&self, index: usize) -> Vec<usize> {
        let arity = self.nodes[index].arity();
        let mut out = Vec::with_capacity(arity);
        let mut at = index + 1;
        for _ in 0..arity {
            out.push(at);
            at = self.subtree(at).end;
        }
        out
    }

    /// A copy with the subtree at `index` replaced by `replacement`.
    pub fn replace_subtree(&self, index: usize, replacement: &[Node]) -> Tree {
        let range = self.subtree(index);
        let mut nodes = Vec::with_capacity(self.nodes.len() - range.len() + replacement.len());
        nodes.extend_from_slice(&self.nodes[..range.start]);
        nodes.extend_from_slice(replacement);
        nodes.extend_from_slice(&self.nodes[range.end..]);
        Tree { nodes }
    }

    /// Depth in levels: a lone terminal has depth 1 (docs/model.md §9).
    pub fn depth(&self) -> usize {
        depth_of(&self.nodes)
    }

    /// Depth of the node at `index` below the root (the root is at depth 1).
    pub fn depth_at(&self, index: usize) -> usize {
        node_depths(&self.nodes)[index]
    }

    /// Number of unit-delay nodes, i.e. delay state slots.
    pub fn delay_count(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| matches!(n, Node::Delay))
            .count()
    }

    /// Indices of leaves.
    pub fn terminal_indices(&self) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| self.nodes[i].is_terminal())
            .collect()
    }

    /// The signals the tree reads.
    pub fn signals_used(&self) -> Vec<Signal> {
        let mut used: Vec<Signal> = self
            .nodes
            .iter()
            .filter_map(|n| {
                if let Node::Input(s) = n {
                    Some(*s)
                } else {
                    None
                }
            })
            .collect();
        used.sort();
        used.dedup();
        used
    }
}

/// The end of the subtree starting at `start` in a prefix sequence.
fn subtree_end(nodes: &[Node], start: usize) -> Range<usize> {
    let mut need = 1usize;
    let mut i = start;
    while need > 0 {
        need = need - 1 + nodes[i].arity();
        i += 1;
    }
    start..i
}

/// The index of the deepest-last node still waiting for children when the
/// prefix sequence runs out.
fn last_open_node(nodes: &[Node]) -> usize {
    // Stack of (node index, children still missing).
    let mut open: Vec<(usize, usize)> = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        if let Some(top) = open.last_mut() {
            top.1 -= 1;
        }
        while matches!(open.last(), Some((_, 0))) {
            open.pop();
        }
        if n.arity() > 0 {
            open.push((i, n.arity()));
        }
    }
    open.last().map(|(i, _)| *i).unwrap_or(0)
}

/// Depth of every node (root = 1), computed with an explicit stack.
fn node_depths(nodes: &[Node]) -> Vec<usize> {
    let mut depths = Vec::with_capacity(nodes.len());
    // Stack of (depth of the open node, children still missing).
    let mut open: Vec<(usize, usize)> = Vec::new();
    for n in nodes {
        let d = open.last().map(|(d, _)| d + 1).unwrap_or(1);
        depths.push(d);
        if let Some(top) = open.last_mut() {
            top.1 -= 1;
        }
        while matches!(open.last(), Some((_, 0))) {
            open.pop();
        }
        if n.arity() > 0 {
            open.push((d, n.arity()));
        }
    }
    depths
}

/// Depth in levels of a complete prefix expression.
fn depth_of(nodes: &[Node]) -> usize {
    node_depths(nodes).into_iter().max().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(nodes: Vec<Node>) -> Tree {
        Tree::from_prefix(nodes).unwrap()
    }

    #[test]
    fn depth_counts_levels() {
        assert_eq!(t(vec![Node::Input(Signal::R)]).depth(), 1);
        let tree = t(vec![
            Node::Add,
            Node::Input(Signal::R),
            Node::Sin,
            Node::Input(Signal::P),
        ]);
        assert_eq!(tree.depth(), 3);
        assert_eq!(tree.depth_at(3), 3);
        assert_eq!(tree.subtree(2), 2..4);
        assert_eq!(tree.children(0), vec![1, 2]);
    }

    #[test]
    fn malformed_prefix_is_rejected() {
        assert_eq!(Tree::from_prefix(vec![]), Err(TreeError::Empty));
        assert_eq!(
            Tree::from_prefix(vec![Node::Add, Node::Input(Signal::R)]),
            Err(TreeError::Incomplete { index: 0 })
        );
        assert_eq!(
            Tree::from_prefix(vec![Node::Input(Signal::R), Node::Input(Signal::P)]),
            Err(TreeError::Trailing { index: 0 })
        );
    }

    #[test]
    fn replace_subtree_splices() {
        let tree = t(vec![
            Node::Add,
            Node::Input(Signal::R),
            Node::Input(Signal::P),
        ]);
        let new = tree.replace_subtree(2, &[Node::Sin, Node::Const(2.0)]);
        assert_eq!(
            new.nodes(),
            &[
                Node::Add,
                Node::Input(Signal::R),
                Node::Sin,
                Node::Const(2.0)
            ]
        );
    }

    #[test]
    fn deep_trees_do_not_overflow() {
        let mut nodes = vec![Node::Sin; 1_000_000];
        nodes.push(Node::Input(Signal::V));
        let tree = t(nodes);
        assert_eq!(tree.depth(), 1_000_001);
    }
}
