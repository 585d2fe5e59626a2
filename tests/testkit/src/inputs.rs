//! Random input values and input sequences: what a controller reads, one
//! [`Signals`] per cycle. Three mixes for three kinds of check: corner-case
//! values for the bit-exact back ends ([`corner_inputs`]), finite values for
//! checks within rounding ([`finite_inputs`]), and mostly ordinary values
//! for long runs whose state should stay finite for a while
//! ([`ordinary_value`]).

use codegen::Signals;
use rand::RngExt;

use crate::TestRng;

/// NaNs with different signs and payloads, quiet and signalling, so that
/// any swap of operands or any re-quieting shows up in the bits.
pub const NANS: [u64; 6] = [
    0x7ff8_0000_0000_0000, // Rust's f64::NAN
    0xfff8_0000_0000_0000, // the x86 default NaN
    0x7ff8_0000_0000_0001,
    0xfff8_dead_beef_0001,
    0x7ff0_0000_0000_0001, // signalling
    0xfff4_0000_0000_0000, // signalling, negative
];

/// Values that stress IEEE arithmetic: infinities, signed zeros,
/// subnormals, huge and extreme magnitudes.
pub fn special_values() -> Vec<f64> {
    let mut values: Vec<f64> = NANS.iter().map(|&b| f64::from_bits(b)).collect();
    values.extend([
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        5e-324,
        -5e-324,
        2.2e-308,
        -1.5e-310,
        f64::MIN_POSITIVE,
        1e300,
        -1e300,
        f64::MAX,
        f64::MIN,
        1.0,
        -1.0,
        0.5,
    ]);
    values
}

/// One input value: mostly ordinary numbers, often (three times in ten) one
/// of `specials`.
pub fn corner_value(rng: &mut TestRng, specials: &[f64]) -> f64 {
    match rng.random_range(0..10) {
        0..=4 => rng.random_range(-5.0..5.0),
        5 => rng.random_range(-3i32..=3) as f64,
        6 => rng.random_range(-1e6..1e6),
        _ => specials[rng.random_range(0..specials.len())],
    }
}

/// An input sequence of `cycles` cycles of [`corner_value`]s.
pub fn corner_inputs(rng: &mut TestRng, cycles: usize) -> Vec<Signals> {
    let specials = special_values();
    (0..cycles)
        .map(|_| Signals {
            r: corner_value(rng, &specials),
            c: corner_value(rng, &specials),
            p: corner_value(rng, &specials),
            v: corner_value(rng, &specials),
            a: corner_value(rng, &specials),
        })
        .collect()
}

/// An input sequence of `cycles` cycles of finite values in ±2, with exact
/// zeros and small integers mixed in (so protected division and `x/x` are
/// exercised) and nothing non-finite: the simplifier is held to rounding on
/// such inputs.
pub fn finite_inputs(rng: &mut TestRng, cycles: usize) -> Vec<Signals> {
    let mut sample = || match rng.random_range(0..20) {
        0 => 0.0,
        1 => f64::from(rng.random_range(-2..=2i32)),
        _ => rng.random_range(-2.0..2.0),
    };
    (0..cycles)
        .map(|_| Signals {
            r: sample(),
            c: sample(),
            p: sample(),
            v: sample(),
            a: sample(),
        })
        .collect()
}

/// [`finite_inputs`] of a random length, 50 to 200 cycles.
pub fn random_finite_inputs(rng: &mut TestRng) -> Vec<Signals> {
    let cycles = rng.random_range(50..=200);
    finite_inputs(rng, cycles)
}

/// One input value, mostly ordinary: in ±1 seven times in ten, up to ±10⁶
/// or a multiple of ½ up to ±5 otherwise, and one of `specials` once in
/// twenty, so a controller's state stays finite for a while.
pub fn ordinary_value(rng: &mut TestRng, specials: &[f64]) -> f64 {
    match rng.random_range(0..20) {
        0 => specials[rng.random_range(0..specials.len())],
        1..=3 => rng.random_range(-1e6..1e6),
        4..=5 => (rng.random_range(-10..=10)) as f64 * 0.5,
        _ => rng.random_range(-1.0..1.0),
    }
}
