//! The fitness cache: J per canonical tree, keyed exactly, bounded in bytes.
//! The same bounded map ([`BoundedCache`]) keeps the fast path's open-loop
//! columns ([`crate::eval::open_loop`]).
//!
//! Different GP trees often simplify to the same canonical form (crossover
//! and mutation rebuild what the population already holds), and the J of a
//! tree is a pure function of its canonical form, so a J computed once can be
//! reused. The key is the canonical tree itself, written as an injective word
//! sequence ([`TreeKey`]): two keys are equal exactly when the trees are
//! node-for-node identical, constants compared as bit patterns. A hash only
//! chooses the bucket; equality compares the whole sequence, so no collision
//! can ever hand one tree another's J.
//!
//! Memory: entries are charged their key's and value's bytes plus a fixed overhead, and
//! the cache holds at most its byte budget in two halves: when the current
//! half is full, it becomes the previous half and the old previous half is
//! dropped. A hit in the previous half is carried into the current one, so
//! what recent generations use survives. Only speed depends on what the
//! cache holds, never a result.

use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::sync::{Arc, Mutex, MutexGuard};

use codegen::Tree;

/// A canonical tree as a word sequence: one word per node, plus the bit
/// pattern of each constant ([`codegen::lang::tree::NodeKey::push_words`]).
/// Prefix order with fixed arities makes the encoding injective.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct TreeKey(Box<[u64]>);

impl TreeKey {
    /// The key of `tree`.
    pub fn of(tree: &Tree) -> TreeKey {
        let mut words = Vec::with_capacity(tree.len() + tree.len() / 2);
        for node in tree.nodes() {
            node.key().push_words(&mut words);
        }
        TreeKey(words.into_boxed_slice())
    }

    /// Bytes an entry with this key is charged (key words plus table overhead).
    fn cost(&self) -> usize {
        self.0.len() * size_of::<u64>() + ENTRY_OVERHEAD
    }
}

/// Bytes charged per entry beyond its key words: the boxed slice's pointer
/// and length, the J, the allocation header and the hash table's slack.
const ENTRY_OVERHEAD: usize = 64;

/// The default byte budget of a run's cache (64 MiB).
pub const DEFAULT_CACHE_BYTES: usize = 64 << 20;

/// A value a [`BoundedCache`] can hold.
pub trait CachedValue: Clone {
    /// Bytes the value owns beyond the entry itself (charged to the budget).
    fn owned_bytes(&self) -> usize;
    /// Whether two values are the same bit for bit.
    fn same(&self, other: &Self) -> bool;
}

impl CachedValue for f64 {
    fn owned_bytes(&self) -> usize {
        0
    }

    fn same(&self, other: &Self) -> bool {
        self.to_bits() == other.to_bits()
    }
}

impl CachedValue for Arc<[f64]> {
    fn owned_bytes(&self) -> usize {
        std::mem::size_of_val(&**self)
    }

