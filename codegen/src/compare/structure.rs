//! The structural difference of two trees: the subtrees they share, in
//! place or moved, and the places where they differ.
//!
//! A line diff of two printed trees says nothing useful once the trees are
//! unrelated; what a reader wants is which pieces the two have in common
//! and what stands where they part. The algorithm is the top-down phase of
//! GumTree (Falleri et al., ASE 2014) on the structural hashes of
//! [`crate::hash`], followed by one walk of both trees from the roots:
//!
//! 1. *Common subtrees.* Every subtree of at least [`MIN_MOVED_NODES`]
//!    nodes is hashed; subtrees of A are taken largest first (then in prefix
//!    order), each paired with an identical, still unpaired subtree of B:
//!    the one at the same position if there is one, else the first in
//!    prefix order. All subtrees of one size are offered the same position
//!    before any is offered another, and pairing a subtree pairs everything
//!    inside it, so each node is in at most one pair. Identity is checked
//!    node by node, never taken from a hash alone.
//! 2. *Positions.* A position is the path of operand numbers from the root.
//!    Both trees are walked together from the roots, a pair of nodes at the
//!    same position at a time. The walk stops at a pair that is identical
//!    (a common subtree *in place*, however small) and at a pair where either
//!    side belongs to a common pair elsewhere (*moved*). It goes on into the
//!    operands of two nodes with the same operator, which are the same node
//!    (*kept*), or of two operators of the same arity with at least one
//!    operand identical in place (the operator is *changed*, its operands are
//!    compared on their own). Any other pair is a *changed place*: the
//!    subtree of A there was replaced by the subtree of B, and the two sides
//!    are shown in full (a pair of which both sides are moved is only moves).
//!
//! Every node of each tree then falls in exactly one class: *in place*
//! (kept, or in an identical pair at the same position), *moved* (in a
//! common pair at different positions) or *changed* (all the rest). The
//! report lists the changed places and the moved subtrees largest first,
//! up to a limit, each side a [`compact`](crate::compare::pretty::compact_at) line in which listed
//! moved subtrees appear as their marks (`#1`), so a change that wraps or
//! unwraps a moved subtree reads as such. The work is linear in the trees
//! but for the sort of step 1; all walks are iterative.

use std::cmp::Reverse;
use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use crate::compare::pretty::{compact_at, format_path, node_label};
use crate::hash::{self, PreHashed};
use crate::lang::tree::{Node, Tree, same_nodes};
use crate::lang::walk;

/// Common subtrees smaller than this are not paired across positions: a
/// leaf or a two-node subtree such as `(U P)` recurs by chance in unrelated
/// trees. Identical subtrees of any size still count in place.
pub const MIN_MOVED_NODES: usize = 3;

/// No node: the root's parent, a node with no partner.
const NONE: usize = usize::MAX;

/// The width of each side's s-expression in the lists.
pub const SIDE_WIDTH: usize = 64;

/// One side of a changed place.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Side {
    /// The subtree as one [`SIDE_WIDTH`] line, listed moved subtrees as
    /// their marks; for a changed operator, its symbol alone.
    pub text: String,
    /// Its number of nodes (1 for a changed operator).
    pub nodes: usize,
}

/// A position where A and B differ.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Change {
    /// Where, as operand numbers from the root ([`format_path`]).
    pub at: String,
    /// True when only the operator differs and its operands are compared on
    /// their own (they hold further changes or identical subtrees).
    pub operator_only: bool,
    /// What A has there.
    pub a: Side,
    /// What B has there.
    pub b: Side,
    /// Changed nodes of A and of B in it (those not in a common subtree).
    pub changed: (usize, usize),
}

/// A subtree common to A and B at different positions.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Move {
    /// Its mark in the changed places' sides: `#mark`.
    pub mark: usize,
    /// The subtree as one [`SIDE_WIDTH`] line.
    pub text: String,
    /// Its number of nodes.
    pub nodes: usize,
    /// Its position in A.
    pub from: String,
    /// Its position in B.
    pub to: String,
}

