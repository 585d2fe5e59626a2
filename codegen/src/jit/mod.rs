//! Native compilation of controller trees with Cranelift.
//!
//! The GP engine evaluates each new individual over 10 000 control cycles;
//! interpreting a tree costs several times more than running straight-line
//! machine code (`servogp bench` prints the two side by side, "controller
//! alone"), so trees are compiled, one [`JitBatch`] (one
//! Cranelift JIT module) per batch of trees, e.g. one per generation, and
//! the code memory is freed when the batch is dropped.
//!
//! The compiled code is bit-identical to the reference
//! [`Interpreter`](crate::Interpreter), NaN payloads and delay state
//! included (see `lower.rs` for how). Each function has the signature
//!
//! ```text
//! extern "C" fn(inputs: *const f64 /* [r, c, p, v, a] */, state: *mut f64) -> f64
//! ```
//!
//! where `state[j]` is the delay slot of the `j`-th `U` node in prefix order,
//! the same numbering as the interpreter's. [`PairBatch`] compiles pairs of
//! trees into functions that step two closed loops at once (see there).
//! Callers never see these
//! pointers: [`CompiledFn`] borrows its batch and is `Send + Sync`, and each
//! [`JitController`] owns its state buffer, so a batch compiled on one thread
//! can be simulated from many (rayon) threads at once:
//!
//! ```
//! use codegen::jit::JitBatch;
//! use codegen::{Controller, Signals, parse};
//!
//! let trees = [parse("(+ (* 27 (- R P)) (U (S V)))").unwrap(), parse("(U R)").unwrap()];
//! let batch = JitBatch::compile(&trees.iter().collect::<Vec<_>>()).unwrap();
//! let mut controller = batch.function(1).controller();
//! let signals = Signals { r: 2.0, ..Signals::default() };
//! assert_eq!(controller.step(&signals), 0.0);
//! assert_eq!(controller.step(&signals), 2.0);
//! ```
//!
//! The room's files, by concern: `options.rs` (settings and errors),
//! `single.rs` (one tree per function: [`JitBatch`]), `pair.rs` (two trees
//! per function: [`PairBatch`]), `module.rs` (building one Cranelift module
//! for a batch), `disasm.rs` (listings), `census.rs` (what a compiled pair
//! function executes, by kind, and its dependency depth), `layout.rs` (the Cranelift-free
//! analysis of a tree the lowering follows), `lower.rs` (a tree or a pair as
//! Cranelift IR) and `native.rs` (all the `unsafe`). The JIT knows the language and the
//! open-loop subtrees it is given; it knows nothing of the simplifier, the
//! Rust back end or the servo.

mod census;
mod disasm;
mod layout;
mod lower;
mod module;
mod native;
mod options;
mod pair;
mod single;

pub use census::{Census, Latencies, census_pairs};
pub use disasm::{disassemble, disassemble_pair};
pub use options::{JitError, JitOptLevel, JitOptions, JitRegalloc, SINGLE_PASS_MAX_NODES};
pub use pair::{PairBatch, PairController};
pub use single::{CompiledFn, JitBatch, JitController, compile_one};
