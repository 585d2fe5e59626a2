//! The servo simulation (SPEC §1–7): what a controller does to the servo.
//!
//! Owns the physical and numerical parameters ([`params`]), the plant with
//! Stribeck friction ([`plant`]), the sensors ([`sensor`]), the reference
//! trajectories ([`trajectory`]), the fitness of one run ([`fitness`]), the
//! scenario and the closed loop ([`closed_loop`], also for many loops in
//! lockstep, [`lanes`]), the PID baseline ([`pid`]) and the exponential every
//! path shares ([`mathfn`]). It drives any `codegen::Controller` and knows
//! no GP: nothing here sees a population, an engine, a fitness cache, a
//! compiler or a run directory.

pub mod closed_loop;
pub mod fitness;
pub mod lanes;
pub mod mathfn;
pub mod params;
pub mod pid;
pub mod plant;
pub mod sensor;
pub mod trajectory;

pub use closed_loop::{
    Outcome, Scenario, SimError, TraceRow, simulate, simulate_traced, write_trace_csv,
};
