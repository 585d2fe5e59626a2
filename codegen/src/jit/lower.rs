//! Translation of one controller tree, or of a pair of trees, into a
//! Cranelift function body.
//!
//! The generated code must be bit-identical to the reference interpreter, so
//! every node becomes exactly the operation the interpreter performs, with the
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
//! The walk is [`walk::walk`] (an explicit stack, no recursion), because
//! trees may be nested a million levels deep. Nodes are emitted in the order
//! [`Layout::emission_order`] gives rather than plain postfix: children
//! holding a sine first, then Sethi–Ullman order (the child needing more
//! registers first). Evaluation order is free under strict semantics (only
//! the delay slots have state, and each slot is read and written once, by
//! its own `U`), and this order keeps the number of live values logarithmic
//! in the tree size, so huge left-leaning trees do not drown the register
//! allocator in spills.
//!
//! A delay-free operator subtree identical (node for node, constants
//! bitwise) to one already emitted reuses its value: evolved trees repeat
//! subtrees, often around `sin`, the costliest node. Under strict semantics
//! such a subtree is a pure function of the cycle's inputs, so the result
//! bits cannot change; in a single tree's function, subtrees holding a `U`
//! are always emitted, since each `U` owns its (visible) delay slot.
//!
//! A pair function (`lower_pair`) runs two trees on two closed loops with
//! `f64x2` values, lane i for loop i: the two trees are lowered as one DAG,
//! sharing every repeated subtree, delays included. The vector operations
//! are the scalar ones lane by lane (same operand order, loads through
//! `i64x2`), so each lane keeps the interpreter's bits.

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{
    Block, FuncRef, Function, InstBuilder, MemFlagsData, Type, Value, types,
};
use cranelift_codegen::isa::TargetFrontendConfig;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};

use super::layout::{
    COMPUTED, Forest, Layout, OpenLoopSubtrees, SLOT_BYTES, SubtreeSet, sine_lanes,
};
use crate::lang::ops::Binary;
use crate::lang::tree::{Node, Signal, Tree};
use crate::lang::walk::{self, Visitor};

/// The value of an evaluated node: a constant is kept symbolic and only
/// materialized by its consumer, so leaves cost no live register.
#[derive(Clone, Copy)]
enum Operand {
    Const(f64),
    Value(Value),
}

/// How many closed loops one compiled function serves.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Width {
    /// One tree on one loop: `f64` values, the public [`super::JitBatch`] ABI.
    Scalar,
    /// Two trees on two loops at once: `f64x2` values, lane `i` for loop `i`.
    Pair,
}

impl Width {
    /// The type of a value, the integer type its bits are loaded as, and
    /// the bytes one input or delay slot takes.
    fn types(self) -> (Type, Type, usize) {
        match self {
            Width::Scalar => (types::F64, types::I64, SLOT_BYTES),
            Width::Pair => (types::F64X2, types::I64X2, 2 * SLOT_BYTES),
        }
    }
}

/// Builds the body of `func` (whose signature is already the controller
/// ABI) from `tree`. `sin` must be a reference to `ops::sin_extern` imported
/// into `func`; `target` describes the module's target.
///
/// Only delay-free subtrees are shared: the state buffer keeps one slot per
/// `U` node in prefix order, the interpreter's layout, which callers see.
pub(super) fn lower_tree(
    tree: &Tree,
    func: &mut Function,
    builder_context: &mut FunctionBuilderContext,
    sin: FuncRef,
    target: TargetFrontendConfig,
) {
    lower_forest(
        &[tree],
        &OpenLoopSubtrees::none(),
        Width::Scalar,
        func,
        builder_context,
        sin,
        target,
    );
}

/// Builds the body of a pair function ([`super::PairBatch`]'s ABI) computing both
/// trees, each on both lanes, as one expression DAG over `f64x2`: lane 0
/// of the output is the first tree's value for loop 0, lane 1 the second
/// tree's for loop 1.
///
/// Every subtree that occurs more than once in the pair is computed once,
/// delays included: under strict semantics two identical subtrees see the
/// same inputs from cycle 0 on, so their `U` nodes hold the same state and
/// the values are equal bit for bit. A subtree of only one tree is also
/// computed on the other lane, where its value is unused; that costs no
/// more than the scalar operation and has no effect, because a node's only
/// effect is on its own delay slot.
///
/// A subtree identical to entry j of `open_loop` is not computed: its value
/// for this cycle is `open_loop_row[j]` (the fourth parameter), the same on both
/// lanes.
pub(super) fn lower_pair(
    trees: [&Tree; 2],
    open_loop: &OpenLoopSubtrees<'_>,
    func: &mut Function,
    builder_context: &mut FunctionBuilderContext,
    sin: FuncRef,
    target: TargetFrontendConfig,
) {
    lower_forest(
        &trees,
        open_loop,
        Width::Pair,
        func,
        builder_context,
        sin,
        target,
    );
}

