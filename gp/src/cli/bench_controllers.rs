//! The controllers alone: interpreter against JIT on the same trees and input sequence.
//!
//! The closed-loop figures of `servogp bench` mix controller and plant costs;
//! this part isolates the controller language's two back ends. Every tree of
//! the corpus runs the same recorded input sequence (seeded, finite, in the
//! ranges a servo loop sees) through the interpreter and through its
//! JIT-compiled function; the outputs are compared bit for bit, and the JIT's
//! compile time is measured per tree (one module for the whole corpus, as the
//! evaluator compiles one module per batch).

use std::time::Instant;

use codegen::hash::{FNV1A64_OFFSET, fnv1a64_step};
use codegen::jit::JitBatch;
use codegen::{Controller, Interpreter, Signals, Tree};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Control cycles in the input sequence each tree is stepped through.
const INPUT_CYCLES: usize = 2_000;

/// What the controller-only measurement found.
#[derive(Debug, Clone, Copy)]
pub struct ControllerSpeed {
    /// Controller steps (evaluations) per second, interpreter.
    pub interp_steps_per_s: f64,
    /// Controller steps per second, JIT-compiled functions.
    pub jit_steps_per_s: f64,
    /// Compile time per tree, microseconds (one module for all trees).
    pub compile_us_per_tree: f64,
    /// Trees whose interpreter and JIT outputs differed in some bit.
    pub mismatches: usize,
}

/// A seeded sequence of plausible inputs: reference and position near the ramp,
/// small velocities and accelerations, a bounded previous control.
fn input_sequence(seed: u64) -> Vec<Signals> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..INPUT_CYCLES)
        .map(|k| {
            let r = k as f64 * 1e-3;
            Signals {
                r,
                c: rng.random_range(-1.0..1.0),
                p: r + rng.random_range(-1e-3..1e-3),
                v: rng.random_range(-0.1..0.1),
                a: rng.random_range(-1.0..1.0),
            }
        })
        .collect()
}

/// Steps `controller` through `sequence` from its reset state; FNV-1a of the output bits.
fn run_inputs(controller: &mut impl Controller, sequence: &[Signals]) -> u64 {
    controller.reset();
    sequence.iter().fold(FNV1A64_OFFSET, |hash, inputs| {
        fnv1a64_step(hash, controller.step(inputs).to_bits())
    })
}

/// Measures both back ends on `trees` (single thread).
pub fn measure(trees: &[Tree]) -> anyhow::Result<ControllerSpeed> {
    let sequence = input_sequence(0x5e_4b0);
    let steps = (trees.len() * sequence.len()) as f64;

    let start = Instant::now();
    let interp: Vec<u64> = trees
        .iter()
        .map(|t| run_inputs(&mut Interpreter::new(t), &sequence))
        .collect();
    let interp_s = start.elapsed().as_secs_f64();

    let refs: Vec<&Tree> = trees.iter().collect();
    let start = Instant::now();
    let batch = JitBatch::compile(&refs)?;
    let compile_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let jit: Vec<u64> = batch
        .functions()
        .map(|f| run_inputs(&mut f.controller(), &sequence))
        .collect();
    let jit_s = start.elapsed().as_secs_f64();

    Ok(ControllerSpeed {
        interp_steps_per_s: steps / interp_s,
        jit_steps_per_s: steps / jit_s,
        compile_us_per_tree: compile_s * 1e6 / trees.len().max(1) as f64,
        mismatches: interp.iter().zip(&jit).filter(|(a, b)| a != b).count(),
    })
}
