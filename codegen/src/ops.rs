//! The arithmetic of the controller language, defined once.
//!
//! The interpreter, the simplifier's constant folding, the JIT (through the
//! `sin` symbol it imports) and the emitted Rust all use these definitions,
//! so every back end computes bit-identical values.

/// Protected division (Table 1): `a / b`, and `+0.0` when `b == 0` (either sign).
#[inline]
pub fn div(a: f64, b: f64) -> f64 {
    if b == 0.0 { 0.0 } else { a / b }
}

/// `I(a, b, c)`: `b` if `a > 0`, otherwise `c`; a NaN condition gives `c`.
#[inline]
pub fn if_positive(a: f64, b: f64, c: f64) -> f64 {
    if a > 0.0 { b } else { c }
}

/// `S(a)`: the sine every back end uses.
#[inline]
pub fn sin(a: f64) -> f64 {
    a.sin()
}

/// The `extern "C"` form of [`sin`] that compiled code calls.
pub extern "C" fn sin_extern(a: f64) -> f64 {
    sin(a)
}
