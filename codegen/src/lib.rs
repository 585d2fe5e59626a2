//! The servo controller language and its compilers.
//!
//! A controller is an expression tree over the primitives of the paper's
//! Table 1, written as an s-expression and given its meaning by the
//! reference interpreter ([`lang`]). Every other back end (the simplified
//! form of [`simplify`](mod@simplify), the Cranelift [`jit`], the emitted Rust of
//! [`rust`]) is checked against the interpreter. [`compare`] shows two
//! canonical forms side by side, [`open_loop`] computes the subtrees that do
//! not depend on the feedback a column at a time, and [`hash`] holds the
//! project's stable hash functions.

pub mod compare;
pub mod hash;
pub mod jit;
pub mod lang;
pub mod open_loop;
pub mod rust;
pub mod simplify;

/// The preamble of every emitted module names `codegen::interp::Interpreter`
/// as its reference, and emitted text never changes, so that path stays.
pub use lang::interp;

pub use lang::controller::Controller;
pub use lang::interp::Interpreter;
pub use lang::sexpr::{ParseError, parse, print};
pub use lang::symmetry::Symmetry;
pub use lang::tree::{Node, Signal, Signals, Tree};
pub use simplify::{Canonical, LinearTerm, simplify};
