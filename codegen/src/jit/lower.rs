//! Translation of one controller tree into a Cranelift function body.
//!
//! The generated code must be bit-identical to the reference interpreter, so
//! every node becomes exactly the operation `interp.rs` performs, with the
//! same operand order: `x op y` with the first child as `x`. Two details keep
//! it that way:
//!
//! - Inputs and delay slots are loaded as `i64` and bit-cast to `f64`. A
//!   plain `f64` load feeding the *left* operand of `fadd`/`fmul` would be
//!   folded into the instruction by the x64 backend with the operands
//!   swapped, and x86 propagates the NaN of the first operand when both are
//!   NaN: `(+ R P)` with two different NaNs would then differ from the
//!   interpreter.
//! - Cranelift never fuses `fmul` + `fadd` into an `fma`, and its constant
//!   folding skips every operation whose result is a NaN, so neither
//!   optimization level changes bits (the tests check both).
//!
//! The walk is iterative (explicit stacks, no recursion), because trees may
//! be nested a million levels deep. Nodes are emitted in Sethi–Ullman order
//! (the child needing more registers first) rather than plain postfix:
//! evaluation order is free under strict semantics (only the delay slots
//! have state, and each slot is read and written once, by its own `U`), and
//! it keeps the number of live values logarithmic in the tree size, so huge
//! left-leaning trees do not drown the register allocator in spills.

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{FuncRef, Function, InstBuilder, MemFlagsData, Value, types};
use cranelift_codegen::isa::TargetFrontendConfig;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};

use crate::tree::{Node, Signal, Tree};

/// Bytes per f64 slot in the input and state buffers.
const SLOT_BYTES: usize = std::mem::size_of::<f64>();

/// The largest number of delay slots whose byte offsets fit Cranelift's
/// 32-bit load/store offsets.
pub(super) const MAX_DELAY_SLOTS: usize = i32::MAX as usize / SLOT_BYTES;

/// The value of an evaluated node: a constant is kept symbolic and only
/// materialized by its consumer, so leaves cost no live register.
#[derive(Clone, Copy)]
enum Operand {
    Const(f64),
    Value(Value),
}

/// A node whose children are being emitted, in the order chosen for them.
struct Frame {
    node: u32,
    order: [u32; 3],
    arity: u8,
    next: u8,
}

/// Per-node facts the emitter needs, computed in one reverse pass.
struct Layout {
    /// One past the last node of each node's subtree.
    end: Vec<u32>,
    /// Sethi–Ullman register need of each subtree.
    need: Vec<u32>,
    /// Delay slot of each `U` node (prefix order of the `U` nodes); unused elsewhere.
    slot: Vec<u32>,
}

impl Layout {
    fn new(nodes: &[Node]) -> Layout {
        let n = nodes.len();
        let mut end = vec![0u32; n];
        let mut need = vec![0u32; n];
        let mut slot = vec![0u32; n];
        let mut delays = 0u32;
        for (i, node) in nodes.iter().enumerate() {
            if matches!(node, Node::Delay) {
                slot[i] = delays;
                delays += 1;
            }
        }
        // Reverse prefix order visits children before parents; the stack
        // holds the roots of finished subtrees, the first child on top.
        let mut finished: Vec<u32> = Vec::new();
        for i in (0..n).rev() {
            let arity = nodes[i].arity();
            let mut child_needs = [0u32; 3];
            let mut last_child = i as u32;
            for need_slot in child_needs.iter_mut().take(arity) {
                let child = finished.pop().expect("complete prefix tree");
                *need_slot = need[child as usize];
                last_child = child;
            }
            end[i] = if arity == 0 {
                i as u32 + 1
            } else {
                end[last_child as usize]
            };
            need[i] = match nodes[i] {
                // Constants and inputs occupy no register of their own.
                Node::Const(_) | Node::Input(_) => 0,
                _ => {
                    let needs = &mut child_needs[..arity];
                    needs.sort_unstable_by(|a, b| b.cmp(a));
                    let children = needs
                        .iter()
                        .enumerate()
                        .map(|(k, &d)| d + k as u32)
                        .max()
                        .unwrap_or(0);
                    children.max(1)
                }
            };
            finished.push(i as u32);
        }
        Layout { end, need, slot }
    }

    /// The children of `node`, left to right (unused entries are 0).
    fn children(&self, node: usize, arity: usize) -> [usize; 3] {
        let mut children = [0usize; 3];
        let mut at = node + 1;
        for child in children.iter_mut().take(arity) {
            *child = at;
            at = self.end[at] as usize;
        }
        children
    }

