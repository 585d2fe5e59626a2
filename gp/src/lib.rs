//! Servo simulation, PID baseline, GP engine and experiments.

pub mod engine;
