//! What a compiled pair function executes per cycle, counted on its IR.
//!
//! The floor of a late generation's cost is the work of its compiled
//! controllers. Every node the lowering emits runs on every cycle (both
//! branches of `I` and the protected division are selects, not jumps), so
//! counting the Cranelift IR of each function, after sharing and open-loop
//! reads, counts what runs, and the longest latency-weighted chain through
//! its data dependencies bounds a cycle from below. `gp/examples/floor.rs`
//! prints both for a corpus (docs/perf.md).

use cranelift_codegen::entity::SecondaryMap;
use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{InstructionData, Opcode, Value};

use super::module::{Unit, compile_units};
use super::options::{JitError, JitOptions};
use crate::lang::tree::Tree;

/// Latencies, in any unit (cycles, ns), of each kind of operation, for the
/// dependency depth of [`Census::critical_path`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Latencies {
    /// `fadd`, `fsub`, `fmul`.
    pub arithmetic: f64,
    /// `fdiv`.
    pub division: f64,
    /// `fcmp` and the select after it (protected division, `I`).
    pub compare_select: f64,
    /// A call of the sine, arguments moved in and the result out.
    pub sine: f64,
    /// A load of an input, a delay slot or an open-loop value.
    pub load: f64,
}

/// The operations of one compiled function, by kind, and its depth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Census {
    /// `fadd`, `fsub`, `fmul`.
    pub arithmetic: usize,
    /// `fdiv` (each with a compare and a select).
    pub divisions: usize,
    /// `I` nodes (a compare and a select each).
    pub if_else: usize,
    /// Calls of the sine (a pair function calls once per lane that needs it).
    pub sine_calls: usize,
    /// Delay slots read and written (one load and one store each).
    pub delays: usize,
    /// Values read from the open-loop row.
    pub open_loop_reads: usize,
    /// Inputs loaded.
    pub inputs: usize,
    /// Lane moves around the calls and the row reads (extract, insert, splat).
    pub lane_moves: usize,
    /// The longest chain of dependent operations, weighted by the
    /// [`Latencies`] given (lane moves and bit casts count as free).
    pub critical_path: f64,
    /// The number of sine calls on that chain.
    pub sines_on_critical_path: usize,
}

/// The census of each pair's function as [`super::PairBatch::compile_reading_open_loop`]
/// compiles it with these `open_loop` subtrees.
pub fn census_pairs(
    pairs: &[[&Tree; 2]],
    open_loop: &[&Tree],
    latencies: &Latencies,
) -> Result<Vec<Census>, JitError> {
    let units: Vec<Unit<'_>> = pairs.iter().map(|&p| Unit::Pair(p)).collect();
    let mut censuses = vec![Census::default(); pairs.len()];
    compile_units(
        &units,
        open_loop,
        &JitOptions::default(),
        false,
        |i, ctx| {
            censuses[i] = count(&ctx.func, latencies);
        },
    )?;
    Ok(censuses)
}

/// Counts `func`'s instructions by kind and its latency-weighted depth.
fn count(func: &cranelift_codegen::ir::Function, latencies: &Latencies) -> Census {
    let mut census = Census::default();
    // Per value: depth at which it is ready, and the sines on that chain.
    let mut ready: SecondaryMap<Value, (f64, usize)> = SecondaryMap::new();
    let params = func
        .layout
        .entry_block()
        .map(|b| func.dfg.block_params(b).to_vec())
        .unwrap_or_default();
    for block in func.layout.blocks() {
        for inst in func.layout.block_insts(block) {
            let data = &func.dfg.insts[inst];
            let opcode = data.opcode();
            let (latency, sine) = match opcode {
                Opcode::Fadd | Opcode::Fsub | Opcode::Fmul => {
                    census.arithmetic += 1;
                    (latencies.arithmetic, 0)
                }
                Opcode::Fdiv => {
                    census.divisions += 1;
                    (latencies.division, 0)
                }
                Opcode::Fcmp => {
                    if let InstructionData::FloatCompare { cond, .. } = data
                        && *cond == FloatCC::GreaterThan
                    {
                        census.if_else += 1;
                    }
                    (latencies.compare_select / 2.0, 0)
                }
                Opcode::Select | Opcode::Bitselect => (latencies.compare_select / 2.0, 0),
                Opcode::Call => {
                    census.sine_calls += 1;
                    (latencies.sine, 1)
                }
                Opcode::Load => {
                    let base = func.dfg.inst_args(inst)[0];
                    match params.iter().position(|&p| p == base) {
                        Some(0) => census.inputs += 1,
                        Some(1) => census.delays += 1,
                        _ => census.open_loop_reads += 1,
                    }
                    (latencies.load, 0)
                }
                Opcode::Extractlane | Opcode::Insertlane | Opcode::Splat => {
                    census.lane_moves += 1;
                    (0.0, 0)
                }
                _ => (0.0, 0),
            };
            // A delay's load reads last cycle's state: it starts a chain.
            let (start, sines) = func
                .dfg
                .inst_args(inst)
                .iter()
                .filter(|_| opcode != Opcode::Load)
                .map(|&a| ready[a])
                .fold((0.0, 0), |m, r| if r.0 > m.0 { r } else { m });
            let done = (start + latency, sines + sine);
            if done.0 > census.critical_path {
                census.critical_path = done.0;
                census.sines_on_critical_path = done.1;
            }
            for &result in func.dfg.inst_results(inst) {
                ready[result] = done;
            }
        }
    }
    census
}