    /// The children of `node` in the order they are emitted: higher need
    /// first, left to right among equals.
    fn emission_order(&self, node: usize, arity: usize) -> [u32; 3] {
        let mut order = self.children(node, arity).map(|c| c as u32);
        order[..arity].sort_by(|&a, &b| self.need[b as usize].cmp(&self.need[a as usize]));
        order
    }
}

/// Builds the body of `func` (whose signature is already the controller
/// ABI) from `tree`. `sin` must be a reference to `ops::sin_extern` imported
/// into `func`; `target` describes the module's target.
pub(super) fn lower_tree(
    tree: &Tree,
    func: &mut Function,
    builder_context: &mut FunctionBuilderContext,
    sin: FuncRef,
    target: TargetFrontendConfig,
) {
    let nodes = tree.nodes();
    let layout = Layout::new(nodes);

    let mut b = FunctionBuilder::new(func, builder_context);
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    b.seal_block(entry);
    let inputs_ptr = b.block_params(entry)[0];
    let state_ptr = b.block_params(entry)[1];
    let flags = MemFlagsData::trusted();

    // Each used input is loaded once, at entry.
    let mut input_values: [Option<Value>; 5] = [None; 5];
    for signal in tree.signals_used() {
        let offset = (signal.index() * SLOT_BYTES) as i32;
        let bits = b.ins().load(types::I64, flags, inputs_ptr, offset);
        input_values[signal.index()] = Some(b.ins().bitcast(types::F64, MemFlagsData::new(), bits));
    }

    let mut results: Vec<Operand> = vec![Operand::Const(0.0); nodes.len()];
    let mut stack: Vec<Frame> = Vec::new();
    let push = |stack: &mut Vec<Frame>, node: u32| {
        let arity = nodes[node as usize].arity();
        stack.push(Frame {
            node,
            order: layout.emission_order(node as usize, arity),
            arity: arity as u8,
            next: 0,
        });
    };
    push(&mut stack, 0);
    while let Some(top) = stack.last_mut() {
        if top.next < top.arity {
            let child = top.order[top.next as usize];
            top.next += 1;
            push(&mut stack, child);
            continue;
        }
        let node = top.node as usize;
        stack.pop();

        // Children in their natural (left-to-right) order.
        let [first, second, third] = layout.children(node, nodes[node].arity());
        let operand = |b: &mut FunctionBuilder, i: usize| match results[i] {
            Operand::Value(v) => v,
            Operand::Const(c) => b.ins().f64const(c),
        };
        let result = match nodes[node] {
            Node::Const(c) => Operand::Const(c),
            Node::Input(s) => Operand::Value(input_value(&input_values, s)),
            Node::Add | Node::Sub | Node::Mul | Node::Div => {
                let x = operand(&mut b, first);
                let y = operand(&mut b, second);
                Operand::Value(match nodes[node] {
                    Node::Add => b.ins().fadd(x, y),
                    Node::Sub => b.ins().fsub(x, y),
                    Node::Mul => b.ins().fmul(x, y),
                    _ => {
                        // ops::div: `if y == 0 { 0.0 } else { x / y }`.
                        let quotient = b.ins().fdiv(x, y);
                        let zero = b.ins().f64const(0.0);
                        let divisor_is_zero = b.ins().fcmp(FloatCC::Equal, y, zero);
                        b.ins().select(divisor_is_zero, zero, quotient)
                    }
                })
            }
            Node::If => {
                // ops::if_positive: `if a > 0 { b } else { c }`, NaN gives c.
                let condition = operand(&mut b, first);
                let then_value = operand(&mut b, second);
                let else_value = operand(&mut b, third);
                let zero = b.ins().f64const(0.0);
                let positive = b.ins().fcmp(FloatCC::GreaterThan, condition, zero);
                Operand::Value(b.ins().select(positive, then_value, else_value))
            }
            Node::Sin => {
                let x = operand(&mut b, first);
                let call = b.ins().call(sin, &[x]);
                Operand::Value(b.inst_results(call)[0])
            }
            Node::Delay => {
                // Output the slot's old value, then store the child's value.
                let offset = (layout.slot[node] as usize * SLOT_BYTES) as i32;
                let x = operand(&mut b, first);
                let bits = b.ins().load(types::I64, flags, state_ptr, offset);
                let old = b.ins().bitcast(types::F64, MemFlagsData::new(), bits);
                b.ins().store(flags, x, state_ptr, offset);
                Operand::Value(old)
            }
        };
        results[node] = result;
    }

    let output = match results[0] {
        Operand::Value(v) => v,
        Operand::Const(c) => b.ins().f64const(c),
    };
    b.ins().return_(&[output]);
    b.finalize(target);
}

/// The entry-block value of an input the tree reads.
fn input_value(values: &[Option<Value>; 5], signal: Signal) -> Value {
    values[signal.index()].expect("every signal the tree reads is loaded at entry")
}
