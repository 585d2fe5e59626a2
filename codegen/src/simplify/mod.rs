//! The algebraic simplifier: rewrites a tree into its [`Canonical`] form.

pub mod canonical;

pub use canonical::{Canonical, LinearTerm};