/// How two trees differ in structure; node counts cover the whole trees,
/// the lists only their largest entries.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct StructureDiff {
    /// Nodes of A and of B.
    pub nodes: (usize, usize),
    /// Nodes in place, the same number on each side.
    pub in_place: usize,
    /// Nodes in moved subtrees, the same number on each side.
    pub moved: usize,
    /// Changed nodes of A and of B.
    pub changed: (usize, usize),
    /// How many changed places there are.
    pub change_count: usize,
    /// How many moved subtrees there are.
    pub move_count: usize,
    /// The largest changed places (most changed nodes first), at most the limit.
    pub changes: Vec<Change>,
    /// The largest moved subtrees, at most the limit.
    pub moves: Vec<Move>,
}

impl StructureDiff {
    /// True when the trees are identical.
    pub fn identical(&self) -> bool {
        self.in_place == self.nodes.0 && self.nodes.0 == self.nodes.1
    }
}

/// Per-node facts about one tree, by prefix index.
struct Indexed<'t> {
    nodes: &'t [Node],
    /// Structural hash of the subtree.
    hash: Vec<u64>,
    /// One past the subtree's last node.
    end: Vec<usize>,
    /// The parent's index, [`NONE`] for the root.
    parent: Vec<usize>,
}

impl<'t> Indexed<'t> {
    fn new(tree: &'t Tree) -> Indexed<'t> {
        let nodes = tree.nodes();
        let mut hash = vec![0; nodes.len()];
        let mut end = vec![0; nodes.len()];
        let mut parent = vec![NONE; nodes.len()];
        walk::fold(nodes, |i, node, mut children| {
            let mut h = hash::of_node(node.key());
            let mut e = i + 1;
            for _ in 0..node.arity() {
                let child: usize = children.child();
                h = hash::with_child(h, hash[child]);
                e = end[child];
                parent[child] = i;
            }
            hash[i] = h;
            end[i] = e;
            i
        });
        Indexed {
            nodes,
            hash,
            end,
            parent,
        }
    }

    fn len(&self) -> usize {
        self.nodes.len()
    }

    fn size(&self, i: usize) -> usize {
        self.end[i] - i
    }

    /// The operands of node `i`, first to last.
    fn children(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let mut next = i + 1;
        (0..self.nodes[i].arity()).map(move |_| {
            let child = next;
            next = self.end[child];
            child
        })
    }

    /// Operand numbers from the root to node `i`.
    fn path(&self, mut i: usize) -> Vec<u32> {
        let mut path = Vec::new();
        while self.parent[i] != NONE {
            let p = self.parent[i];
            let number = self
                .children(p)
                .position(|c| c == i)
                .expect("a child of its parent");
            path.push(number as u32 + 1);
            i = p;
        }
        path.reverse();
        path
    }

    /// Whether subtree `i` here and subtree `j` of `other` are identical.
    fn same(&self, i: usize, other: &Indexed<'_>, j: usize) -> bool {
        self.hash[i] == other.hash[j]
            && same_nodes(&self.nodes[i..self.end[i]], &other.nodes[j..other.end[j]])
    }

    fn line(&self, i: usize, marks: &HashMap<usize, usize>) -> String {
        compact_at(self.nodes, &self.end, i, SIDE_WIDTH, |k| {
            marks.get(&k).copied()
        })
    }
}

/// The class of a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    InPlace,
    Moved,
    Changed,
}

/// The pairing of the two trees: common subtrees, then the walk from the roots.
struct Matching<'t> {
    a: Indexed<'t>,
    b: Indexed<'t>,
    /// For each node of A, the node of B at the same position, if any.
    aligned: Vec<usize>,
    /// The partner of the root of each common pair, on each side.
    partner_a: Vec<usize>,
    partner_b: Vec<usize>,
    /// Whether a node is in a common pair.
    paired_a: Vec<bool>,
    paired_b: Vec<bool>,
    class_a: Vec<Class>,
    class_b: Vec<Class>,
    /// Changed places: (node of A, node of B, operator only).
    places: Vec<(usize, usize, bool)>,
}

