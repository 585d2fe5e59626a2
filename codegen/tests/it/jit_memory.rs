//! Compiling and dropping batches must not leak: every batch maps its own
//! code memory and must unmap it on drop (`JITModule::free_memory`), or a
//! GP run that compiles one batch per generation would grow without bound.
//!
//! Sized by `testkit::long_tests`: 200 batches of 100 trees, or with long
//! tests the full 1000 batches of 1000 trees. The other tests of this binary
//! run on threads of the same process, so the measurement runs in a child
//! process that runs only this test: nothing else moves its resident set.

use std::process::Command;

use codegen::Tree;
use codegen::jit::JitBatch;
use rand::SeedableRng;
use testkit::TestRng;
use testkit::inputs::corner_inputs;
use testkit::trees::random_tree;

/// Resident set size of this process in bytes, from `/proc/self/statm`.
fn resident_bytes() -> usize {
    let statm =
        std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm is readable (Linux)");
    let pages: usize = statm
        .split_whitespace()
        .nth(1)
        .and_then(|field| field.parse().ok())
        .expect("statm has a resident page count");
    // x86-64 and aarch64 Linux default page size.
    pages * 4096
}

/// Set in the child process that measures alone.
const ALONE: &str = "SERVOGP_JIT_MEMORY_ALONE";

#[test]
fn compiling_and_dropping_batches_keeps_memory_flat() {
    if std::env::var_os(ALONE).is_some() {
        measure_alone();
        return;
    }
    // This test's name within the binary: its module path without the crate.
    let (_, module) = module_path!()
        .split_once("::")
        .expect("a module of the test binary");
    let name = format!("{module}::compiling_and_dropping_batches_keeps_memory_flat");
    let out = Command::new(std::env::current_exe().expect("the test binary's path"))
        .args([&name, "--exact", "--nocapture", "--test-threads=1"])
        .env(ALONE, "1")
        .output()
        .expect("the test binary runs again");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    eprint!("{stderr}");
    assert!(
        out.status.success(),
        "the measurement failed:\n{stdout}\n{stderr}"
    );
    // A wrong name would run no test and pass: the child must have run this one.
    assert!(
        stdout.contains("test result: ok. 1 passed"),
        "the child process did not run {name}:\n{stdout}"
    );
}

fn measure_alone() {
    let (batches, per_batch) = if testkit::long_tests() {
        (1000, 1000)
    } else {
        (200, 100)
    };
    let warm_up = 20;

    let mut rng = TestRng::seed_from_u64(0x3e3);
    // One fixed pool of trees, so the test measures the JIT and not the generator.
    let trees: Vec<Tree> = (0..per_batch).map(|_| random_tree(&mut rng, 100)).collect();
    let refs: Vec<&Tree> = trees.iter().collect();
    let inputs = corner_inputs(&mut rng, 4);

    let run_batch = |k: usize| {
        let batch = JitBatch::compile(&refs).expect("compiles");
        // Run one function per batch so the code is really used.
        let mut controller = batch.function(k % per_batch).controller();
        for s in &inputs {
            std::hint::black_box(codegen::Controller::step(&mut controller, s));
        }
        batch
    };
    for k in 0..warm_up {
        drop(run_batch(k));
    }
    let before = resident_bytes();
    for k in 0..batches {
        drop(run_batch(k));
    }
    let after = resident_bytes();
    let growth = after.saturating_sub(before);
    eprintln!(
        "resident set {before} -> {after} bytes after {batches} batches of {per_batch} trees"
    );
    // A leak of the code memory alone would be at least one page per batch.
    let bound = 2 << 20;
    assert!(
        growth < bound,
        "resident set grew by {growth} bytes over {batches} batches of {per_batch} trees (bound {bound})"
    );
}
