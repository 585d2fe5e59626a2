//! `servogp compare`: several experiment directories side by side, the
//! first as the baseline ([`gp::report::compare`]).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::report::compare::comparison::default_name;
use gp::report::compare::page::format_p;
use gp::report::compare::{HEADLINE, Options, write};

use super::controller_args::OutputArgs;
use super::output::print_json;
use super::sensitivity::parse_range;
use super::threads::use_threads;

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Experiment directories (written by `servogp experiment`); the first is the baseline.
    #[arg(value_name = "EXPDIR", required = true)]
    dirs: Vec<PathBuf>,
    /// Names of the variants, one per directory (default: each directory's last component).
    #[arg(long, value_name = "NAME,...", value_delimiter = ',')]
    names: Vec<String>,
    /// The slope grid: factors FROM:TO of the configured slope, log-spaced.
    #[arg(long, value_name = "FROM:TO", default_value = "0.1:10")]
    slopes: String,
    /// Points on the slope grid.
    #[arg(long, value_name = "N", default_value_t = 41)]
    slope_points: usize,
    /// Worker threads (default: all cores). Results never depend on it.
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(a: CompareArgs) -> anyhow::Result<ExitCode> {
    use_threads(a.threads)?;
    let names: Vec<String> = if a.names.is_empty() {
        a.dirs.iter().map(|d| default_name(d)).collect()
    } else {
        anyhow::ensure!(
            a.names.len() == a.dirs.len(),
            "--names: {} names for {} directories",
            a.names.len(),
            a.dirs.len()
        );
        a.names.clone()
    };
    let inputs: Vec<(String, PathBuf)> = names.into_iter().zip(a.dirs.iter().cloned()).collect();
    // `write` creates the folder once the inputs have been read and checked.
    let mut options = Options::new(a.output.out.clone());
    options.slope_range = parse_range("--slopes", &a.slopes)?;
    options.slope_points = a.slope_points;
    let quiet = a.output.json;
    let written = write(&inputs, &options, &|stage| {
        if !quiet {
            eprintln!("servogp: compare: {stage}");
        }
    })?;
    let c = &written.comparison;
    if a.output.json {
        print_json(&json!({
            "out": options.out,
            "html": written.html,
            "markdown": written.markdown,
            "data": written.data,
            "figures": written.figures.iter().map(|f| json!({"id": f.id, "svg": f.svg})).collect::<Vec<_>>(),
            "variants": c.variants,
            "summaries": c.summaries,
            "notes": c.notes,
        }));
        return Ok(ExitCode::SUCCESS);
    }
    for config in &c.configs {
        println!(
            "{config}: medians (p against {}; q: p corrected by Benjamini–Hochberg over all {} tests)",
            c.variants[0].name,
            c.tests_below(0.05)[0]
        );
        print!("  {:<20}", "variant");
        for m in HEADLINE {
            print!(" {:>32}", m.label());
        }
        println!();
        for (v, variant) in c.variants.iter().enumerate() {
            if c.runs_of(config, v).next().is_none() {
                continue;
            }
            print!("  {:<20}", variant.name);
            for m in HEADLINE {
                let cell = c.summary(config, v, m).map_or(String::new(), |s| {
                    let median = s.spread.map_or("–".into(), |sp| m.format(sp.median));
                    match s.p_vs_baseline {
                        Some(p) => format!(
                            "{median} (p {}, q {})",
                            format_p(p),
                            s.q_bh.map_or("–".into(), format_p)
                        ),
                        None => median,
                    }
                });
                print!(" {cell:>32}");
            }
            println!();
        }
    }
    for note in &c.notes {
        println!("note           {note}");
    }
    println!(
        "tables         {} (and summary.csv, runs.csv)",
        written.markdown.display()
    );
    println!(
        "figures        {} in {}",
        written.figures.len(),
        options.out.display()
    );
    println!("page           {}", written.html.display());
    Ok(ExitCode::SUCCESS)
}
