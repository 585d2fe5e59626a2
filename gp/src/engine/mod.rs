//! The GP engine: ECJ's Koza process as the paper used it (docs/model.md §9).
//!
//! Owns the GP parameters, initialization, selection, breeding, the
//! per-generation statistics and the engine's serialized form; it must not
//! know the simulator, the controller back ends or Cranelift (fitness comes
//! only through the [`Evaluator`] trait), nor where runs are kept.
//!
//! An [`Engine`] owns the parameters, the one seeded RNG, the population and
//! the run's records. Each [`Engine::step`] initializes (generation 0) or
//! breeds one generation, hands the new and changed trees to an
//! [`Evaluator`] in one batch, and updates the statistics and the best of
//! run. All random draws happen sequentially here; the evaluator is the only
//! part that may run in parallel, and because fitness is a pure function of
//! the tree, a run is determined by its seed whatever the thread count.
//!
//! The engine is serializable, so that a checkpoint can be written mid-run
//! and resumed bit-identically.

mod breed;
pub mod build;
mod evaluator;
mod generations;
mod hall_of_fame;
mod individual;
mod islands;
mod params;
pub mod select;
mod snapshot;
mod stats;
pub mod tuning;

pub use evaluator::Evaluator;
pub use generations::{Engine, NoObserver, Observer, RunSummary};
pub use hall_of_fame::{FameEntry, HallOfFame};
pub use individual::{EngineRng, Individual};
pub use params::{GpParamError, GpParams, Parsimony};
pub use snapshot::SnapshotError;
pub use stats::GenerationStats;
pub use tuning::{
    DAMPING_SCAN, TuneSettings, Tuned, completion_of, constants_tuned, damping_candidates,
    tune_constants,
};
