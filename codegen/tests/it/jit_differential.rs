//! Differential tests: thousands of random trees, compiled by the JIT at
//! both optimization levels, must agree bit for bit with the reference
//! interpreter on random input sequences full of NaNs, infinities, signed
//! zeros, subnormals and huge values, outputs and delay state alike.

use codegen::Tree;
use codegen::jit::{CompiledFn, JitBatch, JitOptLevel, JitRegalloc};
use rand::SeedableRng;
use testkit::TestRng;
use testkit::inputs::corner_inputs;
use testkit::jit::{SETTINGS, assert_same_as_interpreter, options};
use testkit::trees::random_tree;

const CYCLES: usize = 24;

/// Compiles `batches` batches of `per_batch` random trees and checks each.
fn check_random_batches(
    seed: u64,
    setting: (JitOptLevel, JitRegalloc),
    batches: usize,
    per_batch: usize,
    max_nodes: usize,
) {
    let mut rng = TestRng::seed_from_u64(seed);
    for _ in 0..batches {
        let trees: Vec<Tree> = (0..per_batch)
            .map(|_| random_tree(&mut rng, max_nodes))
            .collect();
        let refs: Vec<&Tree> = trees.iter().collect();
        let batch = JitBatch::compile_with(&refs, &options(setting)).expect("random trees compile");
        assert_eq!(batch.len(), trees.len());
        for (i, tree) in trees.iter().enumerate() {
            let inputs = corner_inputs(&mut rng, CYCLES);
            assert_same_as_interpreter(tree, &mut batch.function(i).controller(), &inputs);
        }
    }
}

#[test]
fn random_trees_match_interpreter() {
    // 5 settings x 4 batches x 250 trees = 5000 trees of up to 120 nodes.
    for (k, setting) in SETTINGS.into_iter().enumerate() {
        check_random_batches(0x5e57_0010 + k as u64, setting, 4, 250, 120);
    }
}

#[test]
fn small_random_trees_match_interpreter() {
    // Tiny trees make constant-only subexpressions (and constant folding) common.
    for (k, setting) in SETTINGS.into_iter().enumerate() {
        check_random_batches(0x5e57_0020 + k as u64, setting, 2, 250, 8);
    }
}

#[test]
fn large_random_trees_match_interpreter() {
    for (k, setting) in SETTINGS.into_iter().enumerate() {
        check_random_batches(0x5e57_0030 + k as u64, setting, 1, 8, 6000);
    }
}

#[test]
fn compiled_functions_are_send_and_sync() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<CompiledFn<'static>>();
    assert_send_sync::<JitBatch>();
}

#[test]
fn threads_share_one_batch() {
    let mut rng = TestRng::seed_from_u64(0x5e57_0007);
    let trees: Vec<Tree> = (0..64).map(|_| random_tree(&mut rng, 80)).collect();
    let inputs: Vec<_> = trees
        .iter()
        .map(|_| corner_inputs(&mut rng, CYCLES))
        .collect();
    let refs: Vec<&Tree> = trees.iter().collect();
    let batch = JitBatch::compile(&refs).expect("compiles");
    let functions: Vec<CompiledFn<'_>> = batch.functions().collect();
    std::thread::scope(|scope| {
        for worker in 0..4 {
            let (functions, trees, inputs) = (&functions, &trees, &inputs);
            scope.spawn(move || {
                // Every worker runs every function with its own state.
                for offset in 0..functions.len() {
                    let i = (offset + worker * 16) % functions.len();
                    assert_same_as_interpreter(
                        &trees[i],
                        &mut functions[i].controller(),
                        &inputs[i],
                    );
                }
            });
        }
    });
}
