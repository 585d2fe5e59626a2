//! The arithmetic of the controller language, defined once.
//!
//! This file states what each operation of Table 1 computes: `+ − ×` are
//! IEEE double operations with the first child as the first operand
//! ([`Binary::apply`]), `/` is protected division ([`div`]), `I` picks a
//! branch on a strictly positive condition ([`if_positive`]), `S` is
//! [`sin`], and `U` (a unit delay) outputs its child's value of the
//! previous cycle, 0 at k = 0. The interpreter, the open-loop columns and
//! the simplifier's constant folding call these functions; the JIT imports
//! [`sin_extern`], and each compiling back end spells every other operation
//! in one function of its own that names the definition here (the
//! emitter's `protected_division` and `if_positive`, the JIT lowering's
//! `binary`, `protected_div` and `if_positive`), so every back end computes
//! bit-identical values (the tests compare each with the interpreter).
//!
//! The sine is the `libm` crate's, not std's: std's `f64::sin` is the
//! system libm, whose last bit depends on the platform and even on the CPU
//! (glibc picks one of several implementations by CPU features), and
//! evolved controllers are so sensitive to it that such a bit changes the J
//! of many of them, and with it a whole run. `libm::sin` is plain Rust
//! arithmetic (musl's algorithm, within one ulp), the same bits everywhere.

use crate::lang::tree::Node;

/// The binary operators of the language, dispatched once for every back end
/// that evaluates numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binary {
    /// `(+ a b)`.
    Add,
    /// `(- a b)`.
    Sub,
    /// `(* a b)`.
    Mul,
    /// `(/ a b)`, protected ([`div`]).
    Div,
}

impl Binary {
    /// The operator of a binary node; `None` for any other node.
    #[inline]
    pub fn of(node: Node) -> Option<Binary> {
        match node {
            Node::Add => Some(Binary::Add),
            Node::Sub => Some(Binary::Sub),
            Node::Mul => Some(Binary::Mul),
            Node::Div => Some(Binary::Div),
            _ => None,
        }
    }

    /// `a op b`, `a` the first child's value: `a + b`, `a - b`, `a * b`
    /// (IEEE, so a NaN operand's payload is what the hardware keeps), or
    /// [`div`]`(a, b)`.
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Binary::Add => a + b,
            Binary::Sub => a - b,
            Binary::Mul => a * b,
            Binary::Div => div(a, b),
        }
    }
}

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

/// `S(a)`: the sine every back end uses, `libm::sin` (see the module docs).
#[inline]
pub fn sin(a: f64) -> f64 {
    libm::sin(a)
}

/// The `extern "C"` form of [`sin`] that compiled code calls.
pub extern "C" fn sin_extern(a: f64) -> f64 {
    sin(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `S` gives these bits on every platform. They are arguments where this
    /// machine's glibc (`__sin_fma`) rounds the other way, so going back to
    /// std's `f64::sin` fails here.
    #[test]
    fn the_sine_has_the_same_bits_everywhere() {
        let cases: [(u64, u64); 6] = [
            (0x404a_5101_7ea8_2282, 0x3fe6_5f7d_6144_f9fc),
            (0x4115_abf7_57b3_7a2c, 0x3fe5_d47c_ee47_d4fc),
            (0x412d_c048_ae3b_5c59, 0xbfeb_3341_25f6_5f80),
            (0x4057_587e_23d5_bc02, 0xbfe8_5b52_22be_49dd),
            (0x410d_e6aa_193c_fa13, 0xbfe5_066b_5d12_6ce9),
            (0xc04c_b553_df2c_093d, 0xbfe8_6a90_34cc_afd9),
        ];
        for (x, want) in cases {
            let x = f64::from_bits(x);
            assert_eq!(sin(x).to_bits(), want, "sin({x:e})");
            assert_eq!(sin_extern(x).to_bits(), want, "sin_extern({x:e})");
        }
        // Special values keep their IEEE meaning.
        assert_eq!(sin(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(sin(-0.0).to_bits(), (-0.0f64).to_bits());
        assert!(sin(f64::INFINITY).is_nan() && sin(f64::NAN).is_nan());
    }
}