/// Signals read by any of `trees`, in canonical order.
fn signals_used(trees: &[&Tree]) -> Vec<Signal> {
    let mut used: Vec<Signal> = trees.iter().flat_map(|t| t.signals_used()).collect();
    used.sort();
    used.dedup();
    used
}

/// Lowers the trees of a forest (one for [`Width::Scalar`], two for
/// [`Width::Pair`]) into `func`: the entry block and the inputs, every
/// tree's subtrees in emission order, then the outputs.
fn lower_forest(
    trees: &[&Tree],
    open_loop: &OpenLoopSubtrees<'_>,
    width: Width,
    func: &mut Function,
    builder_context: &mut FunctionBuilderContext,
    sin: FuncRef,
    target: TargetFrontendConfig,
) {
    let forest = Forest::new(trees);
    let layout = Layout::new(&forest.nodes, open_loop);
    let mut lowering = Lowering::begin(&forest, &layout, width, func, builder_context, sin);
    lowering.load_inputs(trees);
    for &root in &forest.roots {
        walk::walk(&forest.nodes, root, &mut lowering);
    }
    lowering.finish(target);
}

/// The state of one function's lowering.
struct Lowering<'l> {
    b: FunctionBuilder<'l>,
    nodes: &'l [Node],
    roots: &'l [usize],
    layout: &'l Layout,
    width: Width,
    sin: FuncRef,
    entry: Block,
    flags: MemFlagsData,
    value_type: Type,
    bits_type: Type,
    slot_bytes: usize,
    /// The entry-block value of each input the forest reads.
    inputs: [Option<Value>; Signal::COUNT],
    /// Which loops need each sine (bit t: tree t holds it), so that a sine
    /// only one tree holds is computed on that lane alone (pairs only).
    sine_lanes: Vec<u8>,
    /// The value of every node emitted (or otherwise known) so far.
    results: Vec<Operand>,
    /// Emitted operator subtrees: a later identical one reuses the value
    /// instead of computing it again (strict semantics make such a subtree
    /// a pure function of this cycle's inputs and its own delays' history,
    /// and the same operations on the same operands give the same bits).
    emitted: SubtreeSet,
}

