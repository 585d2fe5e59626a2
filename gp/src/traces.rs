//! Reference traces for the fast path: what every loop of a chunk shares.
//!
//! All the loops of one evaluation run on the same trajectory, so a subtree
//! of R alone (an open-loop subtree, see [`codegen::open_loop`]) has, at cycle k, the same value in
//! every loop. A chunk's pair functions are compiled to read such subtrees
//! from a table with one row per cycle ([`ChunkTraces`]) instead of
//! computing them in each loop; a [`TraceStore`] keeps the traces across
//! chunks and generations, since evolved trees pass the same subtrees on.
//! The values are the interpreter's bit for bit, so this changes only speed.

use std::sync::{Arc, Mutex};

use codegen::Tree;
use codegen::open_loop::{distinct_open_loop_subtrees, open_loop_column};

use crate::cache::{BoundedCache, TreeKey};
use crate::sim::Scenario;

/// The default byte budget of a [`TraceStore`] (32 MiB, about 400 traces of 10 000 cycles).
pub const DEFAULT_TRACE_BYTES: usize = 32 << 20;

/// At most this many subtrees are traced per chunk, which bounds its table
/// (10 MiB at 10 000 cycles); any further ones are computed in the loops.
pub const MAX_CHUNK_TRACES: usize = 128;

/// Traces of subtrees of R alone over one scenario's reference signal
/// (which the store keeps, so its traces cannot be mixed with another
/// scenario's), bounded in bytes; safe to share between threads. What it
/// holds changes only speed, never a value.
#[derive(Debug)]
pub struct TraceStore {
    /// R_k for the cycles k = 0 … K−1.
    reference: Vec<f64>,
    cache: Mutex<BoundedCache<Arc<[f64]>>>,
}

impl TraceStore {
    /// An empty store for the cycles of `scn`, of at most [`DEFAULT_TRACE_BYTES`].
    pub fn for_scenario(scn: &Scenario) -> TraceStore {
        TraceStore::new(scn, DEFAULT_TRACE_BYTES)
    }

    /// An empty store for the cycles of `scn`, of at most `budget` bytes.
    pub fn new(scn: &Scenario, budget: usize) -> TraceStore {
        TraceStore {
            reference: scn.reference()[..scn.cycles()].to_vec(),
            cache: Mutex::new(BoundedCache::new(budget)),
        }
    }

    /// Number of cycles (values per trace).
    fn cycles(&self) -> usize {
        self.reference.len()
    }

    /// The trace of `subtree` (keyed `key`), computed unless held.
    fn trace(&self, key: &TreeKey, subtree: &Tree) -> Arc<[f64]> {
        let held = self.lock().get(key);
        held.unwrap_or_else(|| {
            let trace: Arc<[f64]> = open_loop_column(subtree, &self.reference).into();
            self.lock().insert(key.clone(), trace.clone());
            trace
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BoundedCache<Arc<[f64]>>> {
        self.cache.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The traced subtrees of a chunk of trees and their values, one row per cycle.
#[derive(Debug)]
pub struct ChunkTraces {
    subtrees: Vec<Tree>,
    /// Row-major: the value of subtree j at cycle k is `table[k · len + j]`.
    table: Vec<f64>,
}

impl ChunkTraces {
    /// Every distinct maximal subtree of R alone in `trees` (the first
    /// [`MAX_CHUNK_TRACES`]), with its trace over the store's scenario (from
    /// `store` where it holds it).
    pub fn of(trees: &[&Tree], store: &TraceStore) -> ChunkTraces {
        let mut subtrees = distinct_open_loop_subtrees(trees);
        subtrees.truncate(MAX_CHUNK_TRACES);
        let columns: Vec<Arc<[f64]>> = subtrees
            .iter()
            .map(|subtree| store.trace(&TreeKey::of(subtree), subtree))
            .collect();
        let count = columns.len();
        let mut table = vec![0.0; store.cycles() * count];
        for (j, column) in columns.iter().enumerate() {
            for (k, &value) in column.iter().enumerate() {
                table[k * count + j] = value;
            }
        }
        ChunkTraces { subtrees, table }
    }

    /// The traced subtrees, in row order.
    pub fn subtrees(&self) -> Vec<&Tree> {
        self.subtrees.iter().collect()
    }

    /// The values of every traced subtree at cycle `k`.
    #[inline]
    pub fn row(&self, k: usize) -> &[f64] {
        let count = self.subtrees.len();
        &self.table[k * count..(k + 1) * count]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ServoParams;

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
        let store = TraceStore::for_scenario(&scn);
        let traces = ChunkTraces::of(&refs, &store);
        let printed: Vec<String> = traces
            .subtrees()
            .iter()
            .map(|t| codegen::print(t))
            .collect();
        assert_eq!(printed, ["(S (* 2 R))", "(U R)"]);
        let r = scn.reference();
        for k in [0, 1, 500, scn.cycles() - 1] {
            let delayed = if k == 0 { 0.0 } else { r[k - 1] };
            assert_eq!(
                traces.row(k),
                [codegen::lang::ops::sin(2.0 * r[k]), delayed]
            );
        }
        assert_eq!(store.lock().len(), 2);
        // A second chunk finds them in the store (same values, no new entry).
        let again = ChunkTraces::of(&refs[1..], &store);
        assert_eq!(again.row(7), &traces.row(7)[..1]);
        assert_eq!(store.lock().len(), 2);
    }
}
