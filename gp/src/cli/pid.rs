//! `servogp pid`: the PID baseline (docs/model.md §7), at one settling time or swept.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::json_float::number_or_null;
use gp::sim::pid::{
    PAPER_J as PAPER_PID_J, PAPER_TS as PAPER_PID_TS, Pid, PidGains, best, settling_time_grid,
    sweep,
};
use gp::sim::{simulate, simulate_traced};

use super::report::{print_json, print_outcome, print_windows, windows_json, write_trace};
use super::servo_args::ServoArgs;

#[derive(Debug, Args)]
pub struct PidArgs {
    /// Settling time t_s in seconds (gains from eq. 5).
    #[arg(
        long,
        default_value_t = 0.57,
        conflicts_with = "sweep",
        allow_negative_numbers = true
    )]
    ts: f64,
    /// Sweep t_s over a grid and report J(t_s) and its minimum.
    #[arg(long)]
    sweep: bool,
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
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

pub fn run(a: PidArgs) -> anyhow::Result<ExitCode> {
    let scenario = a.servo.scenario()?;
    let plant = &scenario.params().plant;
    if a.sweep {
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
        let points = sweep(&scenario, &grid);
        let best = best(&points).expect("the grid is not empty");
        if a.json {
            let rows: Vec<_> = points
                .iter()
                .map(|p| json!({"ts": p.ts, "j": number_or_null(p.outcome.j), "zero_crossings": p.outcome.zero_crossings, "penalized": p.outcome.penalized}))
                .collect();
            print_json(&json!({
                "points": rows,
                "best": {"ts": best.ts, "j": number_or_null(best.outcome.j), "zero_crossings": best.outcome.zero_crossings, "penalized": best.outcome.penalized},
                "paper_best": {"ts": PAPER_PID_TS, "j": PAPER_PID_J},
            }));
        } else {
            println!("{:>6}  {:>13}  {:>5}", "t_s", "J", "Z");
            for p in &points {
                let mark = if std::ptr::eq(p, best) {
                    "  <- minimum"
                } else {
                    ""
                };
                println!(
                    "{:>6.2}  {:>13.6e}  {:>5}{mark}",
                    p.ts, p.outcome.j, p.outcome.zero_crossings
                );
            }
            println!(
                "minimum: J = {:.6e} at t_s = {:.2} s",
                best.outcome.j, best.ts
            );
            println!("paper (reference only): J = {PAPER_PID_J:e} at t_s = {PAPER_PID_TS} s");
        }
    } else {
        anyhow::ensure!(
            a.ts > 0.0 && a.ts.is_finite(),
            "--ts must be a positive number of seconds, got {}",
            a.ts
        );
        let gains = PidGains::from_settling_time(a.ts, plant);
        let mut pid = Pid::new(gains, scenario.params().clock.control_period);
        let outcome = match &a.trace {
            Some(path) => {
                let (outcome, rows) = simulate_traced(&scenario, &mut pid);
                write_trace(path, &rows)?;
                outcome
            }
            None => simulate(&scenario, &mut pid),
        };
        if a.json {
            print_json(&json!({
                "ts": a.ts,
                "j": number_or_null(outcome.j),
                "mse": number_or_null(outcome.mse),
                "zero_crossings": outcome.zero_crossings,
                "penalized": outcome.penalized,
                "kp": gains.kp, "ki": gains.ki, "kd": gains.kd,
                "windows": windows_json(&scenario),
            }));
        } else {
            println!("t_s            {} s", a.ts);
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
