//! Fitness evaluation: the bridge from the GP engine to the simulator.
//!
//! Owns [`SimEvaluator`] (the engine's `Evaluator` for a servo scenario,
//! [`evaluator`]) with its two back ends, the interpreter and the JIT
//! ([`Backend`]), the fitness cache ([`cache`]) and the store of open-loop
//! columns ([`open_loop`]). It joins `codegen` (trees, simplifier, JIT) with
//! [`crate::sim`]; it must not know how the engine searches (selection,
//! breeding) nor how runs are kept on disk.

pub mod backend;
pub mod cache;
pub mod evaluator;
pub mod open_loop;

pub use backend::Backend;
pub use evaluator::{CacheStats, SimEvaluator, fitness_tree};
