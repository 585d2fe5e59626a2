//! The controller back ends that evaluation can run: the reference
//! interpreter or the JIT (`--engine interp|jit` on the command line, and
//! `timing.engine` in `run.json`, which keep their names).

/// Which controller back end runs the trees.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// The reference: tree interpreter and scalar plant, one tree at a time, no cache.
    Interp,
    /// Cranelift-compiled trees, lockstep lane plant and the fitness cache (same J bit for bit).
    #[default]
    Jit,
}

impl Backend {
    /// The name used on the command line and in run files.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Interp => "interp",
            Backend::Jit => "jit",
        }
    }
}
