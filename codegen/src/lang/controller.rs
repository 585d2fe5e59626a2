//! The one interface every controller implementation offers to the closed loop.

use crate::lang::tree::Signals;

/// A discrete-time controller run once per control cycle.
///
/// Implemented by the reference interpreter, the JIT, the PID baseline and
/// the PID+GP switch of `servogp track --switch-pid`; the simulator is
/// generic over it.
pub trait Controller {
    /// Returns to the state before cycle k = 0 (delays and memories zeroed).
    fn reset(&mut self);
    /// Computes the raw (unclamped) control of one cycle from its inputs.
    fn step(&mut self, inputs: &Signals) -> f64;
}

impl<T: Controller + ?Sized> Controller for &mut T {
    fn reset(&mut self) {
        (**self).reset()
    }
    fn step(&mut self, inputs: &Signals) -> f64 {
        (**self).step(inputs)
    }
}

impl<T: Controller + ?Sized> Controller for Box<T> {
    fn reset(&mut self) {
        (**self).reset()
    }
    fn step(&mut self, inputs: &Signals) -> f64 {
        (**self).step(inputs)
    }
}
