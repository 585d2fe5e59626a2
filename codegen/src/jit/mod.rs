//! Native compilation of controller trees with Cranelift.
//!
//! The GP engine evaluates each new individual over 10 000 control cycles;
//! interpreting a 50-node tree costs ~5× more than running straight-line
//! machine code (PERF.md), so trees are compiled, one [`JitBatch`] (one
//! Cranelift JIT module) per batch of trees, e.g. one per generation, and
//! the code memory is freed when the batch is dropped.
//!
//! The compiled code is bit-identical to the reference
//! [`Interpreter`](crate::Interpreter), NaN payloads and delay state
//! included (see `lower.rs` for how). Each function has the signature
//!
//! ```text
//! extern "C" fn(inputs: *const f64 /* [r, c, p, v, a] */, state: *mut f64) -> f64
//! ```
//!
//! where `state[j]` is the delay slot of the `j`-th `U` node in prefix order,
//! the same numbering as the interpreter's. [`PairBatch`] compiles pairs of
//! trees into functions that step two closed loops at once (see there).
//! Callers never see these
//! pointers: [`CompiledFn`] borrows its batch and is `Send + Sync`, and each
//! [`JitController`] owns its state buffer, so a batch compiled on one thread
//! can be simulated from many (rayon) threads at once:
//!
//! ```
//! use codegen::jit::JitBatch;
//! use codegen::{Controller, Signals, parse};
//!
//! let trees = [parse("(+ (* 27 (- R P)) (U (S V)))").unwrap(), parse("(U R)").unwrap()];
//! let batch = JitBatch::compile(&trees.iter().collect::<Vec<_>>()).unwrap();
//! let mut controller = batch.function(1).controller();
//! let signals = Signals { r: 2.0, ..Signals::default() };
//! assert_eq!(controller.step(&signals), 0.0);
//! assert_eq!(controller.step(&signals), 2.0);
//! ```

mod lower;
mod native;

use std::fmt;

use cranelift_codegen::ir::{AbiParam, UserFuncName, types};
use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::FunctionBuilderContext;
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{Linkage, Module, ModuleError, default_libcall_names};

use crate::lang::controller::Controller;
use crate::lang::ops;
use crate::lang::tree::{Signals, Tree};

/// The symbol under which compiled code imports [`ops::sin_extern`].
const SIN_SYMBOL: &str = "servogp_sin_extern";

/// Why a batch could not be compiled.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JitError {
    /// Cranelift has no back end for the machine this process runs on.
    #[error("the host machine is not supported by Cranelift: {reason}")]
    UnsupportedHost { reason: String },
    /// Cranelift rejected a code-generation setting (a bug in [`JitOptions`] handling).
    #[error("invalid Cranelift setting: {message}")]
    Settings { message: String },
    /// Tree `index` of the batch has more nodes than [`JitOptions::max_nodes`].
    #[error("tree {index} of the batch has {nodes} nodes, more than the JIT limit of {limit}")]
    TreeTooLarge {
        index: usize,
        nodes: usize,
        limit: usize,
    },
    /// Tree `index` has more delay nodes than 32-bit state offsets can address.
    #[error(
        "tree {index} of the batch has {delays} delay nodes, more than the JIT limit of {limit}"
    )]
    TooManyDelays {
        index: usize,
        delays: usize,
        limit: usize,
    },
    /// More open-loop subtrees than 32-bit open-loop-row offsets can address
    /// (the message predates the name and stays as it is).
    #[error("{count} traced subtrees, more than the JIT limit of {limit}")]
    TooManyOpenLoopSubtrees { count: usize, limit: usize },
    /// Cranelift failed to compile tree `index` (e.g. the code is too large).
    #[error("Cranelift failed to compile tree {index} of the batch: {message}")]
    Compile { index: usize, message: String },
    /// Declaring functions or linking the finished module failed.
    #[error("Cranelift failed to link the batch: {message}")]
    Link { message: String },
}

