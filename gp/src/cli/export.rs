//! `servogp export` (one controller as a Rust module) and `servogp generate`
//! (the `generated/` crate from its manifest).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use gp::export::{ChampionEntry, Manifest, champion_module, render_crate};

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
    #[arg(
        short,
        long,
        value_name = "FILE.rs",
        required_unless_present = "add_to"
    )]
    output: Option<PathBuf>,
    /// Do not write: exit 1 if FILE.rs differs from what would be written.
    #[arg(long, requires = "output")]
    check: bool,
    /// Instead of writing a file, add (or replace) the run's champion in this
    /// manifest (e.g. generated/controllers.toml); then run `servogp generate`.
    #[arg(
        long,
        value_name = "MANIFEST",
        requires = "run",
        conflicts_with = "output"
    )]
    add_to: Option<PathBuf>,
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
    if let Some(manifest_path) = &a.add_to {
        let record = record.context("--add-to needs --run")?;
        let mut manifest = read_manifest(manifest_path)?;
        let entry = ChampionEntry {
            name: a.name.clone(),
            config: record.config.name.clone(),
            overrides: gp::runs::config::overrides_from_preset(&record.config),
            seed: record.seed,
            generation: record.best.generation,
            j: record.best.j,
            expr: record.best.expr.clone(),
        };
        manifest.champions.retain(|c| c.name != entry.name);
        manifest.champions.push(entry);
        render_crate(&manifest)?;
        gp::runs::atomic_file::write_atomic(manifest_path, manifest.to_toml().as_bytes())?;
        println!(
            "added `{}` to {}; run `servogp generate` to write its module",
            a.name,
            manifest_path.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let output = a.output.as_ref().context("give -o FILE.rs")?;
    let plant = record
        .as_ref()
        .map(|r| r.config.servo.plant.clone())
        .unwrap_or_default();
    let text = champion_module(&tree, &a.name, &plant, record.as_ref())?;
    if a.check {
        return Ok(check_file(output, &text));
    }
    gp::runs::atomic_file::write_atomic(output, text.as_bytes())?;
    println!("wrote {}", output.display());
    Ok(ExitCode::SUCCESS)
}

fn check_file(path: &Path, text: &str) -> ExitCode {
    if std::fs::read_to_string(path).is_ok_and(|current| current == text) {
        println!("{} is up to date", path.display());
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "{} is stale: run the same command without --check to regenerate it",
            path.display()
        );
        ExitCode::from(1)
    }
}

fn read_manifest(path: &Path) -> anyhow::Result<Manifest> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Manifest::from_toml(&text).with_context(|| path.display().to_string())
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// The manifest; modules are written to `src/` beside it.
    #[arg(
        long,
        value_name = "FILE",
        default_value = "generated/controllers.toml"
    )]
    manifest: PathBuf,
    /// Do not write: exit 1 if any file is stale, missing or not in the manifest.
    #[arg(long)]
    check: bool,
}

pub fn generate(a: GenerateArgs) -> anyhow::Result<ExitCode> {
    let manifest = read_manifest(&a.manifest)?;
    let src = a.manifest.parent().unwrap_or(Path::new(".")).join("src");
    let files = render_crate(&manifest)?;
    if a.check {
        let mut stale = Vec::new();
        for (name, text) in &files {
            if std::fs::read_to_string(src.join(name)).ok().as_deref() != Some(text.as_str()) {
                stale.push(name.clone());
            }
        }
        let expected: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        if let Ok(dir) = std::fs::read_dir(&src) {
            for entry in dir.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                if name.ends_with(".rs") && !expected.contains(&name.as_str()) {
                    stale.push(format!("{name} (not in the manifest)"));
                }
            }
        }
        if stale.is_empty() {
            println!("{} files in {} are up to date", files.len(), src.display());
            return Ok(ExitCode::SUCCESS);
        }
        eprintln!(
            "stale in {}: {}; run `servogp generate`",
            src.display(),
            stale.join(", ")
        );
        return Ok(ExitCode::from(1));
    }
    std::fs::create_dir_all(&src).with_context(|| format!("cannot create {}", src.display()))?;
    for (name, text) in &files {
        gp::runs::atomic_file::write_atomic(&src.join(name), text.as_bytes())?;
    }
    println!("wrote {} files to {}", files.len(), src.display());
    Ok(ExitCode::SUCCESS)
}
