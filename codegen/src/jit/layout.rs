//! What the lowering needs to know about a forest before it emits anything.
//!
//! Cranelift-free analysis in one [`walk::fold`] over the prefix array: where
//! each subtree ends, how many registers it needs (Sethi–Ullman), its delay
//! slot, its structural hash, whether it holds a `U` or an emitted `S`, and
//! which open-loop subtree (if any) it is read from instead of computed.
//! [`Layout::emission_order`] turns these facts into the order the lowering
//! emits children in, and [`SubtreeSet`] finds a subtree identical to one
//! recorded earlier (by hash, then node for node).

use std::collections::HashMap;
use std::hash::BuildHasherDefault;
use std::ops::Range;

use crate::hash::{self, PreHashed};
use crate::lang::tree::{Node, Tree, same_nodes};
use crate::lang::walk;

/// Bytes per f64 slot in the input and state buffers.
pub(super) const SLOT_BYTES: usize = std::mem::size_of::<f64>();

/// The largest number of delay slots (or open-loop-row entries) whose byte
/// offsets fit Cranelift's 32-bit load/store offsets.
pub(super) const MAX_DELAY_SLOTS: usize = i32::MAX as usize / SLOT_BYTES;

/// Maps keyed by [`Layout::hash`] values, which are already well mixed
/// structural hashes, so the key itself is the bucket hash.
type ByHash<V> = HashMap<u64, V, BuildHasherDefault<PreHashed>>;

/// The trees of one function side by side in one prefix array.
pub(super) struct Forest {
    /// The trees' nodes, one tree after the other.
    pub(super) nodes: Vec<Node>,
    /// Where each tree starts in [`Forest::nodes`].
    pub(super) roots: Vec<usize>,
}

impl Forest {
    pub(super) fn new(trees: &[&Tree]) -> Forest {
        let mut nodes: Vec<Node> = Vec::with_capacity(trees.iter().map(|t| t.len()).sum());
        let mut roots = Vec::with_capacity(trees.len());
        for tree in trees {
            roots.push(nodes.len());
            nodes.extend_from_slice(tree.nodes());
        }
        Forest { nodes, roots }
    }
}

/// Per-node facts the emitter needs, computed in one walk.
pub(super) struct Layout {
    /// One past the last node of each node's subtree.
    pub(super) end: Vec<u32>,
    /// Sethi–Ullman register need of each subtree.
    pub(super) need: Vec<u32>,
    /// Delay slot of each `U` node (prefix order of the `U` nodes); unused elsewhere.
    pub(super) slot: Vec<u32>,
    /// Structural hash of each subtree (equal subtrees, equal hashes).
    pub(super) hash: Vec<u64>,
    /// Whether each subtree holds a `U` node.
    pub(super) has_delay: Vec<bool>,
    /// Whether each subtree holds an `S` node (a call) that is emitted.
    pub(super) has_sin: Vec<bool>,
    /// The open-loop-row entry each node's subtree is read from, if any
    /// ([`COMPUTED`] otherwise).
    pub(super) open_loop: Vec<u32>,
}

/// [`Layout::open_loop`] of a node computed in the function itself.
pub(super) const COMPUTED: u32 = u32::MAX;

/// The open-loop subtrees a pair function reads from its open-loop row
/// instead of computing them: entry j is `trees[j]`, found by structural hash.
pub(super) struct OpenLoopSubtrees<'a> {
    trees: &'a [&'a Tree],
    by_hash: ByHash<Vec<u32>>,
}

impl<'a> OpenLoopSubtrees<'a> {
    /// None: everything is computed.
    pub(super) fn none() -> OpenLoopSubtrees<'static> {
        OpenLoopSubtrees {
            trees: &[],
            by_hash: ByHash::default(),
        }
    }

    pub(super) fn new(trees: &'a [&'a Tree]) -> OpenLoopSubtrees<'a> {
        let mut by_hash: ByHash<Vec<u32>> = ByHash::default();
        for (j, tree) in trees.iter().enumerate() {
            let hash = Layout::new(tree.nodes(), &OpenLoopSubtrees::none()).hash[0];
            by_hash.entry(hash).or_default().push(j as u32);
        }
        OpenLoopSubtrees { trees, by_hash }
    }

    /// Number of open-loop subtrees (the length of the row the function may read).
    pub(super) fn len(&self) -> usize {
        self.trees.len()
    }

    /// The entry identical to the subtree `nodes[range]` (structural hash `hash`), if any.
    fn find(&self, nodes: &[Node], range: Range<usize>, hash: u64) -> Option<u32> {
        let subtree = &nodes[range];
        self.by_hash
            .get(&hash)?
            .iter()
            .copied()
            .find(|&j| same_nodes(self.trees[j as usize].nodes(), subtree))
    }
}

