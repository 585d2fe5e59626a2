//! The controller language: what a tree is and what it means.
//!
//! This room owns the prefix-order arena ([`tree`]), its s-expression text
//! ([`sexpr`]), the arithmetic every back end shares ([`ops`]), the reference
//! [`interp`]reter that defines the meaning and the [`controller`] interface
//! the closed loop drives. It must not know any back end (Cranelift, the Rust text), the
//! simplifier, or anything about servos.

pub mod controller;
pub mod interp;
pub mod ops;
pub mod sexpr;
pub mod tree;
