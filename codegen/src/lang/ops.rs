//! The arithmetic of the controller language, defined once.
//!
//! The interpreter, the simplifier's constant folding, the JIT (through the
//! `sin` symbol it imports) and the emitted Rust all use these definitions,
//! so every back end computes bit-identical values.
//!
//! The sine is the `libm` crate's, not std's: std's `f64::sin` is the
//! system libm, whose last bit depends on the platform and even on the CPU
//! (glibc picks one of several implementations by CPU features), and
//! evolved controllers are so sensitive to it that such a bit changes the J
//! of many of them, and with it a whole run. `libm::sin` is plain Rust
//! arithmetic (musl's algorithm, within one ulp), the same bits everywhere.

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
