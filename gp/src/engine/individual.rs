//! An individual of the population, and the one random number generator
//! every draw of the engine comes from.

use codegen::Tree;
use serde::{Deserialize, Serialize};

use crate::json_float::null_as_infinity;

/// The engine's random number generator.
pub type EngineRng = rand_xoshiro::Xoshiro256PlusPlus;

/// A tree with its fitness J.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    /// The controller expression.
    pub tree: Tree,
    /// Its J; +∞ for an invalid controller (written as `null` in JSON).
    #[serde(deserialize_with = "null_as_infinity")]
    pub fitness: f64,
}
