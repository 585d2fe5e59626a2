//! What of a tree a figure draws: repeated subtrees drawn once and
//! referenced, and everything below the depth limit folded into one box.
//!
//! A 500-node tree of a late generation is unreadable node by node, and a
//! tree a million levels deep cannot be drawn at all, so the figure draws a
//! *folded* tree: each identical subtree of at least `share_min` nodes that
//! still occurs more than once (outside the others) becomes a definition
//! `S1`, `S2`, … drawn once and referenced by a box where it occurs; a
//! subtree that starts at the depth limit becomes a box saying how many
//! nodes it hides. Every step is a linear pass over the prefix array (plus
//! one sort of the distinct subtrees by size), so no depth overflows the
//! stack and the work before layout never depends on the depth limit.

use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use codegen::hash::WordHasher;
use codegen::lang::tree::NodeKey;
use codegen::lang::walk;
use codegen::{Node, Tree};

/// One box of a drawn tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shown {
    /// A node of the controller; its children's boxes follow in prefix order.
    Node(Node),
    /// A reference to the definition `S{number}`, a subtree of `nodes` nodes.
    Shared { number: usize, nodes: usize },
    /// A subtree below the depth limit: how many nodes and levels it hides.
    Folded { nodes: usize, levels: usize },
}

impl Shown {
    /// How many boxes follow this one as its children.
    pub fn arity(&self) -> usize {
        match self {
            Shown::Node(node) => node.arity(),
            Shown::Shared { .. } | Shown::Folded { .. } => 0,
        }
    }

    /// How many nodes of the controller this box stands for itself (not
    /// counting its children's boxes).
    pub fn covers(&self) -> usize {
        match self {
            Shown::Node(_) => 1,
            Shown::Shared { nodes, .. } | Shown::Folded { nodes, .. } => *nodes,
        }
    }
}

/// A shared subtree, drawn once as `S{number}`.
#[derive(Clone, Debug)]
pub struct Definition {
    pub number: usize,
    /// Its boxes in prefix order (the root is the subtree's own root).
    pub boxes: Vec<Shown>,
    /// Its size in nodes of the controller.
    pub nodes: usize,
    /// How many times it occurs in the tree, counting copies inside folded
    /// boxes and inside other definitions' copies.
    pub occurrences: usize,
}

/// A tree as a figure draws it.
#[derive(Clone, Debug)]
pub struct Folded {
    /// The tree's boxes in prefix order.
    pub main: Vec<Shown>,
    /// The shared subtrees, `S1` first, in the order they are first referenced.
    pub definitions: Vec<Definition>,
}

/// What a folded tree hides and shares, for reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FoldCounts {
    /// Boxes drawn, definitions included.
    pub boxes: usize,
    /// Shared definitions.
    pub shared: usize,
    /// Reference boxes pointing at them.
    pub references: usize,
    /// Folded boxes.
    pub folded: usize,
    /// Nodes hidden in folded boxes.
    pub folded_nodes: usize,
}

impl Folded {
    /// Every drawn tree: the main one first, then the definitions.
    pub fn trees(&self) -> impl Iterator<Item = &[Shown]> {
        std::iter::once(self.main.as_slice()).chain(self.definitions.iter().map(|d| &d.boxes[..]))
    }

    /// The counts of boxes, references and folds.
    pub fn counts(&self) -> FoldCounts {
        let mut counts = FoldCounts {
            shared: self.definitions.len(),
            ..FoldCounts::default()
        };
        for shown in self.trees().flatten() {
            counts.boxes += 1;
            match shown {
                Shown::Shared { .. } => counts.references += 1,
                Shown::Folded { nodes, .. } => {
                    counts.folded += 1;
                    counts.folded_nodes += nodes;
                }
                Shown::Node(_) => {}
            }
        }
        counts
    }
}

/// No child, in a class's child list.
const NO_CLASS: u32 = u32::MAX;

/// The distinct subtrees of a tree (hash-consed: identical subtrees are one
/// class) and, per node, its class and where its subtree ends.
struct Classes {
    /// The class of each node.
    of_node: Vec<u32>,
    /// One past the last node of each node's subtree.
    end: Vec<usize>,
    /// Per class: its children's classes, its size and its levels.
    kids: Vec<[u32; 3]>,
    size: Vec<usize>,
    levels: Vec<usize>,
}

