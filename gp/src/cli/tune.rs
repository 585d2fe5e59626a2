//! `servogp tune`: one controller's numeric constants polished by
//! Nelder–Mead on its closed-loop J (docs/model.md §13.1), under any servo
//! settings. The constants tuned are those of the controller's simplified
//! form (the gains that act), the J lowered is the GP fitness on the
//! scenario's training trajectories, and the result is never worse than the
//! controller given: if nothing beats it, it comes back as it was.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use codegen::Tree;
use gp::engine::{Evaluator, TuneSettings, completion_of, constants_tuned, tune_constants};
use gp::eval::{Backend, SimEvaluator};
use gp::sim::{Outcome, Scenario};

use super::controller_args::ControllerArgs;
use super::output::{outcome_json_with, print_json, windows_json};
use super::progress::StepProgress;
use super::servo_args::ServoArgs;

#[derive(Debug, Args)]
pub struct TuneArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    servo: ServoArgs,
    /// Closed-loop evaluations the tuning may spend, the controller's own included (at least 2).
    #[arg(long, value_name = "N", default_value_t = 400)]
    evaluations: usize,
    /// Constants tuned at most: the first ones of the simplified form in prefix order.
    #[arg(long, value_name = "K", default_value_t = 8)]
    max_constants: usize,
    /// Damping completion: when the simplified form has no damping term (-k·V), also tune it with
    /// c·V added, c the best of -1, -3, …, -1000, with as many evaluations again, and keep
    /// the better.
    #[arg(long)]
    damping: bool,
    /// Write the tuned controller to FILE as an s-expression (default: only printed).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Controller back end (both give the same result bit for bit).
    #[arg(long = "engine", value_name = "ENGINE", value_enum, default_value_t = Backend::default())]
    backend: Backend,
    /// Worker threads for the simulations (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

pub fn run(a: TuneArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        a.evaluations >= 2,
        "--evaluations must be at least 2 (the controller itself and one more point), got {}",
        a.evaluations
    );
    anyhow::ensure!(
        a.max_constants >= 1,
        "--max-constants must be at least 1, got 0"
    );
    if let Some(out) = &a.out {
        check_writable(out)?;
    }
    super::threads::use_threads(a.threads)?;
    let chosen = a.controller.load()?;
    let config = a.servo.run_config_for(&chosen)?;
    let training = Scenario::training(&config.servo).context("cannot set up the simulation")?;
    // No symmetry: the controller is the applied control, as `eval` takes
    // it (a run's best of run is written as its applied tree).
    let evaluator = SimEvaluator::for_training(training, a.backend);
    let settings = TuneSettings {
        evaluations: a.evaluations,
        max_constants: a.max_constants,
        damping: a.damping,
    };

    let started = Instant::now();
    let before = evaluator.outcome(&chosen.tree);
    let to_beat = evaluator.evaluate(&[&chosen.tree])[0];
    let start = evaluator.tuning_form(&chosen.tree);
    let constants = constants_tuned(&start, &settings);
    let starts = if completion_of(&start, &settings).is_some() {
        2
    } else {
        1
    };
    let progress = StepProgress::new("evaluations", a.evaluations * starts);
    let tuned = tune_constants(&evaluator, &[(start, to_beat)], &settings, &mut |done| {
        progress.set_done(done)
    });
    progress.finish();
    let tuned = tuned.into_iter().next().expect("one result per start tree");
    // Not improved: the controller as given, whose J is the one to beat.
    let (tree, after) = if tuned.improved {
        let after = evaluator.outcome(&tuned.tree);
        (tuned.tree.clone(), after)
    } else {
        (chosen.tree.clone(), before)
    };
    let seconds = started.elapsed().as_secs_f64();
    if let Some(out) = &a.out {
        gp::runs::atomic_file::write_atomic(out, format!("{tree}\n").as_bytes())
            .with_context(|| format!("--out: cannot write {}", out.display()))?;
    }

    if a.json {
        print_json(&json!({
            "controller": chosen.label,
            "before": with_expr(&before, &chosen.tree),
            "after": with_expr(&after, &tree),
            "expr": tree.to_string(),
            "improved": tuned.improved,
            "evaluations": tuned.evaluations,
            "constants": constants,
            "starts": starts,
            "windows": windows_json(evaluator.scenario()),
            "out": a.out,
        }));
    } else {
        print_report(
            &chosen.label,
            &before,
            &after,
            &tree,
            constants,
            &tuned,
            seconds,
        );
        if starts > 1 {
            println!(
                "completion     from the form and from its damping completion, the better kept"
            );
        }
        if let Some(out) = &a.out {
            println!("written        {}", out.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Fails early, before any simulation, when `--out` cannot be written:
/// its folder is missing or it names a folder.
fn check_writable(out: &Path) -> anyhow::Result<()> {
    anyhow::ensure!(
        !out.is_dir(),
        "--out: {} is a directory, not a file",
        out.display()
    );
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    anyhow::ensure!(
        dir.is_dir(),
        "--out: cannot write {}: no directory {}",
        out.display(),
        dir.display()
    );
    Ok(())
}

/// An outcome as the other commands report it, with its controller.
fn with_expr(outcome: &Outcome, tree: &Tree) -> serde_json::Value {
    outcome_json_with(outcome, serde_json::json!({ "expr": tree.to_string() }))
}

/// The human report: what was tuned, J before and after, the tuned controller.
fn print_report(
    label: &str,
    before: &Outcome,
    after: &Outcome,
    tree: &Tree,
    constants: usize,
    tuned: &gp::engine::Tuned,
    seconds: f64,
) {
    let line = |o: &Outcome| {
        let mark = if o.penalized { "  (penalized)" } else { "" };
        format!(
            "J {:.6e}  MSE {:.6e}  zero crossings {}  dir. changes {}{mark}",
            o.j, o.mse, o.zero_crossings, o.direction_changes
        )
    };
    println!("controller     {label}");
    let noun = if constants == 1 {
        "constant"
    } else {
        "constants"
    };
    println!(
        "tuned          {constants} {noun} of the simplified form, {} evaluations in {seconds:.1} s",
        tuned.evaluations
    );
    println!("before         {}", line(before));
    println!("after          {}", line(after));
    if tuned.improved && !before.j.is_finite() {
        println!("improvement    from J = +inf (invalid) to a finite J");
    } else if tuned.improved {
        println!(
            "improvement    {:.3} % of J",
            100.0 * (before.j - after.j) / before.j
        );
    } else if constants == 0 {
        println!("improvement    none: the simplified form has no constant to tune");
    } else {
        println!("improvement    none found: the controller is kept as given");
    }
    println!("tuned expr     {tree}");
}
