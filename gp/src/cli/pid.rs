//! `servogp pid`: the PID baseline (docs/model.md §7), at one settling time or
//! swept, or written as a controller expression in velocity form (`--sexp`, §7.1).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::figures;
use gp::sim::pid::{
    PAPER_J as PAPER_PID_J, PAPER_TS as PAPER_PID_TS, Pid, PidGains, SweepPoint, best,
    settling_time_grid, sweep_observed, velocity_form_tree,
};
use gp::sim::{Scenario, simulate, simulate_traced};

use super::output::{
    outcome_json_with, print_json, print_outcome, print_windows, windows_json, write_trace,
};
use super::progress::StepProgress;
use super::servo_args::ServoArgs;

#[derive(Debug, Args)]
pub struct PidArgs {
    /// Settling time t_s in seconds (gains from eq. 5; default 0.57). With
    /// `--sweep --plot`, the settling times whose responses are drawn, e.g.
    /// 0.57,2.0 (default: 0.57 and the sweep's minimum).
    #[arg(
        long,
        value_name = "SECONDS[,...]",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    ts: Option<Vec<f64>>,
    /// Sweep t_s over a grid and report J(t_s) and its minimum.
    #[arg(long)]
    sweep: bool,
    /// With --sweep: write the figures of J(t_s) and of the responses at the
    /// --ts settling times (SVG, PNG) and their data (CSV) into DIR.
    #[arg(long, value_name = "DIR", requires = "sweep")]
    plot: Option<PathBuf>,
    /// Sweep start, s.
    #[arg(long, default_value_t = gp::sim::pid::DEFAULT_SWEEP.0, requires = "sweep")]
    from: f64,
    /// Sweep end, s (inclusive).
    #[arg(long, default_value_t = gp::sim::pid::DEFAULT_SWEEP.1, requires = "sweep")]
    to: f64,
    /// Sweep step, s.
    #[arg(long, default_value_t = gp::sim::pid::DEFAULT_SWEEP.2, requires = "sweep")]
    step: f64,
    #[command(flatten)]
    servo: ServoArgs,
    /// Write t, reference, position, measured position, error and control per cycle to this
    /// CSV file (the same columns as `servogp eval --trace`).
    #[arg(long, value_name = "FILE", conflicts_with = "sweep")]
    trace: Option<PathBuf>,
    /// Print the PID of --ts as one controller expression in velocity form
    /// (docs/model.md §7.1) instead of simulating it, for `servogp eval --expr`.
    #[arg(long, conflicts_with_all = ["sweep", "trace"])]
    sexp: bool,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

pub fn run(a: PidArgs) -> anyhow::Result<ExitCode> {
    let scenario = a.servo.scenario()?;
    let plant = &scenario.params().plant;
    for &ts in a.ts.iter().flatten() {
        anyhow::ensure!(
            ts > 0.0 && ts.is_finite(),
            "--ts must be a positive number of seconds, got {ts}"
        );
    }
    if a.sweep {
        anyhow::ensure!(
            a.ts.is_none() || a.plot.is_some(),
            "--ts with --sweep chooses the responses drawn by --plot DIR; give --plot, or drop --ts"
        );
        anyhow::ensure!(
            a.from > 0.0
                && a.to >= a.from
                && a.step > 0.0
                && a.from.is_finite()
                && a.to.is_finite(),
            "--from, --to, --step: need 0 < from <= to and step > 0, got {} {} {}",
            a.from,
            a.to,
            a.step
        );
        let grid = settling_time_grid(a.from, a.to, a.step);
        anyhow::ensure!(
            grid.len() <= 1_000_000,
            "--step: the sweep would have {} points",
            grid.len()
        );
        let progress = StepProgress::new("PID simulations", grid.len());
        let points = sweep_observed(&scenario, &grid, &|| progress.step());
        progress.finish();
        let best = best(&points).expect("the grid is not empty");
        let plotted = match &a.plot {
            Some(dir) => Some(plot(dir, &scenario, &points, best, a.ts.as_deref())?),
            None => None,
        };
        if a.json {
            let rows: Vec<_> = points
                .iter()
                .map(|p| outcome_json_with(&p.outcome, json!({ "ts": p.ts })))
                .collect();
            print_json(&json!({
                "points": rows,
                "best": outcome_json_with(&best.outcome, json!({ "ts": best.ts })),
                "paper_best": {"ts": PAPER_PID_TS, "j": PAPER_PID_J},
                "plot": plotted,
            }));
        } else {
            println!("{:>6}  {:>13}  {:>5}  {:>5}", "t_s", "J", "Z", "D");
            for p in &points {
                let mark = if std::ptr::eq(p, best) {
                    "  <- minimum"
                } else {
                    ""
                };
                println!(
                    "{:>6.2}  {:>13.6e}  {:>5}  {:>5}{mark}",
                    p.ts, p.outcome.j, p.outcome.zero_crossings, p.outcome.direction_changes
                );
            }
            println!(
                "minimum: J = {:.6e} at t_s = {:.2} s",
                best.outcome.j, best.ts
            );
            println!("paper (reference only): J = {PAPER_PID_J:e} at t_s = {PAPER_PID_TS} s");
            if let Some(files) = &plotted {
                for path in files.as_object().into_iter().flat_map(|o| o.values()) {
                    println!("wrote          {}", path.as_str().unwrap_or_default());
                }
            }
        }
    } else {
        let ts = match a.ts.as_deref() {
            None => PAPER_PID_TS,
            Some(&[ts]) => ts,
            Some(_) => anyhow::bail!("--ts: one settling time without --sweep --plot"),
        };
        let gains = PidGains::from_settling_time(ts, plant);
        let period = scenario.params().clock.control_period;
        if a.sexp {
            let tree = velocity_form_tree(gains, period);
            if a.json {
                print_json(&json!({
                    "ts": ts,
                    "kp": gains.kp, "ki": gains.ki, "kd": gains.kd,
                    "control_period": period,
                    "expr": tree.to_string(),
                }));
            } else {
                println!("{tree}");
            }
            return Ok(ExitCode::SUCCESS);
        }
        let mut pid = Pid::new(gains, period);
        let outcome = match &a.trace {
            Some(path) => {
                let (outcome, rows) = simulate_traced(&scenario, &mut pid);
                write_trace(path, &rows)?;
                outcome
            }
            None => simulate(&scenario, &mut pid),
        };
        if a.json {
            print_json(&outcome_json_with(
                &outcome,
                json!({
                    "ts": ts,
                    "kp": gains.kp, "ki": gains.ki, "kd": gains.kd,
                    "windows": windows_json(&scenario),
                }),
            ));
        } else {
            println!("t_s            {ts} s");
            println!(
                "gains          kp = {:.6}, ki = {:.6}, kd = {:.6}",
                gains.kp, gains.ki, gains.kd
            );
            print_outcome(&outcome);
            print_windows(&scenario);
            if let Some(path) = &a.trace {
                println!("trace          {}", path.display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes the sweep and response figures and their CSVs into `dir`; returns the paths as JSON.
fn plot(
    dir: &std::path::Path,
    scenario: &Scenario,
    points: &[SweepPoint],
    best: &SweepPoint,
    ts: Option<&[f64]>,
) -> anyhow::Result<serde_json::Value> {
    use anyhow::Context;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--plot: cannot create {}", dir.display()))?;
    let servo = format!(
        "{} trajectory, {} sensor",
        scenario.params().trajectory.kind.name(),
        scenario.params().sensor.kind.name()
    );
    let sweep_files = figures::save(
        &figures::pid::sweep_chart(&format!("PID settling-time sweep ({servo})"), points, best),
        dir,
        "pid-sweep",
    )?;
    let sweep_csv = dir.join("pid-sweep.csv");
    figures::pid::sweep_table(points).write(&sweep_csv)?;

    let mut chosen: Vec<f64> = match ts {
        Some(list) => list.to_vec(),
        None => vec![PAPER_PID_TS, best.ts],
    };
    chosen.dedup();
    let period = scenario.params().clock.control_period;
    let runs: Vec<(f64, Vec<gp::sim::TraceRow>)> = chosen
        .iter()
        .map(|&ts| {
            let gains = PidGains::from_settling_time(ts, &scenario.params().plant);
            (
                ts,
                simulate_traced(scenario, &mut Pid::new(gains, period)).1,
            )
        })
        .collect();
    let response_files = figures::save(
        &figures::pid::response_chart(&format!("PID responses ({servo})"), &runs),
        dir,
        "pid-response",
    )?;
    let response_csv = dir.join("pid-response.csv");
    figures::pid::response_table(&runs).write(&response_csv)?;
    Ok(json!({
        "sweep_svg": sweep_files.svg, "sweep_png": sweep_files.png, "sweep_csv": sweep_csv,
        "response_svg": response_files.svg, "response_png": response_files.png, "response_csv": response_csv,
    }))
}