impl Layout {
    /// The layout of `nodes`; a subtree found in `open_loop` counts as a leaf
    /// that needs no register and calls nothing.
    pub(super) fn new(nodes: &[Node], open_loop: &OpenLoopSubtrees<'_>) -> Layout {
        let n = nodes.len();
        let mut end = vec![0u32; n];
        let mut need = vec![0u32; n];
        let mut slot = vec![0u32; n];
        let mut delays = 0u32;
        for (i, node) in nodes.iter().enumerate() {
            if matches!(node, Node::Delay) {
                slot[i] = delays;
                delays += 1;
            }
        }
        // A walk in the interpreter's order hands each node the indices of
        // its finished children, first child first.
        let mut hashes = vec![0u64; n];
        let mut has_delay = vec![false; n];
        let mut has_sin = vec![false; n];
        let mut read_from_row = vec![COMPUTED; n];
        walk::fold(nodes, |i, node, mut children| {
            let arity = node.arity();
            let mut child_needs = [0u32; 3];
            let mut last_child = i as u32;
            let mut h = hash::of_node(node.key());
            let mut delay = matches!(node, Node::Delay);
            let mut sin = matches!(node, Node::Sin);
            for need_slot in child_needs.iter_mut().take(arity) {
                let child: u32 = children.child();
                *need_slot = need[child as usize];
                last_child = child;
                h = hash::with_child(h, hashes[child as usize]);
                delay |= has_delay[child as usize];
                sin |= has_sin[child as usize];
            }
            hashes[i] = h;
            has_delay[i] = delay;
            end[i] = if arity == 0 {
                i as u32 + 1
            } else {
                end[last_child as usize]
            };
            if arity > 0 {
                read_from_row[i] = open_loop
                    .find(nodes, i..end[i] as usize, h)
                    .unwrap_or(COMPUTED);
            }
            has_sin[i] = sin && read_from_row[i] == COMPUTED;
            need[i] = match node {
                // Constants, inputs and open-loop values occupy no register of their own.
                _ if read_from_row[i] != COMPUTED => 0,
                Node::Const(_) | Node::Input(_) => 0,
                _ => {
                    let needs = &mut child_needs[..arity];
                    needs.sort_unstable_by(|a, b| b.cmp(a));
                    let children = needs
                        .iter()
                        .enumerate()
                        .map(|(k, &d)| d + k as u32)
                        .max()
                        .unwrap_or(0);
                    children.max(1)
                }
            };
            i as u32
        });
        Layout {
            end,
            need,
            slot,
            hash: hashes,
            has_delay,
            has_sin,
            open_loop: read_from_row,
        }
    }

    /// Whether the subtrees at `a` and `b` are node for node the same (constants bitwise).
    pub(super) fn same_subtree(&self, nodes: &[Node], a: usize, b: usize) -> bool {
        same_nodes(
            &nodes[a..self.end[a] as usize],
            &nodes[b..self.end[b] as usize],
        )
    }

    /// The children of `node`, left to right (unused entries are 0).
    pub(super) fn children(&self, node: usize, arity: usize) -> [usize; 3] {
        let mut children = [0usize; 3];
        let mut at = node + 1;
        for child in children.iter_mut().take(arity) {
            *child = at;
            at = self.end[at] as usize;
        }
        children
    }

    /// The children of `node` in the order they are emitted: those holding a
    /// sine first (every value live across a call is spilled, as the ABI
    /// saves no float register, so calls go before their siblings' values
    /// exist), then higher need first, left to right among equals.
    pub(super) fn emission_order(&self, node: usize, arity: usize) -> [u32; 3] {
        let mut order = self.children(node, arity).map(|c| c as u32);
        let key = |c: u32| (self.has_sin[c as usize], self.need[c as usize]);
        order[..arity].sort_by_key(|&c| std::cmp::Reverse(key(c)));
        order
    }
}

/// Subtrees of a forest recorded by structural hash, so that a later
/// identical one (node for node, constants bitwise) is found.
#[derive(Default)]
pub(super) struct SubtreeSet(ByHash<Vec<u32>>);

impl SubtreeSet {
    /// A recorded subtree identical to the one at `node`, if any (the first recorded).
    pub(super) fn find(&self, layout: &Layout, nodes: &[Node], node: usize) -> Option<usize> {
        self.0.get(&layout.hash[node]).and_then(|candidates| {
            candidates
                .iter()
                .map(|&m| m as usize)
                .find(|&m| layout.same_subtree(nodes, m, node))
        })
    }

    /// Records the subtree at `node`.
    pub(super) fn insert(&mut self, layout: &Layout, node: usize) {
        self.0
            .entry(layout.hash[node])
            .or_default()
            .push(node as u32);
    }
}

/// For every `S` node of the forest, a bit per tree (bit t for the tree
/// rooted at `roots[t]`) that holds an identical sine; 0 for other nodes.
pub(super) fn sine_lanes(nodes: &[Node], layout: &Layout, roots: &[usize]) -> Vec<u8> {
    // First occurrences of each distinct sine, and the trees holding it.
    let mut first_seen = SubtreeSet::default();
    let mut class = vec![0usize; nodes.len()];
    let mut holders = vec![0u8; nodes.len()];
    let mut sines = Vec::new();
    for (t, &root) in roots.iter().enumerate() {
        let subtree = root..layout.end[root] as usize;
        for i in subtree.filter(|&i| matches!(nodes[i], Node::Sin)) {
            let first = first_seen.find(layout, nodes, i).unwrap_or_else(|| {
                first_seen.insert(layout, i);
                i
            });
            class[i] = first;
            holders[first] |= 1 << t;
            sines.push(i);
        }
    }
    let mut lanes = vec![0u8; nodes.len()];
    for i in sines {
        lanes[i] = holders[class[i]];
    }
    lanes
}
