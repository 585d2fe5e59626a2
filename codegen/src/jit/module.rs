//! Building one Cranelift JIT module for a batch of functions.
//!
//! Every batch, single or pair, goes through [`compile_units`]: the limits
//! are checked before any memory is mapped, the target is configured, the
//! sine is imported, each function is lowered and defined with one shared
//! Cranelift context, and the finished module is handed to
//! [`native`](super::native), which owns its memory from then on.

use cranelift_codegen::ir::{AbiParam, Signature, UserFuncName, types};
use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::FunctionBuilderContext;
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{Linkage, Module, ModuleError, default_libcall_names};

use super::layout::{MAX_DELAY_SLOTS, OpenLoopSubtrees};
use super::lower;
use super::native;
use super::options::{JitError, JitOptLevel, JitOptions, JitRegalloc, SINGLE_PASS_MAX_NODES};
use crate::lang::ops;
use crate::lang::tree::Tree;

/// The symbol under which compiled code imports [`ops::sin_extern`].
const SIN_SYMBOL: &str = "servogp_sin_extern";

/// What one compiled function computes.
#[derive(Clone, Copy)]
pub(super) enum Unit<'t> {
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
pub(super) fn compile_units(
    units: &[Unit<'_>],
    open_loop: &[&Tree],
    options: &JitOptions,
    listing: bool,
    mut inspect: impl FnMut(usize, &cranelift_codegen::Context),
) -> Result<native::NativeCode, JitError> {
    // Reject oversized trees before any memory is mapped.
    check_limits(units, options)?;
    let regalloc = chosen_regalloc(units, options.regalloc);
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
    let signatures = Signatures::new(module);
    let sin_id = module
        .declare_function(SIN_SYMBOL, Linkage::Import, &signatures.sin)
        .map_err(link_error)?;

    // One Cranelift context and one builder context serve the whole batch.
    let mut ctx = module.make_context();
    ctx.set_disasm(listing);
    let mut builder_context = FunctionBuilderContext::new();
    let open_loop = OpenLoopSubtrees::new(open_loop);
    let mut functions = Vec::with_capacity(units.len());
    for (index, unit) in units.iter().enumerate() {
        let signature = match unit {
            Unit::Single(_) => &signatures.single,
            Unit::Pair(_) => &signatures.pair,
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

/// Rejects a unit over [`JitOptions::max_nodes`] nodes, or with more delay
/// slots than 32-bit offsets address.
fn check_limits(units: &[Unit<'_>], options: &JitOptions) -> Result<(), JitError> {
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
        let delay_limit = MAX_DELAY_SLOTS / unit.trees().len();
        if delays > delay_limit {
            return Err(JitError::TooManyDelays {
                index,
                delays,
                limit: delay_limit,
            });
        }
    }
    Ok(())
}

/// The register allocator for these units: [`JitRegalloc::Auto`] resolved
/// by the largest unit's size.
fn chosen_regalloc(units: &[Unit<'_>], regalloc: JitRegalloc) -> JitRegalloc {
    let largest = units
        .iter()
        .map(|u| u.trees().iter().map(|t| t.len()).sum::<usize>())
        .max()
        .unwrap_or(0);
    match regalloc {
        JitRegalloc::Auto if largest <= SINGLE_PASS_MAX_NODES => JitRegalloc::SinglePass,
        JitRegalloc::Auto => JitRegalloc::Backtracking,
        chosen => chosen,
    }
}

/// The signatures of a module's functions (see [`native`] for the ABIs).
struct Signatures {
    /// `fn(inputs, state) -> f64`.
    single: Signature,
    /// `fn(inputs, state, out, open_loop_row)`.
    pair: Signature,
    /// The imported sine, `fn(f64) -> f64`.
    sin: Signature,
}

impl Signatures {
    fn new(module: &JITModule) -> Signatures {
        let pointer = module.target_config().pointer_type();
        let mut single = module.make_signature();
        single.params.push(AbiParam::new(pointer));
        single.params.push(AbiParam::new(pointer));
        single.returns.push(AbiParam::new(types::F64));
        let mut pair = module.make_signature();
        for _ in 0..4 {
            pair.params.push(AbiParam::new(pointer));
        }
        let mut sin = module.make_signature();
        sin.params.push(AbiParam::new(types::F64));
        sin.returns.push(AbiParam::new(types::F64));
        Signatures { single, pair, sin }
    }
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
