//! The one place where the JIT touches raw machine code.
//!
//! Everything `unsafe` in the JIT lives here: turning a finalized code
//! address into a function pointer, calling it, and unmapping the code when
//! the batch is dropped. The rest of the JIT is safe Rust on top of two
//! guarantees this file provides: an [`Entry`] borrows the [`NativeCode`] it
//! came from (so a function pointer cannot outlive its memory), and a call
//! always gets a state buffer of the length the code was compiled for.

use std::marker::PhantomData;
use std::sync::Mutex;

use cranelift_jit::JITModule;
use cranelift_module::{FuncId, ModuleError};

use crate::lang::tree::Signal;

/// The ABI of a compiled controller:
/// `extern "C" fn(inputs: *const f64 /* [r, c, p, v, a] */, state: *mut f64) -> f64`.
type RawFn = unsafe extern "C" fn(*const f64, *mut f64) -> f64;

/// The ABI of a compiled pair of controllers (`super::PairBatch`):
/// `extern "C" fn(inputs: *const f64 /* [r0, r1, c0, c1, …, a1] */, state: *mut f64, out: *mut f64, open_loop_row: *const f64)`.
type RawPairFn = unsafe extern "C" fn(*const f64, *mut f64, *mut f64, *const f64);

/// Which ABI a function was built with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Abi {
    /// [`RawFn`]: one controller; `delay_slots` f64 values of state.
    Single,
    /// [`RawPairFn`]: two controllers; `delay_slots` pairs of f64 values of
    /// state; reads at most `open_loop` values of its open-loop row.
    Pair { open_loop: usize },
}

/// A function's code, typed by its ABI.
#[derive(Clone, Copy)]
enum RawCode {
    Single(RawFn),
    Pair(RawPairFn),
}

/// A code address with the number of delay slots its function reads and
/// writes and the length of the open-loop row it may read.
#[derive(Clone, Copy)]
struct RawEntry {
    code: RawCode,
    delay_slots: usize,
    open_loop_slots: usize,
}

/// A JIT module that frees its memory when dropped.
///
/// Code addresses are only taken out of it by [`OwnedModule::finalize`],
/// whose result borrows it; so when it is dropped no function pointer into
/// it can be live, and freeing is sound. (A plain `JITModule` leaks its
/// code memory on drop.)
pub(super) struct OwnedModule {
    /// Always `Some` until `drop` takes it.
    module: Option<JITModule>,
}

impl OwnedModule {
    pub(super) fn new(module: JITModule) -> OwnedModule {
        OwnedModule {
            module: Some(module),
        }
    }

    /// The module, for declaring and defining functions.
    pub(super) fn module(&mut self) -> &mut JITModule {
        self.module.as_mut().expect("module present until drop")
    }

    /// Finalizes the module and takes the entry points of `functions`,
    /// given as (function id, delay slots) in batch order.
    ///
    /// Every function in `functions`, given with its ABI, must have been
    /// defined by `super::lower::lower_tree` ([`Abi::Single`]: the [`RawFn`]
    /// signature, accessing exactly `delay_slots` f64 values of its state
    /// argument) or `super::lower::lower_pair` ([`Abi::Pair`]: the
    /// [`RawPairFn`] signature, accessing `2 · delay_slots` state values,
    /// two outputs and at most `open_loop` values of its open-loop row), in the host's default calling convention. On error the
    /// memory is freed.
    pub(super) fn finalize(
        mut self,
        functions: &[(FuncId, usize, Abi)],
    ) -> Result<NativeCode, Box<ModuleError>> {
        let module = self.module();
        module.finalize_definitions().map_err(Box::new)?;
        let entries = functions
            .iter()
            .map(|&(id, delay_slots, abi)| {
                let address = module.get_finalized_function(id);
                // SAFETY: `address` is the start of finalized (executable)
                // code that the lowering built with exactly the signature of
                // `abi` in the default (System V / C) calling convention.
                let code = unsafe {
                    match abi {
                        Abi::Single => {
                            RawCode::Single(std::mem::transmute::<*const u8, RawFn>(address))
                        }
                        Abi::Pair { .. } => {
                            RawCode::Pair(std::mem::transmute::<*const u8, RawPairFn>(address))
                        }
                    }
                };
                let open_loop_slots = match abi {
                    Abi::Single => 0,
                    Abi::Pair { open_loop } => open_loop,
                };
                RawEntry {
                    code,
                    delay_slots,
                    open_loop_slots,
                }
            })
            .collect();
        Ok(NativeCode {
            owner: Mutex::new(self),
            entries,
        })
    }
}