impl<'l> Lowering<'l> {
    /// The entry block, with the function's parameters.
    fn begin(
        forest: &'l Forest,
        layout: &'l Layout,
        width: Width,
        func: &'l mut Function,
        builder_context: &'l mut FunctionBuilderContext,
        sin: FuncRef,
    ) -> Lowering<'l> {
        let nodes = &forest.nodes[..];
        let (value_type, bits_type, slot_bytes) = width.types();
        let mut b = FunctionBuilder::new(func, builder_context);
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        b.seal_block(entry);
        let sine_lanes = match width {
            Width::Scalar => Vec::new(),
            Width::Pair => sine_lanes(nodes, layout, &forest.roots),
        };
        Lowering {
            b,
            nodes,
            roots: &forest.roots,
            layout,
            width,
            sin,
            entry,
            flags: MemFlagsData::trusted(),
            value_type,
            bits_type,
            slot_bytes,
            inputs: [None; Signal::COUNT],
            sine_lanes,
            results: vec![Operand::Const(0.0); nodes.len()],
            emitted: SubtreeSet::default(),
        }
    }

    /// Parameter `index` of the function.
    fn parameter(&self, index: usize) -> Value {
        self.b.block_params(self.entry)[index]
    }

    /// Loads each input the forest reads, once, at entry (a pair's inputs
    /// are interleaved: signal s of loop i at index 2s + i).
    fn load_inputs(&mut self, trees: &[&Tree]) {
        let inputs_ptr = self.parameter(0);
        for signal in signals_used(trees) {
            let offset = (signal.index() * self.slot_bytes) as i32;
            self.inputs[signal.index()] = Some(self.load(inputs_ptr, offset));
        }
    }

    /// A value loaded through its bit pattern (see the module docs).
    fn load(&mut self, base: Value, offset: i32) -> Value {
        let bits = self.b.ins().load(self.bits_type, self.flags, base, offset);
        self.b
            .ins()
            .bitcast(self.value_type, MemFlagsData::new(), bits)
    }

    /// A constant on every lane; constants are kept symbolic until a
    /// consumer needs them.
    fn materialize(&mut self, c: f64) -> Value {
        match self.width {
            Width::Scalar => self.b.ins().f64const(c),
            Width::Pair => {
                let bytes: Vec<u8> = [c, c].iter().flat_map(|x| x.to_le_bytes()).collect();
                let handle = self.b.func.dfg.constants.insert(bytes.into());
                self.b.ins().vconst(types::F64X2, handle)
            }
        }
    }

    /// `if mask { x } else { y }`, lane by lane.
    fn choose(&mut self, mask: Value, x: Value, y: Value) -> Value {
        match self.width {
            Width::Scalar => self.b.ins().select(mask, x, y),
            Width::Pair => {
                let mask = self
                    .b
                    .ins()
                    .bitcast(types::F64X2, MemFlagsData::new(), mask);
                self.b.ins().bitselect(mask, x, y)
            }
        }
    }

    /// The value of node `i`, a constant materialized here.
    fn operand(&mut self, i: usize) -> Value {
        match self.results[i] {
            Operand::Value(v) => v,
            Operand::Const(c) => self.materialize(c),
        }
    }

    /// Whether the value of subtree `i` may be shared with an identical
    /// one: an operator subtree, and in a single tree's function only a
    /// delay-free one, so that its state keeps the interpreter's one slot
    /// per `U`.
    fn reusable(&self, i: usize) -> bool {
        self.nodes[i].arity() > 0 && (self.width == Width::Pair || !self.layout.has_delay[i])
    }

    /// An open-loop subtree's value: the scalar of this cycle's open-loop
    /// row, on both lanes; `None` for a subtree computed here.
    fn open_loop_value(&mut self, i: usize) -> Option<Operand> {
        let j = self.layout.open_loop[i];
        (j != COMPUTED).then(|| {
            let open_loop_ptr = self.parameter(3);
            let offset = (j as usize * SLOT_BYTES) as i32;
            let bits = self
                .b
                .ins()
                .load(types::I64, self.flags, open_loop_ptr, offset);
            let x = self.b.ins().bitcast(types::F64, MemFlagsData::new(), bits);
            Operand::Value(self.b.ins().splat(types::F64X2, x))
        })
    }

    /// Sets the value of subtree `i` without emitting it, if it can: that of
    /// an identical subtree already emitted (where allowed), or its
    /// open-loop value.
    fn known(&mut self, i: usize) -> bool {
        let earlier = self
            .reusable(i)
            .then(|| self.emitted.find(self.layout, self.nodes, i))
            .flatten();
        let value = match earlier {
            Some(m) => Some(self.results[m]),
            None => self.open_loop_value(i),
        };
        if let Some(value) = value {
            self.results[i] = value;
        }
        value.is_some()
    }

    /// The operation of one node, on its children's values.
    fn emit_node(&mut self, node: usize) -> Operand {
        // Children in their natural (left-to-right) order.
        let [first, second, third] = self.layout.children(node, self.nodes[node].arity());
        match self.nodes[node] {
            Node::Const(c) => Operand::Const(c),
            Node::Input(s) => Operand::Value(self.input(s)),
            function @ (Node::Add | Node::Sub | Node::Mul | Node::Div) => {
                let op = Binary::of(function).expect("a binary node");
                let x = self.operand(first);
                let y = self.operand(second);
                Operand::Value(self.binary(op, x, y))
            }
            Node::If => {
                let condition = self.operand(first);
                let then_value = self.operand(second);
                let else_value = self.operand(third);
                Operand::Value(self.if_positive(condition, then_value, else_value))
            }
            Node::Sin => {
                let x = self.operand(first);
                Operand::Value(self.sine(node, x))
            }
            Node::Delay => Operand::Value(self.delay(node, first)),
        }
    }

    /// The entry-block value of an input the forest reads.
    fn input(&self, signal: Signal) -> Value {
        self.inputs[signal.index()].expect("every signal the tree reads is loaded at entry")
    }

    /// [`Binary::apply`] in Cranelift IR: the IEEE instruction, or the
    /// protected division.
    fn binary(&mut self, op: Binary, x: Value, y: Value) -> Value {
        match op {
            Binary::Add => self.b.ins().fadd(x, y),
            Binary::Sub => self.b.ins().fsub(x, y),
            Binary::Mul => self.b.ins().fmul(x, y),
            Binary::Div => self.protected_div(x, y),
        }
    }

    /// [`ops::div`](crate::lang::ops::div) in Cranelift IR:
    /// `if y == 0 { 0.0 } else { x / y }`, lane by lane.
    fn protected_div(&mut self, x: Value, y: Value) -> Value {
        let quotient = self.b.ins().fdiv(x, y);
        let zero = self.materialize(0.0);
        let divisor_is_zero = self.b.ins().fcmp(FloatCC::Equal, y, zero);
        self.choose(divisor_is_zero, zero, quotient)
    }

    /// [`ops::if_positive`](crate::lang::ops::if_positive) in Cranelift IR:
    /// `if a > 0 { b } else { c }`, a NaN condition giving `c`.
    fn if_positive(&mut self, condition: Value, then_value: Value, else_value: Value) -> Value {
        let zero = self.materialize(0.0);
        let positive = self.b.ins().fcmp(FloatCC::GreaterThan, condition, zero);
        self.choose(positive, then_value, else_value)
    }

    /// The sine of `x` for the `S` node `node`: a call per lane whose loop
    /// needs it; a lane whose loop does not gets a copy of the other lane's
    /// value (never used).
    fn sine(&mut self, node: usize, x: Value) -> Value {
        match self.width {
            Width::Scalar => self.call_sin(x),
            Width::Pair => match self.sine_lanes[node] {
                0b01 | 0b10 => {
                    let lane = self.sine_lanes[node] >> 1;
                    let x = self.b.ins().extractlane(x, lane);
                    let y = self.call_sin(x);
                    self.b.ins().splat(types::F64X2, y)
                }
                _ => {
                    let x0 = self.b.ins().extractlane(x, 0);
                    let x1 = self.b.ins().extractlane(x, 1);
                    let y0 = self.call_sin(x0);
                    let y1 = self.call_sin(x1);
                    let y = self.b.ins().scalar_to_vector(types::F64X2, y0);
                    self.b.ins().insertlane(y, y1, 1)
                }
            },
        }
    }

    /// A call of the imported sine on `x`.
    fn call_sin(&mut self, x: Value) -> Value {
        let call = self.b.ins().call(self.sin, &[x]);
        self.b.inst_results(call)[0]
    }

    /// The `U` node `node`: outputs its slot's old value, then stores the
    /// value of its child `child` in the slot.
    fn delay(&mut self, node: usize, child: usize) -> Value {
        let state_ptr = self.parameter(1);
        let offset = (self.layout.slot[node] as usize * self.slot_bytes) as i32;
        let x = self.operand(child);
        let old = self.load(state_ptr, offset);
        self.b.ins().store(self.flags, x, state_ptr, offset);
        old
    }

    /// Returns the output (a single tree's) or stores lane i of tree i's
    /// value in `out[i]` (a pair's), and finishes the function.
    fn finish(mut self, target: TargetFrontendConfig) {
        match self.width {
            Width::Scalar => {
                let output = match self.results[self.roots[0]] {
                    Operand::Value(v) => v,
                    Operand::Const(c) => self.b.ins().f64const(c),
                };
                self.b.ins().return_(&[output]);
            }
            Width::Pair => {
                let out_ptr = self.parameter(2);
                for (lane, &root) in self.roots.iter().enumerate() {
                    let value = match self.results[root] {
                        Operand::Value(v) => self.b.ins().extractlane(v, lane as u8),
                        Operand::Const(c) => self.b.ins().f64const(c),
                    };
                    self.b
                        .ins()
                        .store(self.flags, value, out_ptr, (lane * SLOT_BYTES) as i32);
                }
                self.b.ins().return_(&[]);
            }
        }
        self.b.finalize(target);
    }
}

/// The lowering walks each tree's subtrees in emission order, skipping those
/// whose value is known, and emits each node once its children are.
impl Visitor for Lowering<'_> {
    fn child_order(&self, node: usize, arity: usize) -> [u32; 3] {
        self.layout.emission_order(node, arity)
    }

    fn enter(&mut self, node: usize) -> bool {
        !self.known(node)
    }

    fn leave(&mut self, node: usize) {
        self.results[node] = self.emit_node(node);
        if self.reusable(node) {
            self.emitted.insert(self.layout, node);
        }
    }
}