impl<'t> Matching<'t> {
    fn new(a: &'t Tree, b: &'t Tree) -> Matching<'t> {
        let (a, b) = (Indexed::new(a), Indexed::new(b));
        let aligned = align(&a, &b);
        let (na, nb) = (a.len(), b.len());
        let mut m = Matching {
            a,
            b,
            aligned,
            partner_a: vec![NONE; na],
            partner_b: vec![NONE; nb],
            paired_a: vec![false; na],
            paired_b: vec![false; nb],
            class_a: vec![Class::Changed; na],
            class_b: vec![Class::Changed; nb],
            places: Vec::new(),
        };
        m.pair_common_subtrees();
        m.walk_positions();
        m
    }

    /// Step 1: common subtrees, largest first.
    fn pair_common_subtrees(&mut self) {
        // Subtrees of B by hash, in prefix order, with a cursor past those
        // already paired at the front.
        let mut by_hash: HashMap<u64, (Vec<usize>, usize), BuildHasherDefault<PreHashed>> =
            HashMap::default();
        for j in (0..self.b.len()).filter(|&j| self.b.size(j) >= MIN_MOVED_NODES) {
            by_hash.entry(self.b.hash[j]).or_default().0.push(j);
        }
        // (size, node) of A, largest first, then in prefix order.
        let mut order: Vec<(usize, usize)> = (0..self.a.len())
            .map(|i| (self.a.size(i), i))
            .filter(|&(size, _)| size >= MIN_MOVED_NODES)
            .collect();
        order.sort_by_key(|&(size, i)| (Reverse(size), i));
        for group in order.chunk_by(|x, y| x.0 == y.0) {
            for &(_, i) in group {
                let j = self.aligned[i];
                if !self.paired_a[i] && j != NONE && !self.paired_b[j] && self.a.same(i, &self.b, j)
                {
                    self.pair(i, j);
                }
            }
            for &(_, i) in group {
                if self.paired_a[i] {
                    continue;
                }
                let Some((candidates, cursor)) = by_hash.get_mut(&self.a.hash[i]) else {
                    continue;
                };
                while *cursor < candidates.len() && self.paired_b[candidates[*cursor]] {
                    *cursor += 1;
                }
                let found = candidates[*cursor..]
                    .iter()
                    .copied()
                    .find(|&j| !self.paired_b[j] && self.a.same(i, &self.b, j));
                if let Some(j) = found {
                    self.pair(i, j);
                }
            }
        }
    }

    /// Pairs subtree `i` of A with the identical subtree `j` of B.
    fn pair(&mut self, i: usize, j: usize) {
        self.partner_a[i] = j;
        self.partner_b[j] = i;
        let class = if self.aligned[i] == j {
            Class::InPlace
        } else {
            Class::Moved
        };
        for k in i..self.a.end[i] {
            self.paired_a[k] = true;
            self.class_a[k] = class;
        }
        for k in j..self.b.end[j] {
            self.paired_b[k] = true;
            self.class_b[k] = class;
        }
    }

    /// Whether operand `i` of A and operand `j` of B, at the same position,
    /// are identical there.
    fn in_place(&self, i: usize, j: usize) -> bool {
        self.partner_a[i] == j
            || (!self.paired_a[i] && !self.paired_b[j] && self.a.same(i, &self.b, j))
    }

    /// Step 2: both trees from the roots, a pair at the same position at a time.
    fn walk_positions(&mut self) {
        let mut stack = vec![(0usize, 0usize)];
        while let Some((i, j)) = stack.pop() {
            if self.partner_a[i] == j {
                continue; // identical in place, classed when paired
            }
            let (moved_a, moved_b) = (self.paired_a[i], self.paired_b[j]);
            if moved_a && moved_b {
                continue;
            }
            if !moved_a && !moved_b && self.a.same(i, &self.b, j) {
                self.class_a[i..self.a.end[i]].fill(Class::InPlace);
                self.class_b[j..self.b.end[j]].fill(Class::InPlace);
                continue;
            }
            let (x, y) = (self.a.nodes[i], self.b.nodes[j]);
            let kept = x.same(&y);
            let descend = !moved_a
                && !moved_b
                && x.arity() == y.arity()
                && x.arity() > 0
                && (kept
                    || self
                        .a
                        .children(i)
                        .zip(self.b.children(j))
                        .any(|(ci, cj)| self.in_place(ci, cj)));
            if descend {
                if kept {
                    self.class_a[i] = Class::InPlace;
                    self.class_b[j] = Class::InPlace;
                } else {
                    self.places.push((i, j, true));
                }
                let pairs: Vec<_> = self.a.children(i).zip(self.b.children(j)).collect();
                stack.extend(pairs.into_iter().rev());
            } else {
                self.places.push((i, j, false));
            }
        }
    }
}

