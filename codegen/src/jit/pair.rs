//! Two trees per function: the fitness evaluator's form.
//!
//! A pair function steps two closed loops at once with `f64x2` arithmetic,
//! computing the subtrees the two trees share once, and may read open-loop
//! subtrees from a per-cycle row instead of computing them.

use std::fmt;

use super::layout::MAX_DELAY_SLOTS;
use super::module::{Unit, compile_units};
use super::native;
use super::options::{JitError, JitOptions};
use crate::lang::tree::{Signal, Signals, Tree};

/// Native code for pairs of trees: each pair is one function that runs both
/// controllers at once, on two closed loops, with `f64x2` arithmetic.
///
/// This is the fitness evaluator's form: subtrees the two trees share are
/// computed once for both loops (GP trees of one generation share much of
/// their code), and every other operation costs what its scalar form costs.
/// Each loop's output is bit-identical to the [`Interpreter`](crate::Interpreter)
/// running its tree alone (the tests check this). The delay state is
/// internal: two values per `U` node of the pair, with a `U` subtree that
/// occurs twice using only the first one's slot.
///
/// Compiled with [`PairBatch::compile_reading_open_loop`], the functions do
/// not compute the given open-loop subtrees (see [`crate::open_loop`]) but
/// read their values for the cycle from an *open-loop row* passed to each step.
pub struct PairBatch {
    code: native::NativeCode,
    open_loop_len: usize,
}

impl fmt::Debug for PairBatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PairBatch")
            .field("pairs", &self.len())
            .finish()
    }
}

impl PairBatch {
    /// Compiles each pair of trees into one function, all in one module.
    /// The limits of [`JitOptions`] apply to a pair as a whole: an error's
    /// `index` is the pair's, and its node and delay counts are the pair's sums.
    pub fn compile(pairs: &[[&Tree; 2]]) -> Result<PairBatch, JitError> {
        PairBatch::compile_reading_open_loop(pairs, &[])
    }

    /// Like [`PairBatch::compile`], with every subtree identical to
    /// `open_loop[j]` read from entry j of the step's open-loop row instead
    /// of computed. `open_loop[j]` must read no signal but R (as
    /// [`crate::open_loop::open_loop_subtrees`] finds them), and the row of
    /// cycle k must hold
    /// [`crate::open_loop::open_loop_column`]`(open_loop[j], …)[k]` at j for
    /// the outputs to be the interpreter's.
    pub fn compile_reading_open_loop(
        pairs: &[[&Tree; 2]],
        open_loop: &[&Tree],
    ) -> Result<PairBatch, JitError> {
        let limit = MAX_DELAY_SLOTS;
        if open_loop.len() > limit {
            return Err(JitError::TooManyOpenLoopSubtrees {
                count: open_loop.len(),
                limit,
            });
        }
        let units: Vec<Unit<'_>> = pairs.iter().map(|&p| Unit::Pair(p)).collect();
        let options = JitOptions::default();
        let code = compile_units(&units, open_loop, &options, false, |_, _| {})?;
        Ok(PairBatch {
            code,
            open_loop_len: open_loop.len(),
        })
    }

    /// Length of the open-loop row each step reads (0 unless compiled with
    /// open-loop subtrees).
    pub fn open_loop_count(&self) -> usize {
        self.open_loop_len
    }

    /// Number of compiled pairs.
    pub fn len(&self) -> usize {
        self.code.len()
    }

    /// True for a batch of no pairs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The controllers of pair `i` with zeroed state.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn controller(&self, i: usize) -> PairController<'_> {
        let entry = self.code.entry(i).unwrap_or_else(|| {
            panic!(
                "JIT pair index {i} out of range for a batch of {}",
                self.len()
            )
        });
        PairController {
            entry,
            state: vec![0.0; 2 * entry.delay_slots()],
        }
    }
}

/// The two controllers of one compiled pair, with their delay state.
#[derive(Clone)]
pub struct PairController<'a> {
    entry: native::Entry<'a>,
    state: Vec<f64>,
}

impl fmt::Debug for PairController<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PairController")
            .field("delay_slots", &self.entry.delay_slots())
            .finish()
    }
}

impl PairController<'_> {
    /// Back to cycle 0: every delay slot 0.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = 0.0);
    }

    /// One control cycle of both loops: `inputs[i]` are loop i's signals
    /// and `open_loop_row` the cycle's open-loop row (empty for a batch
    /// compiled without open-loop subtrees); returns `[first tree's output,
    /// second tree's output]`.
    ///
    /// # Panics
    /// If `open_loop_row` is shorter than the batch's [`PairBatch::open_loop_count`].
    #[inline]
    pub fn step(&mut self, inputs: [&Signals; 2], open_loop_row: &[f64]) -> [f64; 2] {
        let [x, y] = inputs.map(Signals::as_array);
        let mut interleaved = [0.0; 2 * Signal::COUNT];
        for s in 0..Signal::COUNT {
            interleaved[2 * s] = x[s];
            interleaved[2 * s + 1] = y[s];
        }
        self.entry
            .call_pair(&interleaved, &mut self.state, open_loop_row)
    }
}
