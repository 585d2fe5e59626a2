//! The hall of fame: the Pareto front of (J, complexity) over a whole run
//! (docs/model.md §13.6), kept incrementally.
//!
//! A member is dominated when another has J ≤ its J and complexity ≤ its
//! complexity; the front holds no dominated member, so sorted by complexity
//! its J strictly decreases. Among equals the earlier arrival stays, so a
//! front is a pure function of the order in which candidates arrive, which
//! the engine fixes (generation by generation, in population order).
//! Complexity is what the evaluator says (the simplified tree's nodes for
//! the servo evaluator); invalid individuals (J = +∞) never enter.

use codegen::Tree;
use serde::{Deserialize, Serialize};

/// One member of the front.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FameEntry {
    /// The evolved tree.
    pub tree: Tree,
    /// Its J.
    pub fitness: f64,
    /// Its complexity (nodes of its simplified form).
    pub complexity: usize,
    /// The generation it was found in.
    pub generation: usize,
}

/// The Pareto front, sorted by complexity ascending (J strictly descending).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HallOfFame {
    members: Vec<FameEntry>,
}

impl HallOfFame {
    /// An empty front.
    pub fn new() -> HallOfFame {
        HallOfFame::default()
    }

    /// A front from members as stored; `None` unless they form a valid
    /// front (sorted by complexity, J strictly decreasing, all finite).
    pub fn from_members(members: Vec<FameEntry>) -> Option<HallOfFame> {
        let finite = members.iter().all(|m| m.fitness.is_finite());
        let ordered = members
            .windows(2)
            .all(|w| w[0].complexity < w[1].complexity && w[0].fitness > w[1].fitness);
        (finite && ordered).then_some(HallOfFame { members })
    }

    /// The members, simplest first.
    pub fn members(&self) -> &[FameEntry] {
        &self.members
    }

    /// Whether a candidate with this J and complexity would enter the front.
    fn admits(&self, fitness: f64, complexity: usize) -> bool {
        fitness.is_finite()
            && !self
                .members
                .iter()
                .any(|m| m.complexity <= complexity && m.fitness <= fitness)
    }

    /// Offers a candidate; it enters unless dominated (or invalid), and the
    /// members it dominates leave. Returns whether it entered.
    pub fn offer(
        &mut self,
        tree: &Tree,
        fitness: f64,
        complexity: usize,
        generation: usize,
    ) -> bool {
        if !self.admits(fitness, complexity) {
            return false;
        }
        self.members
            .retain(|m| !(complexity <= m.complexity && fitness <= m.fitness));
        let at = self.members.partition_point(|m| m.complexity < complexity);
        self.members.insert(
            at,
            FameEntry {
                tree: tree.clone(),
                fitness,
                complexity,
                generation,
            },
        );
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaf(c: f64) -> Tree {
        Tree::leaf(codegen::Node::Const(c))
    }

    #[test]
    fn the_front_keeps_only_non_dominated_members_in_order() {
        let mut front = HallOfFame::new();
        assert!(front.offer(&leaf(1.0), 5.0, 3, 0));
        assert!(!front.offer(&leaf(2.0), 6.0, 4, 0), "dominated");
        assert!(
            !front.offer(&leaf(3.0), 5.0, 3, 1),
            "equal: the earlier stays"
        );
        assert!(!front.offer(&leaf(4.0), f64::INFINITY, 1, 1), "invalid");
        assert!(front.offer(&leaf(5.0), 1.0, 9, 1));
        assert!(front.offer(&leaf(6.0), 7.0, 1, 2));
        assert!(front.offer(&leaf(7.0), 2.0, 5, 2));
        let got: Vec<(usize, f64)> = front
            .members()
            .iter()
            .map(|m| (m.complexity, m.fitness))
            .collect();
        assert_eq!(got, vec![(1, 7.0), (3, 5.0), (5, 2.0), (9, 1.0)]);
        // One that dominates two members replaces both.
        assert!(front.offer(&leaf(8.0), 1.5, 3, 3));
        let got: Vec<(usize, f64)> = front
            .members()
            .iter()
            .map(|m| (m.complexity, m.fitness))
            .collect();
        assert_eq!(got, vec![(1, 7.0), (3, 1.5), (9, 1.0)]);
        assert_eq!(
            HallOfFame::from_members(front.members().to_vec()),
            Some(front.clone())
        );
        let mut broken = front.members().to_vec();
        broken.swap(0, 1);
        assert_eq!(HallOfFame::from_members(broken), None);
    }
}
