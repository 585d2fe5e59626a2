//! The [`Evaluator`] trait, through which the engine (and constant tuning)
//! meets fitness, and how the engine stores a fitness ([`sanitize`]).

use codegen::Tree;

/// Computes the fitness J of trees (lower is better, 0 ideal, +∞ worst).
pub trait Evaluator: Sync {
    /// Fitness of each tree, in order. Must be a pure function of the tree,
    /// so results never depend on threads or batch composition. NaN and −∞
    /// are treated as +∞.
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64>;

    /// The complexity of each tree, the hall of fame's second objective
    /// (docs/model.md §13.6). Default: its nodes.
    fn complexity(&self, trees: &[&Tree]) -> Vec<usize> {
        trees.iter().map(|t| t.len()).collect()
    }

    /// The tree whose numeric constants constant tuning changes in place of
    /// `tree` (docs/model.md §13.1); its J under [`Evaluator::evaluate`] is
    /// what tuning lowers. Default: `tree` itself.
    fn tuning_form(&self, tree: &Tree) -> Tree {
        tree.clone()
    }
}

/// A fitness as the engine stores it: NaN and −∞ become +∞ (invalid).
pub(crate) fn sanitize(j: f64) -> f64 {
    if j.is_nan() || j == f64::NEG_INFINITY {
        f64::INFINITY
    } else {
        j
    }
}

/// `evaluator`'s fitness of `trees`, each [`sanitize`]d.
///
/// # Panics
///
/// If the evaluator breaks its contract by returning a different number of
/// fitnesses than trees.
pub(crate) fn evaluate_checked(evaluator: &dyn Evaluator, trees: &[&Tree]) -> Vec<f64> {
    let fitness = evaluator.evaluate(trees);
    assert_eq!(
        fitness.len(),
        trees.len(),
        "Evaluator::evaluate returned {} fitness values for {} trees",
        fitness.len(),
        trees.len()
    );
    fitness.into_iter().map(sanitize).collect()
}
