//! Reading a controller from whatever names one: an s-expression, a `.sexp`
//! (or any text) file, an emitted `.rs` module, or a run directory (its
//! champion). The one reader behind the command line's `--expr`/`--run`
//! arguments and the configuration's `gp.seeds`.

use std::path::Path;

use codegen::Tree;

use crate::runs::run::{RunRecord, read_run};

/// A controller and the run it came from, when it came from a run directory.
#[derive(Debug)]
pub struct ReadController {
    pub tree: Tree,
    pub run: Option<RunRecord>,
}

/// Reads `spec`: an existing directory is a run directory (its `best.expr`),
/// an existing `.rs` file an emitted module, another existing file an
/// s-expression; any other text is parsed as an s-expression itself. The
/// error names the file or the expression and the position.
pub fn read_controller(spec: &str) -> Result<ReadController, String> {
    let path = Path::new(spec);
    if path.is_dir() {
        let run = read_run(path)?;
        let tree = codegen::parse(&run.best.expr)
            .map_err(|e| format!("{}: best.expr: {e}", path.display()))?;
        return Ok(ReadController {
            tree,
            run: Some(run),
        });
    }
    if path.is_file() {
        return Ok(ReadController {
            tree: tree_from_file(path)?,
            run: None,
        });
    }
    let tree = codegen::parse(spec).map_err(|e| {
        if spec.ends_with(".rs") || spec.ends_with(".sexp") || spec.contains('/') {
            format!("`{spec}` is not an existing file, nor an s-expression ({e})")
        } else {
            format!("`{spec}` as an s-expression: {e}")
        }
    })?;
    Ok(ReadController { tree, run: None })
}

/// The controller in `path`: an emitted module (`.rs`: `servogp export`,
/// `generated/src/*.rs`) or an s-expression; errors name the file and the position.
pub fn tree_from_file(path: &Path) -> Result<Tree, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        format!(
            "{}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.valid_up_to()
        )
    })?;
    if path.extension().is_some_and(|e| e == "rs") {
        return codegen::rust::read::read_module(text)
            .map(|module| module.tree)
            .map_err(|e| format!("{}: {e}", path.display()));
    }
    codegen::parse(text).map_err(|e| format!("{}: {e}", path.display()))
}
