//! One tree per function: the JIT's public single-controller form.
//!
//! A [`JitBatch`] compiles many trees into one module; each [`CompiledFn`]
//! borrows the batch and hands out [`JitController`]s that own their delay
//! state, with the interpreter's slot numbering.

use std::fmt;

use super::module::{Unit, compile_units};
use super::native;
use super::options::{JitError, JitOptions};
use crate::lang::controller::Controller;
use crate::lang::tree::{Signals, Tree};

/// Native code for a batch of trees, in one Cranelift JIT module.
///
/// Dropping the batch frees the code; the borrow checker ensures no
/// [`CompiledFn`] or [`JitController`] outlives it.
pub struct JitBatch {
    code: native::NativeCode,
}

impl fmt::Debug for JitBatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("JitBatch")
            .field("functions", &self.len())
            .finish()
    }
}

impl JitBatch {
    /// Compiles `trees` with the default [`JitOptions`].
    pub fn compile(trees: &[&Tree]) -> Result<JitBatch, JitError> {
        Self::compile_with(trees, &JitOptions::default())
    }

    /// Compiles `trees`; function `i` of the batch is `trees[i]`.
    pub fn compile_with(trees: &[&Tree], options: &JitOptions) -> Result<JitBatch, JitError> {
        let units: Vec<Unit<'_>> = trees.iter().map(|&t| Unit::Single(t)).collect();
        let code = compile_units(&units, &[], options, false, |_, _| {})?;
        Ok(JitBatch { code })
    }

    /// Number of compiled functions.
    pub fn len(&self) -> usize {
        self.code.len()
    }

    /// True for a batch of no trees.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The compiled form of tree `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`, like slice indexing; see [`JitBatch::get`].
    pub fn function(&self, i: usize) -> CompiledFn<'_> {
        self.get(i).unwrap_or_else(|| {
            panic!(
                "JIT function index {i} out of range for a batch of {}",
                self.len()
            )
        })
    }

    /// The compiled form of tree `i`, or `None` if out of range.
    pub fn get(&self, i: usize) -> Option<CompiledFn<'_>> {
        self.code.entry(i).map(|entry| CompiledFn { entry })
    }

    /// All compiled functions in batch order.
    pub fn functions(&self) -> impl ExactSizeIterator<Item = CompiledFn<'_>> + '_ {
        (0..self.len()).map(|i| self.function(i))
    }
}

/// Compiles one tree into a batch of its own.
pub fn compile_one(tree: &Tree) -> Result<JitBatch, JitError> {
    JitBatch::compile(&[tree])
}

/// A compiled controller function: a code pointer borrowed from its batch
/// and the number of delay slots it uses. Cheap to copy, `Send + Sync`.
#[derive(Clone, Copy)]
pub struct CompiledFn<'a> {
    entry: native::Entry<'a>,
}

impl fmt::Debug for CompiledFn<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CompiledFn")
            .field("delay_slots", &self.delay_slots())
            .finish()
    }
}

impl<'a> CompiledFn<'a> {
    /// Number of delay slots (`U` nodes) of the tree.
    pub fn delay_slots(&self) -> usize {
        self.entry.delay_slots()
    }

    /// A controller running this function with its own zeroed state.
    pub fn controller(&self) -> JitController<'a> {
        JitController {
            function: *self,
            state: vec![0.0; self.delay_slots()],
        }
    }

    /// Runs one control cycle with a caller-owned state buffer: returns the
    /// output and advances `state` (slot `j` = `j`-th `U` node in prefix order).
    ///
    /// # Panics
    /// If `state.len() != self.delay_slots()`.
    #[inline]
    pub fn eval(&self, inputs: &Signals, state: &mut [f64]) -> f64 {
        self.entry.call(&inputs.as_array(), state)
    }
}

/// A compiled controller with its own delay state; the JIT counterpart of
/// [`Interpreter`](crate::Interpreter).
#[derive(Clone)]
pub struct JitController<'a> {
    function: CompiledFn<'a>,
    state: Vec<f64>,
}

impl fmt::Debug for JitController<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("JitController")
            .field("state", &self.state)
            .finish()
    }
}

impl JitController<'_> {
    /// The delay state: slot `j` holds the last input of the `j`-th `U` node in prefix order.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// Number of delay slots.
    pub fn delay_slots(&self) -> usize {
        self.state.len()
    }
}

impl Controller for JitController<'_> {
    fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = 0.0);
    }

    #[inline]
    fn step(&mut self, inputs: &Signals) -> f64 {
        self.function.eval(inputs, &mut self.state)
    }
}
