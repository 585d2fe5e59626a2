//! The servo simulation (docs/model.md §1–7): what a controller does to the servo.
//!
//! Owns the physical and numerical parameters ([`params`]), the plant with
//! Stribeck friction and its one sub-step for one loop or many ([`plant`]),
//! the sensors ([`sensor`]), the reference trajectories ([`trajectory`]), the
//! fitness of one run ([`fitness`]), what every loop on a trajectory shares
//! ([`scenario`]), the one closed loop for one controller or many in
//! lockstep ([`closed_loop`]), the PID baseline ([`pid`]) and the
//! exponential every path shares ([`mathfn`]). It drives any
//! `codegen::Controller` and knows no GP: nothing here sees a population, an
//! engine, a fitness cache, a compiler or a run directory.

pub mod closed_loop;
pub mod fitness;
pub mod mathfn;
pub mod params;
pub mod pid;
pub mod plant;
pub mod scenario;
pub mod sensor;
pub mod trajectory;

pub use closed_loop::{
    ControlDifference, CsvNumber, TraceRow, largest_control_difference, simulate, simulate_traced,
    write_trace_csv,
};
pub use fitness::Outcome;
pub use scenario::{Scenario, SimError};
