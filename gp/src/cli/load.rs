//! Reading a controller from whatever the user points at: an s-expression,
//! a `.sexp` file, a run directory, or an emitted `.rs` module.

use std::path::Path;

use anyhow::Context;

use codegen::Tree;

/// A controller and a short label saying where it came from.
pub struct Loaded {
    pub tree: Tree,
    pub label: String,
}

/// Loads `spec`: an existing directory is a run directory, an existing
/// `.rs` file an emitted module, another existing file an s-expression; any
/// other text is parsed as an s-expression itself.
pub fn load(spec: &str) -> anyhow::Result<Loaded> {
    let path = Path::new(spec);
    if path.is_dir() {
        let run = gp::runs::run::read_run(path).map_err(anyhow::Error::msg)?;
        let tree = codegen::parse(&run.best.expr)
            .with_context(|| format!("{}: best.expr", path.display()))?;
        return Ok(Loaded {
            tree,
            label: format!("{} (run {} seed {})", spec, run.config.name, run.seed),
        });
    }
    if path.is_file() {
        return Ok(Loaded {
            tree: tree_from_file(path)?,
            label: spec.to_string(),
        });
    }
    let tree = codegen::parse(spec).with_context(|| {
        if spec.ends_with(".rs") || spec.ends_with(".sexp") || spec.contains('/') {
            format!("`{spec}` is not an existing file, nor an s-expression")
        } else {
            format!("`{spec}` as an s-expression")
        }
    })?;
    Ok(Loaded {
        tree,
        label: spec.to_string(),
    })
}

/// Parses the controller given as `--expr SEXP` or `--expr-file FILE` (for
/// expressions longer than a command-line argument may be; a `.rs` file is
/// read as an emitted module); errors name the flag or the file and the position.
pub fn expr_or_file(expr: Option<&str>, file: Option<&Path>) -> anyhow::Result<Tree> {
    match (expr, file) {
        (Some(text), _) => codegen::parse(text).context("--expr"),
        (None, Some(path)) => tree_from_file(path),
        (None, None) => anyhow::bail!("give the controller with --expr SEXP or --expr-file FILE"),
    }
}

/// The controller in `path`: an emitted module (`.rs`: `servogp export`,
/// `generated/src/*.rs`) or an s-expression; errors name the file and the position.
fn tree_from_file(path: &Path) -> anyhow::Result<Tree> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        anyhow::anyhow!(
            "{}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.valid_up_to()
        )
    })?;
    if path.extension().is_some_and(|e| e == "rs") {
        return Ok(codegen::rust::read::read_module(text)
            .with_context(|| path.display().to_string())?
            .tree);
    }
    codegen::parse(text).with_context(|| path.display().to_string())
}
