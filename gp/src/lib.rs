//! Servo simulation, PID baseline, GP engine and experiments.

pub mod fitness;
pub mod params;
pub mod pid;
pub mod plant;
pub mod sensor;
pub mod sim;
pub mod trajectory;
