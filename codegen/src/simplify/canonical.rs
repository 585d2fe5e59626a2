//! The simplified form of a controller (SPEC §11):
//! `u = c₀ + Σ c[s,d]·z^-d s + N`, a linear part over delayed input signals
//! and a nonlinear remainder.
//!
//! This type is the contract between the simplifier, the emitter, the reader
//! and the diff: all of them speak in `Canonical`.

use crate::tree::{Signal, Tree};

/// One linear term `coef · z^-delay signal`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearTerm {
    /// The input signal.
    pub signal: Signal,
    /// How many cycles it is delayed (0 = the current sample).
    pub delay: u32,
    /// Its coefficient; never zero in a canonical form.
    pub coef: f64,
}

/// A controller in canonical form.
///
/// Invariants: `linear` is sorted by `(signal, delay)` with at most one term
/// per pair and no zero coefficient; `nonlinear` is itself simplified and is
/// `None` when the controller is affine. Delayed constants such as `(U 5)`
/// (0 at k = 0, 5 afterwards) are not linear terms: they stay in `nonlinear`.
#[derive(Clone, Debug, PartialEq)]
pub struct Canonical {
    /// The constant term `c₀`.
    pub constant: f64,
    /// The linear terms.
    pub linear: Vec<LinearTerm>,
    /// The nonlinear remainder `N`, if any.
    pub nonlinear: Option<Tree>,
}
