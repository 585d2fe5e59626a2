//! Comparing controllers for people: canonical forms side by side.
//!
//! This room owns what `servogp diff` shows: [`diff`] compares two canonical
//! forms term by term and as a unified diff of their nonlinear parts, which
//! [`pretty`] writes one node per line. It reads trees and canonical forms
//! and knows no back end.

pub mod diff;
pub mod pretty;
