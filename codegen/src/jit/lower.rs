//! Translation of one controller tree, or of a pair of trees, into a
//! Cranelift function body.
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

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{FuncRef, Function, InstBuilder, MemFlagsData, Value, types};
use cranelift_codegen::isa::TargetFrontendConfig;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};

use crate::lang::tree::{Node, Signal, Tree, same_nodes};

/// Bytes per f64 slot in the input and state buffers.
const SLOT_BYTES: usize = std::mem::size_of::<f64>();

/// The largest number of delay slots (or open-loop-row entries) whose byte
/// offsets fit Cranelift's 32-bit load/store offsets.
pub(super) const MAX_DELAY_SLOTS: usize = i32::MAX as usize / SLOT_BYTES;

/// Maps keyed by [`Layout::hash`] values, which are already well mixed
/// (SplitMix64), so the key itself is the bucket hash.
type ByHash<V> = HashMap<u64, V, BuildHasherDefault<PreHashed>>;

/// The identity hasher of [`ByHash`].
#[derive(Default)]
struct PreHashed(u64);

impl Hasher for PreHashed {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        // Only `u64` keys are hashed; fold anything else in for completeness.
        for &b in bytes {
            self.0 = mix(self.0 ^ u64::from(b));
        }
    }
    fn write_u64(&mut self, n: u64) {
        self.0 = n;
    }
}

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
    /// Structural hash of each subtree (equal subtrees, equal hashes).
    hash: Vec<u64>,
    /// Whether each subtree holds a `U` node.
    has_delay: Vec<bool>,
    /// Whether each subtree holds an `S` node (a call) that is emitted.
    has_sin: Vec<bool>,
    /// The open-loop-row entry each node's subtree is read from, if any
    /// ([`COMPUTED`] otherwise).
    open_loop: Vec<u32>,
}

/// [`Layout::open_loop`] of a node computed in the function itself.
const COMPUTED: u32 = u32::MAX;

/// The open-loop subtrees a pair function reads from its open-loop row
/// instead of computing them: entry j is `trees[j]`, found by structural hash.
pub(super) struct OpenLoopSubtrees<'a> {
    trees: &'a [&'a Tree],
    by_hash: ByHash<Vec<u32>>,
}

impl<'a> OpenLoopSubtrees<'a> {
    /// None: everything is computed.
    pub(super) fn none() -> OpenLoopSubtrees<'static> {
        OpenLoopSubtrees {
            trees: &[],
            by_hash: ByHash::default(),
        }
    }

    pub(super) fn new(trees: &'a [&'a Tree]) -> OpenLoopSubtrees<'a> {
        let mut by_hash: ByHash<Vec<u32>> = ByHash::default();
        for (j, tree) in trees.iter().enumerate() {
            let hash = Layout::new(tree.nodes(), &OpenLoopSubtrees::none()).hash[0];
            by_hash.entry(hash).or_default().push(j as u32);
        }
        OpenLoopSubtrees { trees, by_hash }
    }

    /// Number of open-loop subtrees (the length of the row the function may read).
    pub(super) fn len(&self) -> usize {
        self.trees.len()
    }

    /// The entry identical to the subtree `nodes[range]` (structural hash `hash`), if any.
    fn find(&self, nodes: &[Node], range: std::ops::Range<usize>, hash: u64) -> Option<u32> {
        let subtree = &nodes[range];
        self.by_hash
            .get(&hash)?
            .iter()
            .copied()
            .find(|&j| same_nodes(self.trees[j as usize].nodes(), subtree))
    }
}

