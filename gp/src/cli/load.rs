//! Reading a controller from whatever the user points at (an s-expression,
//! a `.sexp` file, a run directory, an emitted `.rs` module) through the
//! library's one reader, [`gp::runs::controller`], with labels and flag
//! names for the messages.

use std::path::Path;

use anyhow::Context;

use codegen::Tree;
use gp::runs::controller::{read_controller, tree_from_file};

/// A controller and a short label saying where it came from.
pub struct Loaded {
    pub tree: Tree,
    pub label: String,
}

/// Loads `spec`: an existing directory is a run directory, an existing
/// `.rs` file an emitted module, another existing file an s-expression; any
/// other text is parsed as an s-expression itself.
pub fn load(spec: &str) -> anyhow::Result<Loaded> {
    let read = read_controller(spec).map_err(anyhow::Error::msg)?;
    let label = match &read.run {
        Some(run) => format!("{} (run {} seed {})", spec, run.config.name, run.seed),
        None => spec.to_string(),
    };
    Ok(Loaded {
        tree: read.tree,
        label,
    })
}

/// Parses the controller given as `--expr SEXP` or `--expr-file FILE` (for
/// expressions longer than a command-line argument may be; a `.rs` file is
/// read as an emitted module); errors name the flag or the file and the position.
pub fn expr_or_file(expr: Option<&str>, file: Option<&Path>) -> anyhow::Result<Tree> {
    match (expr, file) {
        (Some(text), _) => codegen::parse(text).context("--expr"),
        (None, Some(path)) => tree_from_file(path).map_err(anyhow::Error::msg),
        (None, None) => {
            anyhow::bail!("give the controller with --expr SEXP, --expr-file FILE or --run DIR")
        }
    }
}
