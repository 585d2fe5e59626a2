//! Listings of the machine code the JIT writes, for tests and inspection
//! (e.g. that no fused multiply-add is ever emitted).

use super::module::{Unit, compile_units};
use super::options::{JitError, JitOptions};
use crate::lang::tree::Tree;

/// Compiles `tree` alone and returns Cranelift's listing of the machine code
/// (the lowered instructions after register allocation), e.g. to check that
/// no fused multiply-add is ever emitted.
pub fn disassemble(tree: &Tree, options: &JitOptions) -> Result<String, JitError> {
    listing(Unit::Single(tree), &[], options)
}

/// Like [`disassemble`], for the pair function of `trees` ([`PairBatch`](super::PairBatch)).
pub fn disassemble_pair(trees: [&Tree; 2], options: &JitOptions) -> Result<String, JitError> {
    listing(Unit::Pair(trees), &[], options)
}

/// Cranelift's listing of the machine code of one unit.
fn listing(unit: Unit<'_>, open_loop: &[&Tree], options: &JitOptions) -> Result<String, JitError> {
    let mut listing = String::new();
    compile_units(&[unit], open_loop, options, true, |_, ctx| {
        if let Some(text) = ctx.compiled_code().and_then(|c| c.vcode.as_ref()) {
            listing.push_str(text);
        }
    })?;
    Ok(listing)
}
