//! `servogp export` (one controller as a Rust module) and `servogp generate`
//! (the `generated/` crate from its manifest).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::export::{ChampionEntry, Manifest, champion_module, render_crate};

use super::controller_args::{MemberArgs, load_run};
use super::output::print_json;

#[derive(Debug, Args)]
// One group, so that a missing controller names all three ways to give it.
#[command(group(
    clap::ArgGroup::new("controller")
        .args(["expr", "expr_file", "run"])
        .required(true)
        .multiple(false)
))]
pub struct ExportArgs {
    /// The controller as an s-expression.
    #[arg(long, value_name = "SEXP")]
    expr: Option<String>,
    /// Read the controller from FILE: an s-expression, or an emitted `.rs` module
    /// (for trees too long for a command line).
    #[arg(long, value_name = "FILE")]
    expr_file: Option<PathBuf>,
    /// A run directory: exports its champion (or a member of its Pareto front)
    /// with the run's provenance and control limits.
    #[arg(long, value_name = "DIR")]
    run: Option<PathBuf>,
    #[command(flatten)]
    member: MemberArgs,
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
    /// Print one JSON object instead of a message.
    #[arg(long)]
    json: bool,
}

pub fn run(a: ExportArgs) -> anyhow::Result<ExitCode> {
    let (tree, record) = match &a.run {
        Some(dir) => {
            anyhow::ensure!(
                dir.is_dir(),
                "--run {}: not a run directory (no such directory)",
                dir.display()
            );
            let chosen = load_run(dir, &a.member)?;
            (chosen.tree, chosen.run)
        }
        None => {
            a.member.only_with_run()?;
            (
                super::load::expr_or_file(a.expr.as_deref(), a.expr_file.as_deref())?,
                None,
            )
        }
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
        let replaced = manifest.champions.iter().any(|c| c.name == entry.name);
        manifest.champions.retain(|c| c.name != entry.name);
        manifest.champions.push(entry);
        render_crate(&manifest)?;
        gp::runs::atomic_file::write_atomic(manifest_path, manifest.to_toml().as_bytes())?;
        if a.json {
            print_json(&json!({
                "manifest": manifest_path.display().to_string(),
                "name": a.name,
                "replaced": replaced,
            }));
        } else {
            println!(
                "added `{}` to {}; run `servogp generate` to write its module",
                a.name,
                manifest_path.display()
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    let output = a.output.as_ref().context("give -o FILE.rs")?;
    let module = champion_module(&tree, &a.name, record.as_ref())?;
    let report = |state: &str| {
        print_json(&json!({
            "path": output.display().to_string(),
            "name": a.name,
            "check": a.check,
            "state": state,
            "bytes": module.text.len(),
            "nodes": tree.len(),
            "simplified_nodes": module.simplified_nodes,
        }));
    };
    if a.check {
        let state = Freshness::of(output, &module.text)?;
        if a.json {
            report(state.name());
        } else {
            match state {
                Freshness::UpToDate => println!("{} is up to date", output.display()),
                Freshness::Stale => eprintln!(
                    "{} is stale: run the same command without --check to regenerate it",
                    output.display()
                ),
                Freshness::Missing => eprintln!(
                    "{} is missing: run the same command without --check to write it",
                    output.display()
                ),
            }
        }
        return Ok(state.exit_code());
    }
    gp::runs::atomic_file::write_atomic(output, module.text.as_bytes())?;
    if a.json {
        report("written");
    } else {
        println!("wrote {}", output.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// A file on disk next to the text it should hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Freshness {
    UpToDate,
    Stale,
    Missing,
}

impl Freshness {
    /// Compares `path` with `text`; a file that exists but cannot be read is an error.
    fn of(path: &Path, text: &str) -> anyhow::Result<Freshness> {
        match std::fs::read(path) {
            Ok(bytes) if bytes == text.as_bytes() => Ok(Freshness::UpToDate),
            Ok(_) => Ok(Freshness::Stale),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Freshness::Missing),
            Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
        }
    }

    /// The state in JSON reports (beside `written`).
    fn name(self) -> &'static str {
        match self {
            Freshness::UpToDate => "up_to_date",
            Freshness::Stale => "stale",
            Freshness::Missing => "missing",
        }
    }

    /// 0 when up to date, else 1.
    fn exit_code(self) -> ExitCode {
        if self == Freshness::UpToDate {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        }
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
    /// Print one JSON object instead of a message.
    #[arg(long)]
    json: bool,
}

pub fn generate(a: GenerateArgs) -> anyhow::Result<ExitCode> {
    let manifest = read_manifest(&a.manifest)?;
    let src = a.manifest.parent().unwrap_or(Path::new(".")).join("src");
    let files = render_crate(&manifest)?;
    let report = |states: &[(String, &str)], up_to_date: bool| {
        let files: Vec<serde_json::Value> = states
            .iter()
            .map(|(file, state)| json!({"file": file, "state": state}))
            .collect();
        print_json(&json!({
            "manifest": a.manifest.display().to_string(),
            "dir": src.display().to_string(),
            "check": a.check,
            "up_to_date": up_to_date,
            "files": files,
        }));
    };
    if a.check {
        let mut states = Vec::new();
        for (name, text) in &files {
            states.push((name.clone(), Freshness::of(&src.join(name), text)?));
        }
        let expected: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        let mut extra = Vec::new();
        if let Ok(dir) = std::fs::read_dir(&src) {
            for entry in dir.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                if name.ends_with(".rs") && !expected.contains(&name.as_str()) {
                    extra.push(name);
                }
            }
        }
        extra.sort();
        let up_to_date = extra.is_empty() && states.iter().all(|(_, s)| *s == Freshness::UpToDate);
        if a.json {
            let mut listed: Vec<(String, &str)> =
                states.iter().map(|(n, s)| (n.clone(), s.name())).collect();
            listed.extend(extra.iter().map(|n| (n.clone(), "not_in_manifest")));
            report(&listed, up_to_date);
        } else if up_to_date {
            println!("{} files in {} are up to date", files.len(), src.display());
        } else {
            let mut stale: Vec<String> = states
                .iter()
                .filter_map(|(name, state)| match state {
                    Freshness::UpToDate => None,
                    Freshness::Stale => Some(name.clone()),
                    Freshness::Missing => Some(format!("{name} (missing)")),
                })
                .collect();
            stale.extend(extra.iter().map(|n| format!("{n} (not in the manifest)")));
            eprintln!(
                "stale in {}: {}; run `servogp generate`",
                src.display(),
                stale.join(", ")
            );
        }
        return Ok(if up_to_date {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    std::fs::create_dir_all(&src).with_context(|| format!("cannot create {}", src.display()))?;
    for (name, text) in &files {
        gp::runs::atomic_file::write_atomic(&src.join(name), text.as_bytes())?;
    }
    if a.json {
        let written: Vec<(String, &str)> =
            files.iter().map(|(n, _)| (n.clone(), "written")).collect();
        report(&written, true);
    } else {
        println!("wrote {} files to {}", files.len(), src.display());
    }
    Ok(ExitCode::SUCCESS)
}
