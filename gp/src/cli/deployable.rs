//! `servogp deployable`: which of some runs' controllers could go into a
//! drive (docs/model.md §13.10). Each run's champion and, where the run
//! kept a hall of fame, every member of its Pareto front are judged by
//! [`gp::analysis::deployable`]; the command prints a row per controller
//! and names the one of lowest J that passes every check.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::analysis::deployable::{SLOPE_POINTS, SLOPE_RANGE, Verdict, judge, judge_steps};
use gp::json_float::number_or_null;

use super::controller_args::read_front_of;
use super::output::print_json;
use super::progress::StepProgress;

#[derive(Debug, Args)]
pub struct DeployableArgs {
    /// Run directories (e.g. `docs/study/deploy/profile/runs/*`).
    #[arg(required = true, value_name = "RUN_DIR")]
    runs: Vec<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// One controller judged: where it comes from and what the checks found.
struct Judged {
    run: PathBuf,
    /// `best`, or `pareto N`.
    which: String,
    expr: String,
    complexity: Option<usize>,
    verdict: Verdict,
}

pub fn run(a: DeployableArgs) -> anyhow::Result<ExitCode> {
    // Every run is read before any simulation, so a bad one stops early.
    let mut runs = Vec::new();
    for dir in &a.runs {
        anyhow::ensure!(
            dir.is_dir(),
            "RUN_DIR {} is not a run directory",
            dir.display()
        );
        let record = gp::runs::run::read_run(dir)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("RUN_DIR {}", dir.display()))?;
        let best = codegen::parse(&record.best.expr)
            .with_context(|| format!("RUN_DIR {}: best.expr", dir.display()))?;
        let mut candidates = vec![("best".to_string(), best, None)];
        if record.config.gp.hall_of_fame {
            let flag = format!("RUN_DIR {}", dir.display());
            for m in read_front_of(dir, &record, &flag)? {
                let tree = m
                    .tree()
                    .with_context(|| format!("{}: pareto member {}", dir.display(), m.index))?;
                // The champion is the front's last member: judged once.
                if tree != candidates[0].1 {
                    candidates.push((format!("pareto {}", m.index), tree, Some(m.complexity)));
                }
            }
        }
        runs.push((dir.clone(), record, candidates));
    }
    let steps: usize = runs
        .iter()
        .map(|(_, r, c)| judge_steps(&r.config.servo, c.len()))
        .sum();
    let progress = StepProgress::new("checks", steps);
    let mut judged = Vec::new();
    for (dir, record, candidates) in runs {
        let trees: Vec<_> = candidates.iter().map(|(_, t, _)| t.clone()).collect();
        let verdicts = judge(&record.config.servo, &trees, &|| progress.step())
            .with_context(|| format!("{}: cannot set up its servo", dir.display()))?;
        for ((which, tree, complexity), verdict) in candidates.into_iter().zip(verdicts) {
            judged.push(Judged {
                run: dir.clone(),
                which,
                expr: tree.to_string(),
                complexity,
                verdict,
            });
        }
    }
    progress.finish();
    // The lowest J that passes, the earlier among equals.
    let pick = judged
        .iter()
        .enumerate()
        .filter(|(_, j)| j.verdict.deployable())
        .min_by(|(_, x), (_, y)| x.verdict.paper_j.total_cmp(&y.verdict.paper_j))
        .map(|(i, _)| i);

    if a.json {
        let rows: Vec<_> = judged.iter().map(row_json).collect();
        print_json(&json!({
            "slope_range": [SLOPE_RANGE.0, SLOPE_RANGE.1],
            "slope_points": SLOPE_POINTS,
            "controllers": rows,
            "deployable": pick,
        }));
    } else {
        print_table(&judged, pick);
    }
    Ok(ExitCode::SUCCESS)
}

fn row_json(j: &Judged) -> serde_json::Value {
    let v = &j.verdict;
    json!({
        "run": j.run,
        "which": j.which,
        "expr": j.expr,
        "complexity": j.complexity,
        "j": number_or_null(v.paper_j),
        "mse": number_or_null(v.nominal.mse),
        "zero_crossings": v.nominal.zero_crossings,
        "direction_changes": v.nominal.direction_changes,
        "smooth": v.smooth(),
        "penalized_slopes": v.penalized_slopes,
        "penalized_composites": v.penalized_composites,
        "fragile": v.fragile,
        "deployable": v.deployable(),
    })
}

fn print_table(judged: &[Judged], pick: Option<usize>) {
    println!(
        "checks: unpenalized with Z <= 20 and D <= 20 on the learning trajectory and at {SLOPE_POINTS} \
         slopes from {}x to {}x, with Z <= 20 on composite (a) and (b); no parameter's last bit moves \
         J, Z or D",
        SLOPE_RANGE.0, SLOPE_RANGE.1
    );
    println!(
        "{:<44} {:<10} {:>12} {:>4} {:>5}  {:<8} {:<8} {:<8} {:<8}",
        "run", "which", "J", "Z", "D", "smooth", "slopes", "compos.", "rounding"
    );
    let mark = |ok: bool| if ok { "ok" } else { "FAIL" };
    for j in judged {
        let v = &j.verdict;
        println!(
            "{:<44} {:<10} {:>12.4e} {:>4} {:>5}  {:<8} {:<8} {:<8} {:<8}",
            j.run.display().to_string(),
            j.which,
            v.paper_j,
            v.nominal.zero_crossings,
            v.nominal.direction_changes,
            mark(v.smooth()),
            mark(v.penalized_slopes.is_empty()),
            mark(v.penalized_composites.is_empty()),
            mark(v.fragile.is_empty()),
        );
    }
    match pick {
        Some(i) => {
            let j = &judged[i];
            println!(
                "deployable     {} {}: J = {:.6e}\nexpr           {}",
                j.run.display(),
                j.which,
                j.verdict.paper_j,
                j.expr
            );
        }
        None => println!(
            "deployable     none of the {} controllers passes every check",
            judged.len()
        ),
    }
}