impl Classes {
    fn new(tree: &Tree) -> Classes {
        let n = tree.len();
        let mut classes = Classes {
            of_node: vec![0; n],
            end: vec![0; n],
            kids: Vec::new(),
            size: Vec::new(),
            levels: Vec::new(),
        };
        let mut index: HashMap<(NodeKey, [u32; 3]), u32, BuildHasherDefault<WordHasher>> =
            HashMap::default();
        walk::fold(tree.nodes(), |i, node, mut operands| {
            let mut kids = [NO_CLASS; 3];
            let (mut size, mut levels, mut end) = (1, 0, i + 1);
            for kid in kids.iter_mut().take(node.arity()) {
                let child: usize = operands.child();
                *kid = classes.of_node[child];
                size += classes.size[*kid as usize];
                levels = levels.max(classes.levels[*kid as usize]);
                end = classes.end[child];
            }
            let next = classes.kids.len() as u32;
            let class = *index.entry((node.key(), kids)).or_insert(next);
            if class == next {
                classes.kids.push(kids);
                classes.size.push(size);
                classes.levels.push(levels + 1);
            }
            classes.of_node[i] = class;
            classes.end[i] = end;
            i
        });
        classes
    }

    /// Which classes to draw once: those of at least `share_min` nodes that
    /// occur at least twice where a figure shows them. A copy inside a
    /// shared subtree is seen once, in its definition, however often that
    /// subtree occurs; classes are visited largest first, so every class
    /// containing another is settled before it.
    fn shared(&self, root: u32, share_min: usize) -> Vec<bool> {
        let mut order: Vec<u32> = (0..self.size.len() as u32).collect();
        order.sort_unstable_by_key(|&c| std::cmp::Reverse(self.size[c as usize]));
        let mut seen = vec![0usize; self.size.len()];
        seen[root as usize] = 1;
        let mut shared = vec![false; self.size.len()];
        for c in order {
            let c = c as usize;
            shared[c] = seen[c] >= 2 && self.size[c] >= share_min;
            let passed_on = if shared[c] { 1 } else { seen[c] };
            for &kid in self.kids[c].iter().take_while(|&&k| k != NO_CLASS) {
                seen[kid as usize] += passed_on;
            }
        }
        shared
    }

    /// How many nodes' subtrees are of class `class`.
    fn occurrences(&self) -> Vec<usize> {
        let mut count = vec![0; self.size.len()];
        for &c in &self.of_node {
            count[c as usize] += 1;
        }
        count
    }
}

