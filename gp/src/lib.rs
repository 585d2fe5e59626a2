//! Servo simulation, PID baseline, GP engine and experiments.
//!
//! The closed loop of SPEC §1–6 ([`sim`] over [`plant`], [`sensor`],
//! [`trajectory`] and [`fitness`]), the [`pid`] baseline, the GP [`engine`]
//! (which sees fitness only through its `Evaluator` trait), and the layer that
//! joins them: [`config`] presets, the [`evaluate`] bridge (with its [`cache`],
//! the lockstep [`lanes`] and the reference [`traces`]) and single [`run`]s.
//! The `servogp` binary is a thin command line over this library.

pub mod atomic_file;
pub mod cache;
pub mod checkpoint;
pub mod config;
pub mod engine;
pub mod evaluate;
pub mod experiment;
pub mod export;
pub mod fitness;
pub mod lanes;
pub mod mathfn;
pub mod params;
pub mod pid;
pub mod plant;
pub mod run;
pub mod sensor;
pub mod sim;
pub mod traces;
pub mod trajectory;
