//! Champion controllers emitted by `servogp generate` from `controllers.toml`, and the
//! PID reference. Generated code only: never edit by hand; change the manifest and run
//! `servogp generate` (`--check` tells whether these files are fresh).

#[rustfmt::skip]
pub mod na02_seed1;
#[rustfmt::skip]
pub mod na02a_seed1;
#[rustfmt::skip]
pub mod na02b_seed1;
#[rustfmt::skip]
pub mod pid_ts0_57;

/// What every emitted controller offers.
pub trait Step {
    /// Returns to the state before the first cycle.
    fn reset(&mut self);
    /// One control cycle: the clamped control.
    fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64;
}

impl Step for na02_seed1::Controller {
    fn reset(&mut self) {
        na02_seed1::Controller::reset(self)
    }
    fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64 {
        na02_seed1::Controller::step(self, r, p, v, a)
    }
}

impl Step for na02a_seed1::Controller {
    fn reset(&mut self) {
        na02a_seed1::Controller::reset(self)
    }
    fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64 {
        na02a_seed1::Controller::step(self, r, p, v, a)
    }
}

impl Step for na02b_seed1::Controller {
    fn reset(&mut self) {
        na02b_seed1::Controller::reset(self)
    }
    fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64 {
        na02b_seed1::Controller::step(self, r, p, v, a)
    }
}

impl Step for pid_ts0_57::Controller {
    fn reset(&mut self) {
        pid_ts0_57::Controller::reset(self)
    }
    fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64 {
        pid_ts0_57::Controller::step(self, r, p, v, a)
    }
}

/// Every controller in the crate, by module name, each in its initial state.
pub fn controllers() -> Vec<(&'static str, Box<dyn Step>)> {
    vec![
        ("na02_seed1", Box::new(na02_seed1::Controller::new())),
        ("na02a_seed1", Box::new(na02a_seed1::Controller::new())),
        ("na02b_seed1", Box::new(na02b_seed1::Controller::new())),
        ("pid_ts0_57", Box::new(pid_ts0_57::Controller::new())),
    ]
}
