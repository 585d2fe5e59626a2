//! Test generators and checks written once for every suite that needs them:
//! codegen's tests, the cross-crate tests and the fuzzer (`servogp-fuzz`).
//! [`trees`] draws random trees, [`inputs`] random values and input
//! sequences (what a controller reads, cycle by cycle), [`jit`] steps the
//! JIT and the reference interpreter in lockstep, and [`classify`] explains
//! differences between a tree and its simplified form. [`long_tests`] and
//! [`update_expect`] read the two switches the tests take from the
//! environment, each in one place.
//!
//! A crate of its own rather than a `testing` feature of `codegen`: it needs
//! nothing but codegen's public API, so the helpers see what every caller
//! sees; no normal build compiles it (only dev-dependencies and the fuzzer
//! name it, so `cargo build --release -p gp` does not); and codegen is
//! compiled once for the `servogp` binary and the tests alike, where a
//! feature that only the tests switch on would compile it a second time,
//! with different code. It depends on codegen alone, never on the GP or the
//! simulator, so that codegen's own tests can use it.

pub mod classify;
pub mod inputs;
pub mod jit;
pub mod trees;

/// The seeded random number generator that every draw of testkit takes.
pub type TestRng = rand_xoshiro::Xoshiro256PlusPlus;

/// Whether `SERVOGP_LONG_TESTS=1`. The tests sized by it (each says how)
/// then run at full size; unset, or set to anything else, they run on a
/// sample that keeps `cargo test` fast. The checks are the same at both
/// sizes; only the number of trees or batches changes.
pub fn long_tests() -> bool {
    std::env::var_os("SERVOGP_LONG_TESTS").is_some_and(|v| v == "1")
}

/// Whether the tests should rewrite their expectations instead of failing
/// on a mismatch: `UPDATE_EXPECT=1`, the variable expect-test reads for its
/// snapshots, tested as expect-test tests it (set at all), so that one
/// variable blesses every snapshot and every data-driven expectation.
pub fn update_expect() -> bool {
    std::env::var("UPDATE_EXPECT").is_ok()
}
