//! Servo simulation, PID baseline, GP engine and experiments.
//!
//! Seven rooms and the export: [`sim`], the closed loop of docs/model.md §1–7 and the
//! PID baseline, which knows no GP; [`engine`], the GP engine, which sees
//! fitness only through its `Evaluator` trait and knows neither the
//! simulator nor Cranelift; [`eval`], the bridge between them (back ends,
//! fitness cache, open-loop columns); [`runs`], configurations, runs,
//! checkpoints and experiments on disk; [`analysis`] and [`figures`], which
//! look at single controllers; [`report`], which puts an experiment's tables
//! and figures together; and [`export`], champions as Rust modules. Two
//! helpers serve several rooms: [`json_float`] (+∞ as JSON `null`) and
//! [`median`].
//! The `servogp` binary is a thin command line over this library.

pub mod analysis;
pub mod engine;
pub mod eval;
pub mod export;
pub mod figures;
pub mod json_float;
pub mod median;
pub mod report;
pub mod runs;
pub mod sim;
