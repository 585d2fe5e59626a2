//! The controller language: what a tree is and what it means.
//!
//! This room owns the prefix-order arena ([`tree`]), its s-expression text
//! ([`sexpr`]), the arithmetic every back end shares ([`ops`]), the reference
//! [`interp`]reter that defines the meaning, the [`controller`] interface
//! the closed loop drives, the post-order [`walk`] over the arena that
//! the interpreter, the simplifier, the open-loop columns and both
//! compilers use, and the [`symmetry`] transforms (the applied tree of an
//! evolved one). It must not know any back end (Cranelift, the Rust text), the
//! simplifier, or anything about servos.

pub mod controller;
pub mod interp;
pub mod ops;
pub mod sexpr;
pub mod sine;
pub mod symmetry;
pub mod tree;
pub mod walk;
