//! The Rust back end: a tree as a standalone Rust module, and back.
//!
//! This room owns the text of emitted modules: [`emit`] writes a tree as
//! straight-line Rust, [`emit_pid`] the PID baseline in the same shape, and
//! [`read`] reads an emitted module back into its tree, rejecting anything
//! else. It knows the language ([`crate::lang`]) and nothing of the JIT, the
//! simplifier or the servo.

pub mod emit;
pub mod emit_pid;
pub mod read;
