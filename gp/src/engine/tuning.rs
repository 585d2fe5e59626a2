//! Constant tuning (docs/model.md §13.1): the numeric constants of trees
//! tuned by Nelder–Mead on the closed-loop J, many trees at once.
//!
//! PLACEHOLDER: the body is being written; the signature is the contract.

use codegen::Tree;

use super::generations::Evaluator;

/// How much one tuning may do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TuneSettings {
    /// Evaluations of the closed-loop J one tree's tuning may spend in all
    /// (the start included); at least 2.
    pub evaluations: usize,
    /// Constants tuned at most: the first ones in prefix order; at least 1.
    pub max_constants: usize,
}

/// The result of tuning one tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuned {
    /// The best tree found: the start tree with tuned constants if that
    /// beat the fitness to beat, else the start tree unchanged.
    pub tree: Tree,
    /// Its J under the evaluator (the fitness to beat if not improved).
    pub fitness: f64,
    /// Evaluations spent.
    pub evaluations: u64,
    /// Whether `fitness` is below the fitness to beat.
    pub improved: bool,
}

/// Tunes each start tree `(tree, fitness to beat)`; `on_round` is called
/// after each batch of evaluations with the evaluations spent so far in all.
pub fn tune_constants(
    evaluator: &dyn Evaluator,
    starts: &[(Tree, f64)],
    settings: &TuneSettings,
    on_round: &mut dyn FnMut(u64),
) -> Vec<Tuned> {
    let _ = (evaluator, settings, on_round);
    starts
        .iter()
        .map(|(tree, fitness)| Tuned {
            tree: tree.clone(),
            fitness: *fitness,
            evaluations: 0,
            improved: false,
        })
        .collect()
}