    fn same(&self, other: &Self) -> bool {
        self.len() == other.len()
            && self
                .iter()
                .zip(other.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// J per canonical tree, at most `budget` bytes (see the module docs).
pub type FitnessCache = BoundedCache<f64>;

/// A value per canonical tree, at most `budget` bytes (see the module docs).
#[derive(Debug)]
pub struct BoundedCache<V> {
    current: HashMap<TreeKey, V>,
    previous: HashMap<TreeKey, V>,
    current_bytes: usize,
    previous_bytes: usize,
    budget: usize,
}

/// Locks a cache that threads share. A panic elsewhere cannot leave a wrong
/// value in it (entries go in whole, and what it holds changes only speed),
/// so a poisoned lock is taken as it is.
pub fn lock_shared<V>(cache: &Mutex<BoundedCache<V>>) -> MutexGuard<'_, BoundedCache<V>> {
    cache.lock().unwrap_or_else(|e| e.into_inner())
}

/// Bytes an entry is charged.
fn entry_cost<V: CachedValue>(key: &TreeKey, value: &V) -> usize {
    key.cost() + value.owned_bytes()
}

impl<V: CachedValue> BoundedCache<V> {
    /// An empty cache holding at most `budget` bytes of entries.
    pub fn new(budget: usize) -> BoundedCache<V> {
        BoundedCache {
            current: HashMap::new(),
            previous: HashMap::new(),
            current_bytes: 0,
            previous_bytes: 0,
            budget,
        }
    }

    /// The value remembered for `key`; a hit in the older half is carried into the current one.
    pub fn get(&mut self, key: &TreeKey) -> Option<V> {
        if let Some(value) = self.current.get(key) {
            return Some(value.clone());
        }
        let (key, value) = self.previous.remove_entry(key)?;
        self.previous_bytes -= entry_cost(&key, &value);
        self.insert(key, value.clone());
        Some(value)
    }

    /// Remembers the value of `key` (an entry larger than half the budget is not kept).
    pub fn insert(&mut self, key: TreeKey, value: V) {
        let cost = entry_cost(&key, &value);
        let half = self.budget / 2;
        if cost > half {
            return;
        }
        if self.current_bytes + cost > half {
            self.previous = std::mem::take(&mut self.current);
            self.previous_bytes = self.current_bytes;
            self.current_bytes = 0;
        }
        match self.current.entry(key) {
            Entry::Occupied(held) => debug_assert!(
                held.get().same(&value),
                "a cached value is a pure function of its tree"
            ),
            Entry::Vacant(slot) => {
                slot.insert(value);
                self.current_bytes += cost;
            }
        }
    }

    /// Entries held.
    pub fn len(&self) -> usize {
        self.current.len() + self.previous.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes charged for the entries held (never more than the budget).
    pub fn bytes(&self) -> usize {
        self.current_bytes + self.previous_bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use codegen::Node;
    use codegen::lang::tree::NodeKey;

    fn key(s: &str) -> TreeKey {
        TreeKey::of(&codegen::parse(s).unwrap())
    }

    #[test]
    fn keys_are_the_trees_exactly() {
        let exprs = [
            "(+ R P)",
            "(+ P R)",
            "(+ R 1)",
            "(+ R 2)",
            "(U R)",
            "R",
            "C",
            "(S (U R))",
            "(U (S R))",
            "(I R P V)",
            "(I R V P)",
            "(- R P)",
            "(* R P)",
            "(/ R P)",
        ];
        for (i, a) in exprs.iter().enumerate() {
            for (j, b) in exprs.iter().enumerate() {
                assert_eq!(key(a) == key(b), i == j, "{a} vs {b}");
            }
        }
        // Constants compare as bit patterns: 0 and −0 differ, a NaN equals itself.
        let zero = Tree::from_prefix(vec![Node::Const(0.0)]).unwrap();
        let minus_zero = Tree::from_prefix(vec![Node::Const(-0.0)]).unwrap();
        assert_ne!(TreeKey::of(&zero), TreeKey::of(&minus_zero));
        let nan = Tree::from_prefix(vec![Node::Const(f64::NAN)]).unwrap();
        assert_eq!(TreeKey::of(&nan), TreeKey::of(&nan.clone()));
    }

    #[test]
    fn a_constant_word_is_never_read_as_a_node() {
        // The bit pattern 8 (an input tag word) as a constant, against an input.
        let tricky = Tree::from_prefix(vec![
            Node::Add,
            Node::Const(f64::from_bits(u64::from(NodeKey::INPUT))),
            Node::Input(codegen::Signal::R),
        ])
        .unwrap();
        let plain = codegen::parse("(+ R R)").unwrap();
        assert_ne!(TreeKey::of(&tricky), TreeKey::of(&plain));
    }

    #[test]
    fn stays_within_its_budget_and_keeps_recent_entries() {
        let per_entry = key("(+ R 1)").cost();
        let mut cache = FitnessCache::new(per_entry * 8);
        let k = |c: u32| key(&format!("(+ R {c})"));
        for c in 0..100u32 {
            cache.insert(k(c), f64::from(c));
            assert!(cache.bytes() <= per_entry * 8);
            assert!(cache.len() <= 8);
            // The last half budget of insertions (4 entries) is always held.
            for back in 0..4.min(c + 1) {
                let old = c - back;
                assert_eq!(
                    cache.current.get(&k(old)).or(cache.previous.get(&k(old))),
                    Some(&f64::from(old))
                );
            }
        }
        assert_eq!(cache.get(&k(0)), None);
        // A hit in the older half survives the next rotation.
        assert!(cache.previous.contains_key(&k(95)) || cache.current.contains_key(&k(95)));
        assert_eq!(cache.get(&k(95)), Some(95.0));
        for c in 200..203u32 {
            cache.insert(k(c), f64::from(c));
        }
        assert_eq!(cache.get(&k(95)), Some(95.0));
    }

    #[test]
    fn an_entry_larger_than_half_the_budget_is_not_kept() {
        let k = key("(+ (* R P) (- V 3))");
        let mut cache = FitnessCache::new(k.cost());
        cache.insert(k.clone(), 1.0);
        assert!(cache.is_empty());
        assert_eq!(cache.get(&k), None);
    }
}
