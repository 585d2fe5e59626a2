//! What a caller can choose about compilation, and what can go wrong.
//!
//! No option changes a result bit: they trade compile time against code
//! speed and bound the work one tree may cost.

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

/// Settings for [`JitBatch::compile_with`](super::JitBatch::compile_with).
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
