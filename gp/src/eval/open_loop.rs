//! Open-loop columns for the fast path: what every loop of a chunk shares.
//!
//! All the loops of one evaluation run on the same trajectory, so an
//! open-loop subtree (one that reads no signal but R, see [`codegen::open_loop`])
//! has, at cycle k, the same value in every loop: its open-loop column. A
//! chunk's pair functions are compiled to read such subtrees from a table
//! with one row per cycle ([`OpenLoopColumns`]) instead of computing them in
//! each loop; an [`OpenLoopStore`] keeps the columns across chunks and
//! generations, since evolved trees pass the same subtrees on. The values
//! are the interpreter's bit for bit, so this changes only speed.

use std::sync::{Arc, Mutex};

use codegen::Tree;
use codegen::open_loop::{distinct_open_loop_subtrees, open_loop_column};

use crate::eval::cache::{BoundedCache, TreeKey, lock_shared};
use crate::sim::Scenario;

/// The default byte budget of an [`OpenLoopStore`] (32 MiB, about 400 columns of 10 000 cycles).
pub const DEFAULT_OPEN_LOOP_BYTES: usize = 32 << 20;

/// At most this many open-loop subtrees are read from columns per chunk,
/// which bounds its table (10 MiB at 10 000 cycles); any further ones are
/// computed in the loops.
pub const MAX_OPEN_LOOP_SUBTREES: usize = 128;

/// Open-loop columns over one scenario's reference signal (which the store
/// keeps, so its columns cannot be mixed with another scenario's), bounded
/// in bytes; safe to share between threads. What it holds changes only
/// speed, never a value.
#[derive(Debug)]
pub struct OpenLoopStore {
    /// R_k for the cycles k = 0 … K−1.
    reference: Vec<f64>,
    cache: Mutex<BoundedCache<Arc<[f64]>>>,
}

impl OpenLoopStore {
    /// An empty store for the cycles of `scn`, of at most [`DEFAULT_OPEN_LOOP_BYTES`].
    pub fn for_scenario(scn: &Scenario) -> OpenLoopStore {
        OpenLoopStore::new(scn, DEFAULT_OPEN_LOOP_BYTES)
    }

    /// An empty store for the cycles of `scn`, of at most `budget` bytes.
    pub fn new(scn: &Scenario, budget: usize) -> OpenLoopStore {
        OpenLoopStore {
            reference: scn.reference()[..scn.cycles()].to_vec(),
            cache: Mutex::new(BoundedCache::new(budget)),
        }
    }

    /// Number of cycles (values per column).
    fn cycles(&self) -> usize {
        self.reference.len()
    }

    /// The open-loop column of `subtree` (keyed `key`), computed unless held.
    fn column(&self, key: &TreeKey, subtree: &Tree) -> Arc<[f64]> {
        let held = self.lock().get(key);
        held.unwrap_or_else(|| {
            let trace: Arc<[f64]> = open_loop_column(subtree, &self.reference).into();
            self.lock().insert(key.clone(), trace.clone());
            trace
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BoundedCache<Arc<[f64]>>> {
        lock_shared(&self.cache)
    }
}

/// The open-loop subtrees of a chunk of trees and their columns, one row per cycle.
#[derive(Debug)]
pub struct OpenLoopColumns {
    subtrees: Vec<Tree>,
    /// Row-major: the value of subtree j at cycle k is `table[k · len + j]`.
    table: Vec<f64>,
}

impl OpenLoopColumns {
    /// Every distinct maximal open-loop subtree in `trees` (the first
    /// [`MAX_OPEN_LOOP_SUBTREES`]), with its column over the store's scenario
    /// (from `store` where it holds it).
    pub fn of(trees: &[&Tree], store: &OpenLoopStore) -> OpenLoopColumns {
        let mut subtrees = distinct_open_loop_subtrees(trees);
        subtrees.truncate(MAX_OPEN_LOOP_SUBTREES);
        let columns: Vec<Arc<[f64]>> = subtrees
            .iter()
            .map(|subtree| store.column(&TreeKey::of(subtree), subtree))
            .collect();
        let count = columns.len();
        let mut table = vec![0.0; store.cycles() * count];
        for (j, column) in columns.iter().enumerate() {
            for (k, &value) in column.iter().enumerate() {
                table[k * count + j] = value;
            }
        }
        OpenLoopColumns { subtrees, table }
    }

    /// The open-loop subtrees, in row order.
    pub fn subtrees(&self) -> Vec<&Tree> {
        self.subtrees.iter().collect()
    }

    /// The values of every open-loop subtree at cycle `k`.
    #[inline]
    pub fn row(&self, k: usize) -> &[f64] {
        let count = self.subtrees.len();
        &self.table[k * count..(k + 1) * count]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::params::ServoParams;

    #[test]
    fn rows_hold_each_distinct_subtree_once_and_the_store_keeps_them() {
        let scn = Scenario::new(&ServoParams::default()).unwrap();
        let parse = |s: &str| codegen::parse(s).unwrap();
        let trees = [
            parse("(+ (S (* 2 R)) (- P (U R)))"),
            parse("(* (S (* 2 R)) V)"),
            parse("(+ P V)"),
        ];
        let refs: Vec<&Tree> = trees.iter().collect();
        let store = OpenLoopStore::for_scenario(&scn);
        let columns = OpenLoopColumns::of(&refs, &store);
        let printed: Vec<String> = columns
            .subtrees()
            .iter()
            .map(|t| codegen::print(t))
            .collect();
        assert_eq!(printed, ["(S (* 2 R))", "(U R)"]);
        let r = scn.reference();
        for k in [0, 1, 500, scn.cycles() - 1] {
            let delayed = if k == 0 { 0.0 } else { r[k - 1] };
            assert_eq!(
                columns.row(k),
                [codegen::lang::ops::sin(2.0 * r[k]), delayed]
            );
        }
        assert_eq!(store.lock().len(), 2);
        // A second chunk finds them in the store (same values, no new entry).
        let again = OpenLoopColumns::of(&refs[1..], &store);
        assert_eq!(again.row(7), &columns.row(7)[..1]);
        assert_eq!(store.lock().len(), 2);
    }
}