/// `tree` as a figure draws it: shared subtrees of at least `share_min`
/// nodes referenced, and subtrees starting at depth `max_depth` (the root
/// is at depth 1) folded, in the main tree and in every definition alike.
pub fn fold(tree: &Tree, max_depth: usize, share_min: usize) -> Folded {
    let classes = Classes::new(tree);
    let shared = classes.shared(classes.of_node[0], share_min);
    let occurrences = classes.occurrences();
    // The definition number of each shared class, once referenced, and the
    // node whose subtree is drawn as its definition.
    let mut numbers: HashMap<u32, usize> = HashMap::new();
    let mut pending: Vec<usize> = Vec::new();
    let mut draw = |root: usize, pending: &mut Vec<usize>| {
        let mut boxes = Vec::new();
        let mut stack = vec![(root, 1usize)];
        while let Some((i, depth)) = stack.pop() {
            let class = classes.of_node[i];
            let nodes = classes.size[class as usize];
            if i != root && shared[class as usize] {
                let next = numbers.len() + 1;
                let number = *numbers.entry(class).or_insert_with(|| {
                    pending.push(i);
                    next
                });
                boxes.push(Shown::Shared { number, nodes });
            } else if depth >= max_depth && nodes > 1 {
                let levels = classes.levels[class as usize];
                boxes.push(Shown::Folded { nodes, levels });
            } else {
                let node = tree.nodes()[i];
                boxes.push(Shown::Node(node));
                // Children pushed last first, so the first is drawn first.
                let mut children = Vec::with_capacity(node.arity());
                let mut at = i + 1;
                for _ in 0..node.arity() {
                    children.push(at);
                    at = classes.end[at];
                }
                stack.extend(children.into_iter().rev().map(|c| (c, depth + 1)));
            }
        }
        boxes
    };
    let main = draw(0, &mut pending);
    let mut definitions = Vec::new();
    // Definitions may reference later ones; `pending` grows while drawing.
    let mut next = 0;
    while next < pending.len() {
        let root = pending[next];
        let boxes = draw(root, &mut pending);
        let class = classes.of_node[root] as usize;
        definitions.push(Definition {
            number: next + 1,
            boxes,
            nodes: classes.size[class],
            occurrences: occurrences[class],
        });
        next += 1;
    }
    Folded { main, definitions }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folded(src: &str, max_depth: usize, share_min: usize) -> Folded {
        fold(&codegen::parse(src).unwrap(), max_depth, share_min)
    }

    fn covered(boxes: &[Shown]) -> usize {
        boxes.iter().map(Shown::covers).sum()
    }

    #[test]
    fn a_small_tree_is_drawn_node_for_node() {
        let f = folded("(- (* 600 (- R P)) (* 40 V))", 12, 5);
        assert!(f.definitions.is_empty());
        assert_eq!(f.main.len(), 9);
        assert!(f.main.iter().all(|s| matches!(s, Shown::Node(_))));
    }

    #[test]
    fn a_repeated_subtree_is_drawn_once_and_referenced() {
        let x = "(* (- R P) (+ V 3))";
        let f = folded(&format!("(+ {x} (S {x}))"), 12, 5);
        assert_eq!(f.definitions.len(), 1);
        let d = &f.definitions[0];
        assert_eq!((d.number, d.nodes, d.occurrences), (1, 7, 2));
        let refs = f.main.iter().filter(|s| {
            matches!(
                s,
                Shown::Shared {
                    number: 1,
                    nodes: 7
                }
            )
        });
        assert_eq!(refs.count(), 2);
        // The definition itself is drawn in full, not as a reference to itself.
        assert_eq!(d.boxes.len(), 7);
        assert_eq!(covered(&f.main), 16);
        // Below the threshold nothing is shared.
        assert!(
            folded(&format!("(+ {x} (S {x}))"), 12, 8)
                .definitions
                .is_empty()
        );
    }

    #[test]
    fn a_copy_inside_a_shared_subtree_is_not_counted_twice() {
        // Y occurs twice, but both copies are inside the two copies of X:
        // drawn once, in X's definition, so Y is not shared.
        let y = "(* (- R P) (+ V 3))";
        let x = format!("(/ {y} (S A))");
        let f = folded(&format!("(+ {x} (- 1 {x}))"), 12, 5);
        assert_eq!(f.definitions.len(), 1);
        assert_eq!(f.definitions[0].nodes, 10);
        // With a third Y outside X, Y is shared, and X's definition refers to it.
        let f = folded(&format!("(+ (+ {x} {y}) (- 1 {x}))"), 12, 5);
        assert_eq!(f.definitions.len(), 2);
        assert!(f.definitions[0].boxes.contains(&Shown::Shared {
            number: 2,
            nodes: 7
        }));
        for d in &f.definitions {
            assert_eq!(covered(&d.boxes), d.nodes);
        }
        assert_eq!(covered(&f.main), 1 + 1 + 10 + 7 + 1 + 1 + 10);
    }

    #[test]
    fn subtrees_at_the_depth_limit_fold_and_the_counts_add_up() {
        let tree = codegen::parse("(+ (S (S (S (S R)))) (* (U (+ P 1)) V))").unwrap();
        let f = fold(&tree, 3, 5);
        assert_eq!(covered(&f.main), tree.len());
        let folds: Vec<_> = f
            .main
            .iter()
            .filter(|s| matches!(s, Shown::Folded { .. }))
            .collect();
        assert_eq!(
            folds,
            [
                &Shown::Folded {
                    nodes: 4,
                    levels: 4
                },
                &Shown::Folded {
                    nodes: 4,
                    levels: 3
                }
            ]
        );
        let counts = f.counts();
        assert_eq!((counts.folded, counts.folded_nodes), (2, 8));
        assert_eq!(counts.boxes, tree.len() - 8 + 2);
        // A leaf at the limit is drawn as itself.
        assert!(
            f.main
                .contains(&Shown::Node(Node::Input(codegen::Signal::V)))
        );
    }

    #[test]
    fn a_million_levels_fold_without_recursion() {
        let mut nodes = vec![Node::Delay; 1_000_000];
        nodes.push(Node::Input(codegen::Signal::R));
        let tree = Tree::from_prefix(nodes).unwrap();
        let f = fold(&tree, 12, 5);
        assert_eq!(f.main.len(), 12);
        assert_eq!(
            f.main[11],
            Shown::Folded {
                nodes: 1_000_001 - 11,
                levels: 1_000_001 - 11
            }
        );
    }
}