impl Drop for OwnedModule {
    fn drop(&mut self) {
        if let Some(module) = self.module.take() {
            // SAFETY: entry points only exist inside a `NativeCode` that owns
            // `self`, and every `Entry` borrows that `NativeCode`; so none is
            // left, no call is running and none can start.
            unsafe { module.free_memory() };
        }
    }
}

/// The finalized machine code of one batch.
///
/// The module sits in a `Mutex` only so that `NativeCode` is `Sync`
/// (`JITModule` is `Send` but not `Sync`): the lock is never taken, because
/// nothing touches the module after finalization except its drop. Shared
/// references only read the entry table.
pub(super) struct NativeCode {
    #[allow(dead_code, reason = "owned for its Drop, which frees the code memory")]
    owner: Mutex<OwnedModule>,
    entries: Vec<RawEntry>,
}

impl NativeCode {
    /// Number of functions.
    pub(super) fn len(&self) -> usize {
        self.entries.len()
    }

    /// The entry point of function `index`, borrowing the code; `None` if out of range.
    pub(super) fn entry(&self, index: usize) -> Option<Entry<'_>> {
        self.entries.get(index).map(|&raw| Entry {
            raw,
            _code: PhantomData,
        })
    }
}

/// A callable compiled controller, valid while its [`NativeCode`] lives.
///
/// `Send + Sync`: the code is reentrant (it only touches the buffers passed
/// in and calls the thread-safe `sin_extern`), so any number of threads may
/// call it at once, each with its own state buffer.
#[derive(Clone, Copy)]
pub(super) struct Entry<'a> {
    raw: RawEntry,
    _code: PhantomData<&'a NativeCode>,
}

impl Entry<'_> {
    /// Number of delay slots the function reads and writes.
    #[inline]
    pub(super) fn delay_slots(&self) -> usize {
        self.raw.delay_slots
    }

    /// Runs one control cycle: returns the output and advances `state`.
    ///
    /// Panics if `state` does not hold exactly [`Self::delay_slots`] values
    /// (a programming error: callers size the buffer from `delay_slots`).
    /// Panics also if the function was built for the pair ABI.
    #[inline]
    pub(super) fn call(&self, inputs: &[f64; Signal::COUNT], state: &mut [f64]) -> f64 {
        assert_eq!(
            state.len(),
            self.raw.delay_slots,
            "JIT state buffer has the wrong length"
        );
        let RawCode::Single(code) = self.raw.code else {
            panic!("a pair function called as a single controller");
        };
        // SAFETY: the code is alive for `'a` (the borrow of `NativeCode`);
        // it reads the `Signal::COUNT` inputs and reads/writes exactly `delay_slots`
        // values of `state`, whose lengths were just checked.
        unsafe { code(inputs.as_ptr(), state.as_mut_ptr()) }
    }

    /// Runs one control cycle of a pair function: `inputs` interleaved
    /// (signal s of loop i at `2s + i`), `state` two values per delay slot,
    /// `open_loop_row` this cycle's open-loop row; returns the two outputs.
    ///
    /// Panics if `state` does not hold exactly `2 ·` [`Self::delay_slots`]
    /// values, if `open_loop_row` is shorter than the row the function was
    /// compiled for, or if the function was built for the single ABI.
    #[inline]
    pub(super) fn call_pair(
        &self,
        inputs: &[f64; 2 * Signal::COUNT],
        state: &mut [f64],
        open_loop_row: &[f64],
    ) -> [f64; 2] {
        assert_eq!(
            state.len(),
            2 * self.raw.delay_slots,
            "JIT pair state buffer has the wrong length"
        );
        // The message keeps its original wording, like every message.
        assert!(
            open_loop_row.len() >= self.raw.open_loop_slots,
            "JIT pair trace row holds {} values, the function reads {}",
            open_loop_row.len(),
            self.raw.open_loop_slots
        );
        let RawCode::Pair(code) = self.raw.code else {
            panic!("a single controller called as a pair function");
        };
        let mut out = [0.0; 2];
        // SAFETY: the code is alive for `'a`; it reads the `2 · Signal::COUNT` inputs,
        // reads/writes exactly `2 · delay_slots` values of `state` and reads
        // at most `open_loop_slots` of `open_loop_row`, whose lengths were just
        // checked, and writes the 2 outputs.
        unsafe {
            code(
                inputs.as_ptr(),
                state.as_mut_ptr(),
                out.as_mut_ptr(),
                open_loop_row.as_ptr(),
            )
        };
        out
    }
}