/// How hard Cranelift optimizes. Neither level changes a result bit.
///
/// Measured on GP-like trees (mean 43 nodes, integer constants, 10 000
/// cycles each): both levels run equally fast within noise (10–14 ns per
/// evaluation without `sin`; with `sin` the libm call dominates), while
/// `Speed` compiles 40–60 % slower. A tree is compiled once per 10 000
/// cycles, so the default is `None`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum JitOptLevel {
    /// No mid-end optimization: fastest compilation.
    #[default]
    None,
    /// Cranelift's e-graph mid-end (GVN, constant folding of non-NaN
    /// results, dead-code elimination): slower compilation.
    Speed,
}

/// Cranelift's register allocator. None changes a result bit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum JitRegalloc {
    /// [`SinglePass`](JitRegalloc::SinglePass) when every tree of the batch
    /// has at most [`SINGLE_PASS_MAX_NODES`] nodes, else
    /// [`Backtracking`](JitRegalloc::Backtracking).
    #[default]
    Auto,
    /// regalloc2's backtracking allocator with range splitting: slower
    /// compilation, few spills, and spill slots are shared, so the stack
    /// frame stays small for any tree.
    Backtracking,
    /// regalloc2's single-pass allocator: compiles ~30–50 % faster, but gives
    /// every value live across a `sin` call its own 16-byte stack slot, so
    /// the frame grows with the tree (16 MB for a chain of 10^6 sines, more
    /// than a thread's stack).
    SinglePass,
}

/// The largest tree [`JitRegalloc::Auto`] compiles with the single-pass
/// allocator: its stack frame then stays below ~64 KiB.
pub const SINGLE_PASS_MAX_NODES: usize = 4096;

/// Settings for [`JitBatch::compile_with`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JitOptions {
    /// Optimization level; default [`JitOptLevel::None`] (chosen by measurement).
    pub opt_level: JitOptLevel,
    /// Register allocator; default [`JitRegalloc::Auto`].
    pub regalloc: JitRegalloc,
    /// Run Cranelift's IR verifier on every function (slower; on in debug builds).
    pub verify: bool,
    /// Largest tree, in nodes, that is compiled; larger trees are a
    /// [`JitError::TreeTooLarge`] instead of minutes of compilation and
    /// gigabytes of compiler memory. Default 2^20: a tree of 10^6 nodes
    /// compiles in 3–15 s and takes up to ~2.3 GB while compiling (a chain
    /// of 10^6 `sin` calls is the worst shape measured).
    pub max_nodes: usize,
}

impl Default for JitOptions {
    fn default() -> Self {
        JitOptions {
            opt_level: JitOptLevel::default(),
            regalloc: JitRegalloc::default(),
            verify: cfg!(debug_assertions),
            max_nodes: 1 << 20,
        }
    }
}

/// Native code for a batch of trees, in one Cranelift JIT module.
///
/// Dropping the batch frees the code; the borrow checker ensures no
/// [`CompiledFn`] or [`JitController`] outlives it.
pub struct JitBatch {
    code: native::NativeCode,
}

impl fmt::Debug for JitBatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("JitBatch")
            .field("functions", &self.len())
            .finish()
    }
}

impl JitBatch {
    /// Compiles `trees` with the default [`JitOptions`].
    pub fn compile(trees: &[&Tree]) -> Result<JitBatch, JitError> {
        Self::compile_with(trees, &JitOptions::default())
    }

    /// Compiles `trees`; function `i` of the batch is `trees[i]`.
    pub fn compile_with(trees: &[&Tree], options: &JitOptions) -> Result<JitBatch, JitError> {
        let units: Vec<Unit<'_>> = trees.iter().map(|&t| Unit::Single(t)).collect();
        let code = compile_units(&units, &[], options, false, |_, _| {})?;
        Ok(JitBatch { code })
    }

    /// Number of compiled functions.
    pub fn len(&self) -> usize {
        self.code.len()
    }

