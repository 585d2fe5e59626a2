//! The algebraic simplifier: rewrites a tree into its [`Canonical`] form
//! (docs/model.md §11), `u = c₀ + Σ c[s,d]·z^-d s + N`.
//!
//! One bottom-up pass (`rules`) turns every subtree into a working
//! `form` (constant, linear terms over delayed signals, weighted nonlinear
//! atoms kept in a hash-consed `dag`); `build` turns forms back into
//! canonical expressions. Everything is iterative, so trees nested a million
//! levels deep are fine.
//!
//! Behaviour: on finite signals the simplified controller gives the
//! original's output sequence up to floating-point rounding, from k = 0 on.
//! Reassociation (`3·(R − P)` → `3R − 3P`) and division by a constant that is
//! not a power of two (`x/3` → coefficients divided by 3) round differently;
//! rules that assume finite intermediates (`x − x → 0`, `0·x → 0`,
//! `0/x → 0`) differ when an intermediate overflows to ±∞ or is NaN. The sign
//! of a zero result may differ (no operator of the language turns a ±0 into
//! a nonzero value, so only a zero output's sign bit can change).

mod build;
pub mod canonical;
mod dag;
mod form;
mod rules;

pub use canonical::{Canonical, LinearTerm};

use crate::lang::tree::Tree;
use canonical::canonical_of;
use rules::Simplifier;

/// Simplifies `tree` into its canonical form.
///
/// Deterministic and idempotent: `simplify(&simplify(t).to_tree())` equals
/// `simplify(t)` and prints the same.
pub fn simplify(tree: &Tree) -> Canonical {
    let mut s = Simplifier::new();
    let form = s.reduce(tree);
    canonical_of(&mut s, &form)
}

#[cfg(test)]
mod tests;
