//! `servogp export`: a controller as a standalone Rust module.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use codegen::emit::{EmitOptions, Provenance, emit};
use gp::params::PlantParams;

use super::load::load;

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The controller as an s-expression.
    #[arg(
        long,
        value_name = "SEXP",
        conflicts_with = "run",
        required_unless_present_any = ["run", "expr_file"]
    )]
    expr: Option<String>,
    /// Read the controller's s-expression from FILE (for trees too long for a command line).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["expr", "run"])]
    expr_file: Option<PathBuf>,
    /// A run directory: exports its champion with the run's provenance and control limits.
    #[arg(long, value_name = "DIR")]
    run: Option<PathBuf>,
    /// The controller's name (letters, digits, `_`), recorded in the module.
    #[arg(long)]
    name: String,
    /// The output file.
    #[arg(short, long, value_name = "FILE.rs")]
    output: PathBuf,
    /// Do not write: exit 1 if FILE.rs differs from what would be written.
    #[arg(long)]
    check: bool,
}

pub fn run(a: ExportArgs) -> anyhow::Result<ExitCode> {
    let (tree, record) = match &a.run {
        Some(dir) => {
            anyhow::ensure!(
                dir.is_dir(),
                "--run {}: not a run directory (no such directory)",
                dir.display()
            );
            let loaded = load(&dir.display().to_string())?;
            (loaded.tree, loaded.run)
        }
        None => (
            super::load::expr_or_file(a.expr.as_deref(), a.expr_file.as_deref())?,
            None,
        ),
    };
    let plant = record
        .as_ref()
        .map(|r| r.config.servo.plant.clone())
        .unwrap_or_default();
    let text = module_text(&tree, &a.name, &plant, record.as_ref())?;
    if a.check {
        let current = std::fs::read_to_string(&a.output).unwrap_or_default();
        if current == text {
            println!("{} is up to date", a.output.display());
            return Ok(ExitCode::SUCCESS);
        }
        eprintln!(
            "{} is stale: run the same command without --check to regenerate it",
            a.output.display()
        );
        return Ok(ExitCode::from(1));
    }
    gp::atomic_file::write_atomic(&a.output, text.as_bytes())?;
    println!("wrote {}", a.output.display());
    Ok(ExitCode::SUCCESS)
}

/// The emitted module of `tree`'s canonical form, the tree the fitness is computed on.
pub fn module_text(
    tree: &codegen::Tree,
    name: &str,
    plant: &PlantParams,
    record: Option<&gp::run::RunRecord>,
) -> anyhow::Result<String> {
    let canon = codegen::simplify(tree);
    let provenance = Provenance {
        configuration: record.map(|r| r.config.name.clone()),
        seed: record.map(|r| r.seed),
        generation: record.map(|r| r.best.generation),
        j: record.map(|r| r.best.j),
        original: Some(tree.to_string()),
        simplified: Some(canon.to_string()),
        linear: Some(canon.difference_equation()),
        tool: gp::run::tool_version(),
    };
    let options = EmitOptions {
        name: name.to_string(),
        control_min: plant.control_min,
        control_max: plant.control_max,
        provenance,
    };
    Ok(emit(&canon.to_tree(), &options)?)
}