    /// True for a batch of no trees.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The compiled form of tree `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`, like slice indexing; see [`JitBatch::get`].
    pub fn function(&self, i: usize) -> CompiledFn<'_> {
        self.get(i).unwrap_or_else(|| {
            panic!(
                "JIT function index {i} out of range for a batch of {}",
                self.len()
            )
        })
    }

    /// The compiled form of tree `i`, or `None` if out of range.
    pub fn get(&self, i: usize) -> Option<CompiledFn<'_>> {
        self.code.entry(i).map(|entry| CompiledFn { entry })
    }

    /// All compiled functions in batch order.
    pub fn functions(&self) -> impl ExactSizeIterator<Item = CompiledFn<'_>> + '_ {
        (0..self.len()).map(|i| self.function(i))
    }
}

/// Compiles one tree into a batch of its own.
pub fn compile_one(tree: &Tree) -> Result<JitBatch, JitError> {
    JitBatch::compile(&[tree])
}

/// Compiles `tree` alone and returns Cranelift's listing of the machine code
/// (the lowered instructions after register allocation), e.g. to check that
/// no fused multiply-add is ever emitted.
pub fn disassemble(tree: &Tree, options: &JitOptions) -> Result<String, JitError> {
    listing(Unit::Single(tree), &[], options)
}

/// Like [`disassemble`], for the pair function of `trees` ([`PairBatch`]).
pub fn disassemble_pair(trees: [&Tree; 2], options: &JitOptions) -> Result<String, JitError> {
    listing(Unit::Pair(trees), &[], options)
}

/// Cranelift's listing of the machine code of one unit.
fn listing(unit: Unit<'_>, open_loop: &[&Tree], options: &JitOptions) -> Result<String, JitError> {
    let mut listing = String::new();
    compile_units(&[unit], open_loop, options, true, |_, ctx| {
        if let Some(text) = ctx.compiled_code().and_then(|c| c.vcode.as_ref()) {
            listing.push_str(text);
        }
    })?;
    Ok(listing)
}

/// A compiled controller function: a code pointer borrowed from its batch
/// and the number of delay slots it uses. Cheap to copy, `Send + Sync`.
#[derive(Clone, Copy)]
pub struct CompiledFn<'a> {
    entry: native::Entry<'a>,
}

impl fmt::Debug for CompiledFn<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CompiledFn")
            .field("delay_slots", &self.delay_slots())
            .finish()
    }
}

impl<'a> CompiledFn<'a> {
    /// Number of delay slots (`U` nodes) of the tree.
    pub fn delay_slots(&self) -> usize {
        self.entry.delay_slots()
    }

    /// A controller running this function with its own zeroed state.
    pub fn controller(&self) -> JitController<'a> {
        JitController {
            function: *self,
            state: vec![0.0; self.delay_slots()],
        }
    }

    /// Runs one control cycle with a caller-owned state buffer: returns the
    /// output and advances `state` (slot `j` = `j`-th `U` node in prefix order).
    ///
    /// # Panics
    /// If `state.len() != self.delay_slots()`.
    #[inline]
    pub fn eval(&self, inputs: &Signals, state: &mut [f64]) -> f64 {
        self.entry.call(&inputs.as_array(), state)
    }
}

/// A compiled controller with its own delay state; the JIT counterpart of
/// [`Interpreter`](crate::Interpreter).
#[derive(Clone)]
pub struct JitController<'a> {
    function: CompiledFn<'a>,
    state: Vec<f64>,
}

impl fmt::Debug for JitController<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("JitController")
            .field("state", &self.state)
            .finish()
    }
}

impl JitController<'_> {
    /// The delay state: slot `j` holds the last input of the `j`-th `U` node in prefix order.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// Number of delay slots.
    pub fn delay_slots(&self) -> usize {
        self.state.len()
    }
}

