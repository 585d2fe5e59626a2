//! The servo controller language and its compiler.
//!
//! A controller is an expression tree over the primitives of the paper's
//! Table 1 ([`tree`]), written as an s-expression ([`sexpr`]) and given its
//! meaning by the reference [`interp`]reter. Every other back end (the
//! simplified form, the Cranelift JIT, the emitted Rust) is checked against
//! the interpreter.

pub mod controller;
pub mod diff;
pub mod emit;
pub mod emit_pid;
pub mod interp;
pub mod jit;
pub mod ops;
pub mod pretty;
pub mod read;
pub mod sexpr;
pub mod simplify;
pub mod trace;
pub mod tree;

pub use controller::Controller;
pub use interp::Interpreter;
pub use sexpr::{ParseError, parse, print};
pub use simplify::{Canonical, LinearTerm, simplify};
pub use tree::{Node, Signal, Signals, Tree};
