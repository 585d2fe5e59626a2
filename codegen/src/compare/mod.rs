//! Comparing controllers for people: canonical forms side by side.
//!
//! This room owns what `servogp diff` shows: [`diff`] compares two canonical
//! forms term by term and their nonlinear parts by [`structure`], the
//! subtrees they share in place or moved and the places where they differ;
//! [`pretty`] writes subtrees as s-expression lines of bounded width. It
//! reads trees and canonical forms and knows no back end.

pub mod diff;
pub mod pretty;
pub mod structure;
