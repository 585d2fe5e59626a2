//! codegen's integration tests, one binary (one link of Cranelift instead of
//! one per file). Each module checks one part of the public API, mostly
//! against the reference interpreter; the modules share helpers through
//! `crate::`, and the data they read (emitter snapshots, simplifier cases)
//! lives beside the module that reads it. Tests run on parallel threads of
//! one process: a test that must measure the process alone runs itself in a
//! child process (`jit_memory`).

mod diff_canonical;
mod diff_structure;
mod emit_in_a_crate;
mod emit_runs;
mod emit_snapshots;
mod jit_cases;
mod jit_differential;
mod jit_memory;
mod jit_pairs;
mod read_rejections;
mod read_roundtrip;
mod simplify_cases;
mod simplify_corpus;
mod symmetry_odd;
