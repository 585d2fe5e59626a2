//! Cheap deterministic stand-ins for the servo fitness, shared by the tests
//! that drive the engine through its public API.

use codegen::{Node, Tree};

/// A deterministic pseudo-random J in [0, 1) from the tree's structure,
/// with about one tree in 16 invalid (+∞) to exercise that path.
pub fn hashed_fitness(tree: &Tree) -> f64 {
    let mut h = codegen::hash::FNV1A64_OFFSET;
    for node in tree.nodes() {
        let code = match node {
            Node::Const(c) => c.to_bits(),
            Node::Input(s) => 1000 + s.index() as u64,
            other => other.symbol().map_or(0, |s| s.as_bytes()[0] as u64),
        };
        h = codegen::hash::fnv1a64_step(h, code);
    }
    // MurmurHash3's finalizer, so that the low bits mix too.
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    if h.is_multiple_of(16) {
        f64::INFINITY
    } else {
        (h >> 11) as f64 / (1u64 << 53) as f64
    }
}