impl Controller for JitController<'_> {
    fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = 0.0);
    }

    #[inline]
    fn step(&mut self, inputs: &Signals) -> f64 {
        self.function.eval(inputs, &mut self.state)
    }
}

/// Native code for pairs of trees: each pair is one function that runs both
/// controllers at once, on two closed loops, with `f64x2` arithmetic.
///
/// This is the fitness evaluator's form: subtrees the two trees share are
/// computed once for both loops (GP trees of one generation share much of
/// their code), and every other operation costs what its scalar form costs.
/// Each loop's output is bit-identical to the [`Interpreter`](crate::Interpreter)
/// running its tree alone (the tests check this). The delay state is
/// internal: two values per `U` node of the pair, with a `U` subtree that
/// occurs twice using only the first one's slot.
///
/// Compiled with [`PairBatch::compile_reading_open_loop`], the functions do
/// not compute the given open-loop subtrees (see [`crate::open_loop`]) but
/// read their values for the cycle from an *open-loop row* passed to each step.
pub struct PairBatch {
    code: native::NativeCode,
    open_loop_len: usize,
}

impl fmt::Debug for PairBatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PairBatch")
            .field("pairs", &self.len())
            .finish()
    }
}

impl PairBatch {
    /// Compiles each pair of trees into one function, all in one module.
    /// The limits of [`JitOptions`] apply to a pair as a whole: an error's
    /// `index` is the pair's, and its node and delay counts are the pair's sums.
    pub fn compile(pairs: &[[&Tree; 2]]) -> Result<PairBatch, JitError> {
        PairBatch::compile_reading_open_loop(pairs, &[])
    }

    /// Like [`PairBatch::compile`], with every subtree identical to
    /// `open_loop[j]` read from entry j of the step's open-loop row instead
    /// of computed. `open_loop[j]` must read no signal but R (as
    /// [`crate::open_loop::open_loop_subtrees`] finds them), and the row of
    /// cycle k must hold
    /// [`crate::open_loop::open_loop_column`]`(open_loop[j], …)[k]` at j for
    /// the outputs to be the interpreter's.
    pub fn compile_reading_open_loop(
        pairs: &[[&Tree; 2]],
        open_loop: &[&Tree],
    ) -> Result<PairBatch, JitError> {
        let limit = lower::MAX_DELAY_SLOTS;
        if open_loop.len() > limit {
            return Err(JitError::TooManyOpenLoopSubtrees {
                count: open_loop.len(),
                limit,
            });
        }
        let units: Vec<Unit<'_>> = pairs.iter().map(|&p| Unit::Pair(p)).collect();
        let options = JitOptions::default();
        let code = compile_units(&units, open_loop, &options, false, |_, _| {})?;
        Ok(PairBatch {
            code,
            open_loop_len: open_loop.len(),
        })
    }

    /// Length of the open-loop row each step reads (0 unless compiled with
    /// open-loop subtrees).
    pub fn open_loop_count(&self) -> usize {
        self.open_loop_len
    }

    /// Number of compiled pairs.
    pub fn len(&self) -> usize {
        self.code.len()
    }

    /// True for a batch of no pairs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The controllers of pair `i` with zeroed state.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn controller(&self, i: usize) -> PairController<'_> {
        let entry = self.code.entry(i).unwrap_or_else(|| {
            panic!(
                "JIT pair index {i} out of range for a batch of {}",
                self.len()
            )
        });
        PairController {
            entry,
            state: vec![0.0; 2 * entry.delay_slots()],
        }
    }
}

/// The two controllers of one compiled pair, with their delay state.
#[derive(Clone)]
pub struct PairController<'a> {
    entry: native::Entry<'a>,
    state: Vec<f64>,
}

impl fmt::Debug for PairController<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PairController")
            .field("delay_slots", &self.entry.delay_slots())
            .finish()
    }
}

