//! The project's hash functions, each defined once, with values that never
//! change.
//!
//! Some of these values are written to disk or decide a result: the FNV-1a
//! checksum in a checkpoint's header, the seed of every repetition of an
//! experiment (FNV-1a of the configuration's name mixed by SplitMix64), and
//! the structural hash that breaks ties in the simplifier's operand order.
//! So every function here is platform-independent plain arithmetic, and the
//! tests pin its values: changing one would change files and runs. Hashes
//! that only choose a bucket (the simplifier's intern table, the JIT's maps
//! of subtrees) use the same steps through the two [`Hasher`]s below.

use std::hash::Hasher;

use crate::lang::tree::NodeKey;

/// FNV-1a's 64-bit offset basis: the hash of no bytes.
pub const FNV1A64_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a's 64-bit prime.
pub const FNV1A64_PRIME: u64 = 0x0000_0100_0000_01b3;

/// SplitMix64's increment, 2⁶⁴ divided by the golden ratio.
pub const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// FNV-1a, 64 bits, of `bytes`: a small, stable checksum against damage
/// (not tampering).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(FNV1A64_OFFSET, |hash, &b| fnv1a64_step(hash, u64::from(b)))
}

/// One FNV-1a step: `word` folded into `hash`. A byte per step is FNV-1a
/// proper ([`fnv1a64`]); a whole 64-bit word per step hashes a sequence of
/// bit patterns, e.g. a controller's outputs (start from [`FNV1A64_OFFSET`]).
#[inline]
pub fn fnv1a64_step(hash: u64, word: u64) -> u64 {
    (hash ^ word).wrapping_mul(FNV1A64_PRIME)
}

/// SplitMix64's output function: spreads every input bit over the word.
#[inline]
fn splitmix64_finish(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// One SplitMix64 step: the output for state `x`, i.e. `splitmix64_finish`
/// of `x +` [`GOLDEN_GAMMA`].
#[inline]
pub fn splitmix64(x: u64) -> u64 {
    splitmix64_finish(x.wrapping_add(GOLDEN_GAMMA))
}

/// The structural hash of a node apart from its children; see
/// [`with_child`]. Equal subtrees have equal structural hashes.
#[inline]
pub fn of_node(key: NodeKey) -> u64 {
    splitmix64_finish(u64::from(key.tag) ^ splitmix64_finish(key.payload))
}

/// A structural hash with the structural hash of the next child folded in
/// (children first to last).
#[inline]
pub fn with_child(hash: u64, child: u64) -> u64 {
    splitmix64_finish(hash.rotate_left(17) ^ child)
}

/// A fast [`Hasher`] for keys made of small integers, such as the
/// simplifier's intern keys: a multiply-rotate step per word and
/// `splitmix64_finish` at the end. No protection against adversarial
/// collisions is needed where it is used.
#[derive(Clone, Copy, Debug, Default)]
pub struct WordHasher(u64);

impl Hasher for WordHasher {
    fn finish(&self) -> u64 {
        splitmix64_finish(self.0)
    }
    fn write(&mut self, bytes: &[u8]) {
        // Eight bytes at a time: an array of ids arrives here as one slice.
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    fn write_u8(&mut self, n: u8) {
        self.write_u64(u64::from(n));
    }
    fn write_u32(&mut self, n: u32) {
        self.write_u64(u64::from(n));
    }
    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(23) ^ n).wrapping_mul(GOLDEN_GAMMA);
    }
    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64);
    }
}

/// The identity [`Hasher`] for `u64` keys that already are well-mixed
/// hashes (e.g. structural hashes): the key itself is the bucket hash.
#[derive(Clone, Copy, Debug, Default)]
pub struct PreHashed(u64);

impl Hasher for PreHashed {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        // Only `u64` keys are hashed; fold anything else in for completeness.
        for &b in bytes {
            self.0 = splitmix64(self.0 ^ u64::from(b));
        }
    }
    fn write_u64(&mut self, n: u64) {
        self.0 = n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_has_the_published_values() {
        assert_eq!(fnv1a64(b""), FNV1A64_OFFSET);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
        let words = [1u64, u64::MAX, 0x7ff8_0000_0000_0000];
        let folded = words
            .iter()
            .fold(FNV1A64_OFFSET, |h, &w| fnv1a64_step(h, w));
        assert_eq!(folded, 0x74e1_02e7_98d5_ebcb);
    }

    #[test]
    fn splitmix64_has_the_published_values() {
        // The first outputs of SplitMix64 seeded with 0 and with 1234567.
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(1_234_567), 6_457_827_717_110_365_317);
        assert_eq!(
            splitmix64(1_234_567u64.wrapping_add(GOLDEN_GAMMA)),
            3_203_168_211_198_807_973
        );
        assert_eq!(splitmix64(0), splitmix64_finish(GOLDEN_GAMMA));
    }

    #[test]
    fn structural_hashes_keep_their_values() {
        let leaf = of_node(NodeKey {
            tag: NodeKey::CONST,
            payload: 27.0f64.to_bits(),
        });
        assert_eq!(leaf, 0x8fda_8a5d_9116_df25);
        let add = of_node(NodeKey { tag: 0, payload: 0 });
        assert_eq!(
            with_child(with_child(add, leaf), leaf),
            0x5038_7715_c50b_1dd8
        );
    }
}