impl Layout {
    /// The layout of `nodes`; a subtree found in `open_loop` counts as a leaf
    /// that needs no register and calls nothing.
    fn new(nodes: &[Node], open_loop: &OpenLoopSubtrees<'_>) -> Layout {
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
        let mut hash = vec![0u64; n];
        let mut has_delay = vec![false; n];
        let mut has_sin = vec![false; n];
        let mut read_from_row = vec![COMPUTED; n];
        for i in (0..n).rev() {
            let arity = nodes[i].arity();
            let mut child_needs = [0u32; 3];
            let mut last_child = i as u32;
            let mut h = node_hash(&nodes[i]);
            let mut delay = matches!(nodes[i], Node::Delay);
            let mut sin = matches!(nodes[i], Node::Sin);
            for need_slot in child_needs.iter_mut().take(arity) {
                let child = finished.pop().expect("complete prefix tree");
                *need_slot = need[child as usize];
                last_child = child;
                h = mix(h ^ hash[child as usize]);
                delay |= has_delay[child as usize];
                sin |= has_sin[child as usize];
            }
            hash[i] = h;
            has_delay[i] = delay;
            end[i] = if arity == 0 {
                i as u32 + 1
            } else {
                end[last_child as usize]
            };
            if arity > 0 {
                read_from_row[i] = open_loop
                    .find(nodes, i..end[i] as usize, h)
                    .unwrap_or(COMPUTED);
            }
            has_sin[i] = sin && read_from_row[i] == COMPUTED;
            need[i] = match nodes[i] {
                // Constants, inputs and open-loop values occupy no register of their own.
                _ if read_from_row[i] != COMPUTED => 0,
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
        Layout {
            end,
            need,
            slot,
            hash,
            has_delay,
            has_sin,
            open_loop: read_from_row,
        }
    }

    /// Whether the subtrees at `a` and `b` are node for node the same (constants bitwise).
    fn same_subtree(&self, nodes: &[Node], a: usize, b: usize) -> bool {
        same_nodes(
            &nodes[a..self.end[a] as usize],
            &nodes[b..self.end[b] as usize],
        )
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

    /// The children of `node` in the order they are emitted: those holding a
    /// sine first (every value live across a call is spilled, as the ABI
    /// saves no float register, so calls go before their siblings' values
    /// exist), then higher need first, left to right among equals.
    fn emission_order(&self, node: usize, arity: usize) -> [u32; 3] {
        let mut order = self.children(node, arity).map(|c| c as u32);
        let key = |c: u32| (self.has_sin[c as usize], self.need[c as usize]);
        order[..arity].sort_by_key(|&c| std::cmp::Reverse(key(c)));
        order
    }
}

/// A node's own contribution to its subtree's hash.
fn node_hash(node: &Node) -> u64 {
    let word = match *node {
        Node::Const(c) => c.to_bits() ^ 0x9e37_79b9_7f4a_7c15,
        Node::Input(s) => 16 + s.index() as u64,
        ref op => Node::FUNCTIONS.iter().position(|o| o == op).unwrap_or(0) as u64,
    };
    mix(word)
}

/// A 64-bit finalizer (SplitMix64): spreads every input bit over the word.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// How many closed loops one compiled function serves.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Width {
    /// One tree on one loop: `f64` values, the public [`super::JitBatch`] ABI.
    Scalar,
    /// Two trees on two loops at once: `f64x2` values, lane `i` for loop `i`.
    Pair,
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
/// [`Width::Pair`]) into `func`.
fn lower_forest(
    trees: &[&Tree],
    open_loop: &OpenLoopSubtrees<'_>,
    width: Width,
    func: &mut Function,
    builder_context: &mut FunctionBuilderContext,
    sin: FuncRef,
    target: TargetFrontendConfig,
) {
    // The trees side by side in one prefix array: tree t starts at roots[t].
    let mut nodes: Vec<Node> = Vec::with_capacity(trees.iter().map(|t| t.len()).sum());
    let mut roots = Vec::with_capacity(trees.len());
    for tree in trees {
        roots.push(nodes.len());
        nodes.extend_from_slice(tree.nodes());
    }
    let nodes = &nodes[..];
    let layout = Layout::new(nodes, open_loop);
    let (value_type, bits_type, slot_bytes) = match width {
        Width::Scalar => (types::F64, types::I64, SLOT_BYTES),
        Width::Pair => (types::F64X2, types::I64X2, 2 * SLOT_BYTES),
    };

    let mut b = FunctionBuilder::new(func, builder_context);
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    b.seal_block(entry);
    let inputs_ptr = b.block_params(entry)[0];
    let state_ptr = b.block_params(entry)[1];
    let flags = MemFlagsData::trusted();
    let load = |b: &mut FunctionBuilder, base: Value, offset: i32| {
        let bits = b.ins().load(bits_type, flags, base, offset);
        b.ins().bitcast(value_type, MemFlagsData::new(), bits)
    };

    // An open-loop subtree's value: the scalar of this cycle's open-loop row, on both lanes.
    let open_loop_value = |b: &mut FunctionBuilder, i: usize| {
        let j = layout.open_loop[i];
        (j != COMPUTED).then(|| {
            let open_loop_ptr = b.block_params(entry)[3];
            let offset = (j as usize * SLOT_BYTES) as i32;
            let bits = b.ins().load(types::I64, flags, open_loop_ptr, offset);
            let x = b.ins().bitcast(types::F64, MemFlagsData::new(), bits);
            Operand::Value(b.ins().splat(types::F64X2, x))
        })
    };

    // Each used input is loaded once, at entry (a pair's inputs are
    // interleaved: signal s of loop i at index 2s + i).
    let mut input_values: [Option<Value>; 5] = [None; 5];
    for signal in signals_used(trees) {
        let offset = (signal.index() * slot_bytes) as i32;
        input_values[signal.index()] = Some(load(&mut b, inputs_ptr, offset));
    }

    // Constants are kept symbolic and materialized by each consumer.
    let materialize = |b: &mut FunctionBuilder, c: f64| match width {
        Width::Scalar => b.ins().f64const(c),
        Width::Pair => {
            let bytes: Vec<u8> = [c, c].iter().flat_map(|x| x.to_le_bytes()).collect();
            let handle = b.func.dfg.constants.insert(bytes.into());
            b.ins().vconst(types::F64X2, handle)
        }
    };
    // `if mask { x } else { y }`, lane by lane.
    let choose = |b: &mut FunctionBuilder, mask: Value, x: Value, y: Value| match width {
        Width::Scalar => b.ins().select(mask, x, y),
        Width::Pair => {
            let mask = b.ins().bitcast(types::F64X2, MemFlagsData::new(), mask);
            b.ins().bitselect(mask, x, y)
        }
    };

    // Which loops need each sine (bit t: tree t holds it), so that a sine
    // only one tree holds is computed on that lane alone.
    let sine_lanes = match width {
        Width::Scalar => Vec::new(),
        Width::Pair => sine_lanes(nodes, &layout, &roots),
    };

    let mut results: Vec<Operand> = vec![Operand::Const(0.0); nodes.len()];
    // Emitted operator subtrees by hash: a later identical one reuses the
    // value instead of computing it again (strict semantics make such a
    // subtree a pure function of this cycle's inputs and its own delays'
    // history, and the same operations on the same operands give the same
    // bits). A single tree shares only delay-free subtrees, so that its
    // state keeps the interpreter's one slot per `U`.
    let mut emitted: ByHash<Vec<u32>> = ByHash::default();
    let reusable =
        |i: usize| nodes[i].arity() > 0 && (width == Width::Pair || !layout.has_delay[i]);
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
    // Sets the value of subtree i without emitting it, if it can: that of an
    // identical subtree already emitted (where allowed), or its open-loop value.
    let known =
        |b: &mut FunctionBuilder, results: &mut [Operand], emitted: &ByHash<Vec<u32>>, i: usize| {
            let earlier = reusable(i)
                .then(|| find_emitted(emitted, &layout, nodes, i))
                .flatten();
            let value = match earlier {
                Some(m) => Some(results[m]),
                None => open_loop_value(b, i),
            };
            if let Some(value) = value {
                results[i] = value;
            }
            value.is_some()
        };
    for &root in &roots {
        if known(&mut b, &mut results, &emitted, root) {
            continue;
        }
        push(&mut stack, root as u32);
        while let Some(top) = stack.last_mut() {
            if top.next < top.arity {
                let child = top.order[top.next as usize];
                top.next += 1;
                if known(&mut b, &mut results, &emitted, child as usize) {
                    continue;
                }
                push(&mut stack, child);
                continue;
            }
            let node = top.node as usize;
            stack.pop();

            // Children in their natural (left-to-right) order.
            let [first, second, third] = layout.children(node, nodes[node].arity());
            let operand = |b: &mut FunctionBuilder, i: usize| match results[i] {
                Operand::Value(v) => v,
                Operand::Const(c) => materialize(b, c),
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
                            let zero = materialize(&mut b, 0.0);
                            let divisor_is_zero = b.ins().fcmp(FloatCC::Equal, y, zero);
                            choose(&mut b, divisor_is_zero, zero, quotient)
                        }
                    })
                }
                Node::If => {
                    // ops::if_positive: `if a > 0 { b } else { c }`, NaN gives c.
                    let condition = operand(&mut b, first);
                    let then_value = operand(&mut b, second);
                    let else_value = operand(&mut b, third);
                    let zero = materialize(&mut b, 0.0);
                    let positive = b.ins().fcmp(FloatCC::GreaterThan, condition, zero);
                    Operand::Value(choose(&mut b, positive, then_value, else_value))
                }
                Node::Sin => {
                    let x = operand(&mut b, first);
                    Operand::Value(match width {
                        Width::Scalar => call_sin(&mut b, sin, x),
                        // Lanes whose loop does not need the value get a
                        // copy of the other lane's (never used).
                        Width::Pair => match sine_lanes[node] {
                            0b01 | 0b10 => {
                                let lane = sine_lanes[node] >> 1;
                                let x = b.ins().extractlane(x, lane);
                                let y = call_sin(&mut b, sin, x);
                                b.ins().splat(types::F64X2, y)
                            }
                            _ => {
                                let x0 = b.ins().extractlane(x, 0);
                                let x1 = b.ins().extractlane(x, 1);
                                let y0 = call_sin(&mut b, sin, x0);
                                let y1 = call_sin(&mut b, sin, x1);
                                let y = b.ins().scalar_to_vector(types::F64X2, y0);
                                b.ins().insertlane(y, y1, 1)
                            }
                        },
                    })
                }
                Node::Delay => {
                    // Output the slot's old value, then store the child's value.
                    let offset = (layout.slot[node] as usize * slot_bytes) as i32;
                    let x = operand(&mut b, first);
                    let old = load(&mut b, state_ptr, offset);
                    b.ins().store(flags, x, state_ptr, offset);
                    Operand::Value(old)
                }
            };
            results[node] = result;
            if reusable(node) {
                emitted
                    .entry(layout.hash[node])
                    .or_default()
                    .push(node as u32);
            }
        }
    }

    match width {
        Width::Scalar => {
            let output = match results[roots[0]] {
                Operand::Value(v) => v,
                Operand::Const(c) => b.ins().f64const(c),
            };
            b.ins().return_(&[output]);
        }
        Width::Pair => {
            // Lane i of tree i's value goes to out[i].
            let out_ptr = b.block_params(entry)[2];
            for (lane, &root) in roots.iter().enumerate() {
                let value = match results[root] {
                    Operand::Value(v) => b.ins().extractlane(v, lane as u8),
                    Operand::Const(c) => b.ins().f64const(c),
                };
                b.ins()
                    .store(flags, value, out_ptr, (lane * SLOT_BYTES) as i32);
            }
            b.ins().return_(&[]);
        }
    }
    b.finalize(target);
}