/// For each node of A, the node of B at the same position (or [`NONE`]).
fn align(a: &Indexed<'_>, b: &Indexed<'_>) -> Vec<usize> {
    let mut aligned = vec![NONE; a.len()];
    let mut stack = vec![(0usize, 0usize)];
    while let Some((i, j)) = stack.pop() {
        aligned[i] = j;
        stack.extend(a.children(i).zip(b.children(j)));
    }
    aligned
}

/// How many of `classes` are `class`.
fn count(classes: &[Class], class: Class) -> usize {
    classes.iter().filter(|&&c| c == class).count()
}

/// The structural difference of `a` and `b`, listing at most `limit`
/// changed places and `limit` moved subtrees.
pub fn structure_diff(a: &Tree, b: &Tree, limit: usize) -> StructureDiff {
    let m = Matching::new(a, b);

    let mut moves: Vec<(usize, usize)> = (0..m.a.len())
        .filter(|&i| m.partner_a[i] != NONE && m.aligned[i] != m.partner_a[i])
        .map(|i| (i, m.partner_a[i]))
        .collect();
    moves.sort_by_key(|&(i, _)| (Reverse(m.a.size(i)), i));
    let move_count = moves.len();
    moves.truncate(limit);
    let (mut marks_a, mut marks_b) = (HashMap::new(), HashMap::new());
    for (k, &(i, j)) in moves.iter().enumerate() {
        marks_a.insert(i, k + 1);
        marks_b.insert(j, k + 1);
    }

    let changed_in = |i: usize, j: usize, operator_only: bool| {
        if operator_only {
            (1, 1)
        } else {
            (
                count(&m.class_a[i..m.a.end[i]], Class::Changed),
                count(&m.class_b[j..m.b.end[j]], Class::Changed),
            )
        }
    };
    let mut places: Vec<_> = m
        .places
        .iter()
        .map(|&(i, j, op)| (i, j, op, changed_in(i, j, op)))
        .collect();
    places.sort_by_key(|&(i, _, _, (ca, cb))| (Reverse(ca + cb), i));
    let change_count = places.len();
    places.truncate(limit);

    let side = |tree: &Indexed<'_>, i: usize, op: bool, marks: &HashMap<usize, usize>| {
        if op {
            Side {
                text: node_label(&tree.nodes[i]),
                nodes: 1,
            }
        } else {
            Side {
                text: tree.line(i, marks),
                nodes: tree.size(i),
            }
        }
    };
    let changes = places
        .into_iter()
        .map(|(i, j, op, changed)| Change {
            at: format_path(&m.a.path(i)),
            operator_only: op,
            a: side(&m.a, i, op, &marks_a),
            b: side(&m.b, j, op, &marks_b),
            changed,
        })
        .collect();
    let no_marks = HashMap::new();
    let moves = moves
        .into_iter()
        .enumerate()
        .map(|(k, (i, j))| Move {
            mark: k + 1,
            text: m.a.line(i, &no_marks),
            nodes: m.a.size(i),
            from: format_path(&m.a.path(i)),
            to: format_path(&m.b.path(j)),
        })
        .collect();

    StructureDiff {
        nodes: (m.a.len(), m.b.len()),
        in_place: count(&m.class_a, Class::InPlace),
        moved: count(&m.class_a, Class::Moved),
        changed: (
            count(&m.class_a, Class::Changed),
            count(&m.class_b, Class::Changed),
        ),
        change_count,
        move_count,
        changes,
        moves,
    }
}
