//! The algebraic simplifier: rewrites a tree into its [`Canonical`] form
//! (SPEC §11), `u = c₀ + Σ c[s,d]·z^-d s + N`.
//!
//! One bottom-up pass ([`rules`]) turns every subtree into a working
//! [`form`] (constant, linear terms over delayed signals, weighted nonlinear
//! atoms kept in a hash-consed [`dag`]); [`build`] turns forms back into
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
use form::{Form, Term};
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

/// Splits a working form into the public canonical form.
fn canonical_of(s: &mut Simplifier, form: &Form) -> Canonical {
    if let Some(c) = form.as_constant() {
        // A pure constant keeps its exact bits (it is a fold).
        return Canonical {
            constant: c,
            linear: Vec::new(),
            nonlinear: None,
        };
    }
    let mut linear: Vec<LinearTerm> = form
        .terms()
        .filter_map(|t| match t {
            Term::Linear {
                signal,
                delay,
                coef,
            } => Some(LinearTerm {
                signal,
                delay: u32::try_from(delay).unwrap_or(u32::MAX),
                coef,
            }),
            Term::Atom { .. } => None,
        })
        .collect();
    linear.sort_by_key(|t| (t.signal, t.delay));
    let atoms = form.atoms_only();
    let nonlinear = (atoms.term_count() > 0).then(|| {
        let id = s.expr(&atoms);
        s.dag.to_tree(id)
    });
    Canonical {
        // ±0 next to other terms is dropped: x + (−0) is x exactly.
        constant: if form.constant == 0.0 {
            0.0
        } else {
            form.constant
        },
        linear,
        nonlinear,
    }
}

/// The working form of a canonical form (for `to_tree`).
fn form_of(s: &mut Simplifier, canon: &Canonical) -> Form {
    let mut form = Form::constant(canon.constant);
    for t in &canon.linear {
        form.add_linear(t.signal, u64::from(t.delay), t.coef);
    }
    match &canon.nonlinear {
        Some(n) => {
            let nonlinear = s.reduce(n);
            form.add(nonlinear)
        }
        None => form,
    }
}

#[cfg(test)]
mod tests;