/// For every `S` node of the forest, a bit per tree (bit t for the tree
/// rooted at `roots[t]`) that holds an identical sine; 0 for other nodes.
fn sine_lanes(nodes: &[Node], layout: &Layout, roots: &[usize]) -> Vec<u8> {
    // First occurrences of each distinct sine, and the trees holding it.
    let mut first_seen: ByHash<Vec<u32>> = ByHash::default();
    let mut class = vec![0usize; nodes.len()];
    let mut holders = vec![0u8; nodes.len()];
    let mut sines = Vec::new();
    for (t, &root) in roots.iter().enumerate() {
        let subtree = root..layout.end[root] as usize;
        for i in subtree.filter(|&i| matches!(nodes[i], Node::Sin)) {
            let first = find_emitted(&first_seen, layout, nodes, i).unwrap_or_else(|| {
                first_seen.entry(layout.hash[i]).or_default().push(i as u32);
                i
            });
            class[i] = first;
            holders[first] |= 1 << t;
            sines.push(i);
        }
    }
    let mut lanes = vec![0u8; nodes.len()];
    for i in sines {
        lanes[i] = holders[class[i]];
    }
    lanes
}

/// An emitted (or otherwise recorded) subtree identical to the one at `node`, if any.
fn find_emitted(
    emitted: &ByHash<Vec<u32>>,
    layout: &Layout,
    nodes: &[Node],
    node: usize,
) -> Option<usize> {
    emitted.get(&layout.hash[node]).and_then(|candidates| {
        candidates
            .iter()
            .map(|&m| m as usize)
            .find(|&m| layout.same_subtree(nodes, m, node))
    })
}

/// A call of the imported sine on `x`.
fn call_sin(b: &mut FunctionBuilder, sin: FuncRef, x: Value) -> Value {
    let call = b.ins().call(sin, &[x]);
    b.inst_results(call)[0]
}

/// The entry-block value of an input the tree reads.
fn input_value(values: &[Option<Value>; 5], signal: Signal) -> Value {
    values[signal.index()].expect("every signal the tree reads is loaded at entry")
}