impl PairController<'_> {
    /// Back to cycle 0: every delay slot 0.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = 0.0);
    }

    /// One control cycle of both loops: `inputs[i]` are loop i's signals
    /// and `open_loop_row` the cycle's open-loop row (empty for a batch
    /// compiled without open-loop subtrees); returns `[first tree's output,
    /// second tree's output]`.
    ///
    /// # Panics
    /// If `open_loop_row` is shorter than the batch's [`PairBatch::open_loop_count`].
    #[inline]
    pub fn step(&mut self, inputs: [&Signals; 2], open_loop_row: &[f64]) -> [f64; 2] {
        let [x, y] = inputs.map(Signals::as_array);
        let mut interleaved = [0.0; 10];
        for s in 0..5 {
            interleaved[2 * s] = x[s];
            interleaved[2 * s + 1] = y[s];
        }
        self.entry
            .call_pair(&interleaved, &mut self.state, open_loop_row)
    }
}

/// What one compiled function computes.
#[derive(Clone, Copy)]
enum Unit<'t> {
    /// One tree, [`native::Abi::Single`].
    Single(&'t Tree),
    /// Two trees on two loops, [`native::Abi::Pair`].
    Pair([&'t Tree; 2]),
}

impl<'t> Unit<'t> {
    fn trees(&self) -> &[&'t Tree] {
        match self {
            Unit::Single(tree) => std::slice::from_ref(tree),
            Unit::Pair(trees) => trees,
        }
    }
}

/// Compiles one function per unit into one module, pair units reading
/// `open_loop` from their open-loop row, calling `inspect(i, ctx)` after function
/// `i` is compiled (while `ctx` still holds its compiled code, with its
/// listing if `listing`).
fn compile_units(
    units: &[Unit<'_>],
    open_loop: &[&Tree],
    options: &JitOptions,
    listing: bool,
    mut inspect: impl FnMut(usize, &cranelift_codegen::Context),
) -> Result<native::NativeCode, JitError> {
    // Reject oversized trees before any memory is mapped.
    let limit = options.max_nodes.min(u32::MAX as usize);
    for (index, unit) in units.iter().enumerate() {
        let nodes: usize = unit.trees().iter().map(|t| t.len()).sum();
        if nodes > limit {
            return Err(JitError::TreeTooLarge {
                index,
                nodes,
                limit,
            });
        }
        let delays: usize = unit.trees().iter().map(|t| t.delay_count()).sum();
        let delay_limit = lower::MAX_DELAY_SLOTS / unit.trees().len();
        if delays > delay_limit {
            return Err(JitError::TooManyDelays {
                index,
                delays,
                limit: delay_limit,
            });
        }
    }

    let largest = units
        .iter()
        .map(|u| u.trees().iter().map(|t| t.len()).sum::<usize>())
        .max()
        .unwrap_or(0);
    let regalloc = match options.regalloc {
        JitRegalloc::Auto if largest <= SINGLE_PASS_MAX_NODES => JitRegalloc::SinglePass,
        JitRegalloc::Auto => JitRegalloc::Backtracking,
        chosen => chosen,
    };
    let isa = host_isa(options.opt_level, regalloc, options.verify)?;
    let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
    builder.symbol(SIN_SYMBOL, ops::sin_extern as *const u8);
    // From here on, an early return drops `owned`, which frees the code memory.
    let mut owned = native::OwnedModule::new(JITModule::new(builder));
    let module = owned.module();
    let link_error = |e: ModuleError| JitError::Link {
        message: describe(&e),
    };

    let target = module.target_config();
    let pointer = target.pointer_type();
    let mut single_signature = module.make_signature();
    single_signature.params.push(AbiParam::new(pointer));
    single_signature.params.push(AbiParam::new(pointer));
    single_signature.returns.push(AbiParam::new(types::F64));
    let mut pair_signature = module.make_signature();
    for _ in 0..4 {
        pair_signature.params.push(AbiParam::new(pointer));
    }
    let mut sin_signature = module.make_signature();
    sin_signature.params.push(AbiParam::new(types::F64));
    sin_signature.returns.push(AbiParam::new(types::F64));
    let sin_id = module
        .declare_function(SIN_SYMBOL, Linkage::Import, &sin_signature)
        .map_err(link_error)?;

    // One Cranelift context and one builder context serve the whole batch.
    let mut ctx = module.make_context();
    ctx.set_disasm(listing);
    let mut builder_context = FunctionBuilderContext::new();
    let open_loop = lower::OpenLoopSubtrees::new(open_loop);
    let mut functions = Vec::with_capacity(units.len());
    for (index, unit) in units.iter().enumerate() {
        let signature = match unit {
            Unit::Single(_) => &single_signature,
            Unit::Pair(_) => &pair_signature,
        };
        let id = module
            .declare_anonymous_function(signature)
            .map_err(link_error)?;
        ctx.func.signature = signature.clone();
        ctx.func.name = UserFuncName::user(0, id.as_u32());
        let sin = module.declare_func_in_func(sin_id, &mut ctx.func);
        let abi = match *unit {
            Unit::Single(tree) => {
                lower::lower_tree(tree, &mut ctx.func, &mut builder_context, sin, target);
                native::Abi::Single
            }
            Unit::Pair(trees) => {
                lower::lower_pair(
                    trees,
                    &open_loop,
                    &mut ctx.func,
                    &mut builder_context,
                    sin,
                    target,
                );
                native::Abi::Pair {
                    open_loop: open_loop.len(),
                }
            }
        };
        module
            .define_function(id, &mut ctx)
            .map_err(|e| JitError::Compile {
                index,
                message: describe(&e),
            })?;
        inspect(index, &ctx);
        module.clear_context(&mut ctx);
        let delays = unit.trees().iter().map(|t| t.delay_count()).sum();
        functions.push((id, delays, abi));
    }
    owned.finalize(&functions).map_err(|e| link_error(*e))
}

/// The Cranelift target for this machine with these settings.
fn host_isa(
    opt_level: JitOptLevel,
    regalloc: JitRegalloc,
    verify: bool,
) -> Result<OwnedTargetIsa, JitError> {
    let settings_error = |e: settings::SetError| JitError::Settings {
        message: e.to_string(),
    };
    let mut flags = settings::builder();
    let opt_level = match opt_level {
        JitOptLevel::None => "none",
        JitOptLevel::Speed => "speed",
    };
    flags.set("opt_level", opt_level).map_err(settings_error)?;
    let verify = if verify { "true" } else { "false" };
    flags
        .set("enable_verifier", verify)
        .map_err(settings_error)?;
    // What cranelift-jit requires: absolute addresses, no PIC.
    flags
        .set("use_colocated_libcalls", "false")
        .map_err(settings_error)?;
    flags.set("is_pic", "false").map_err(settings_error)?;
    // A frame larger than a page is probed page by page, so it can never
    // jump over the stack guard page into other memory.
    flags
        .set("enable_probestack", "true")
        .map_err(settings_error)?;
    flags
        .set("probestack_strategy", "inline")
        .map_err(settings_error)?;
    let regalloc = match regalloc {
        JitRegalloc::Backtracking | JitRegalloc::Auto => "backtracking",
        JitRegalloc::SinglePass => "single_pass",
    };
    flags
        .set("regalloc_algorithm", regalloc)
        .map_err(settings_error)?;
    let isa_builder = cranelift_native::builder().map_err(|reason| JitError::UnsupportedHost {
        reason: reason.to_string(),
    })?;
    isa_builder
        .finish(settings::Flags::new(flags))
        .map_err(|e| JitError::Settings {
            message: e.to_string(),
        })
}

/// A module error with its cause chain (Cranelift's top-level messages are terse).
fn describe(error: &ModuleError) -> String {
    let mut message = error.to_string();
    let mut source = std::error::Error::source(error);
    while let Some(cause) = source {
        message.push_str(": ");
        message.push_str(&cause.to_string());
        source = cause.source();
    }
    message
}
