//! A hash-consed DAG of simplified subtrees.
//!
//! The simplifier works bottom-up and keeps every nonlinear subtree it has
//! built as a node of this DAG instead of an owned [`Tree`]: building a parent
//! costs O(1) instead of copying its children (which would make a chain a
//! million levels deep quadratic), and structural equality, needed for the
//! dead-branch rule `(I x a a) → a` and for collecting like terms, is an `Id`
//! comparison. Each node also carries a structural hash and its expanded size,
//! which give a canonical order of operands that does not depend on the order
//! nodes were created in (so the simplifier stays idempotent).

use std::cmp::Ordering;
use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use crate::hash::{self, WordHasher};
use crate::lang::tree::{Node, NodeKey, Tree};

/// The index of a DAG node.
pub(crate) type Id = u32;

/// One interned node: the operator or leaf, its children and derived data.
#[derive(Clone, Copy, Debug)]
struct Entry {
    node: Node,
    kids: [Id; 3],
    /// Number of nodes of the expanded tree (saturating).
    size: u64,
    /// Structural hash: equal for structurally equal subtrees.
    hash: u64,
}

/// The identity of a node for hash-consing: its key and its children.
type InternKey = (NodeKey, [Id; 3]);

/// Hash-consed nodes; structurally equal subtrees share one [`Id`].
#[derive(Debug, Default)]
pub(crate) struct Dag {
    entries: Vec<Entry>,
    index: HashMap<InternKey, Id, BuildHasherDefault<WordHasher>>,
}

impl Dag {
    /// An empty DAG.
    pub(crate) fn new() -> Dag {
        Dag::default()
    }

    /// Interns `node` applied to `kids` (whose length must be its arity).
    pub(crate) fn node(&mut self, node: Node, kids: &[Id]) -> Id {
        debug_assert_eq!(node.arity(), kids.len());
        let mut padded = [0; 3];
        padded[..kids.len()].copy_from_slice(kids);
        let node_key = node.key();
        let key = (node_key, padded);
        if let Some(&id) = self.index.get(&key) {
            return id;
        }
        let mut hash = hash::of_node(node_key);
        let mut size = 1u64;
        for &k in kids {
            let e = &self.entries[k as usize];
            hash = hash::with_child(hash, e.hash);
            size = size.saturating_add(e.size);
        }
        let id = Id::try_from(self.entries.len()).expect("fewer than 2^32 simplified nodes");
        self.entries.push(Entry {
            node,
            kids: padded,
            size,
            hash,
        });
        self.index.insert(key, id);
        id
    }

    /// Interns a leaf.
    pub(crate) fn leaf(&mut self, node: Node) -> Id {
        self.node(node, &[])
    }

    /// `n` unit delays around `id`.
    pub(crate) fn delayed(&mut self, mut id: Id, n: u64) -> Id {
        for _ in 0..n {
            id = self.node(Node::Delay, &[id]);
        }
        id
    }

    /// The node at `id`.
    pub(crate) fn get(&self, id: Id) -> Node {
        self.entries[id as usize].node
    }

    /// The children of the node at `id`.
    pub(crate) fn kids(&self, id: Id) -> &[Id] {
        let e = &self.entries[id as usize];
        &e.kids[..e.node.arity()]
    }

    /// The canonical order of subtrees: smaller first, then by root
    /// operator (leaves: signals in R C P V A order), then by structural
    /// hash. The final tie-break on `Id` only separates distinct subtrees
    /// whose sizes, roots and 64-bit hashes all collide.
    pub(crate) fn order(&self, a: Id, b: Id) -> Ordering {
        let key = |id: Id| {
            let e = &self.entries[id as usize];
            (e.size, e.node.key(), e.hash, id)
        };
        key(a).cmp(&key(b))
    }

    /// Expands the subtree at `root` into a prefix-order tree (iteratively).
    pub(crate) fn to_tree(&self, root: Id) -> Tree {
        let mut nodes = Vec::with_capacity(self.entries[root as usize].size.min(1 << 20) as usize);
        let mut todo = vec![root];
        while let Some(id) = todo.pop() {
            nodes.push(self.get(id));
            todo.extend(self.kids(id).iter().rev());
        }
        Tree::from_prefix(nodes).expect("a DAG expands to one complete prefix expression")
    }
}
