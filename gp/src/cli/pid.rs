//! `servogp pid`: the PID baseline of SPEC §7, at one settling time or swept.

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::json_float::number_or_null;
use gp::sim::pid::{Pid, PidGains, best, settling_time_grid, sweep};
use gp::sim::simulate;

use super::report::{print_json, print_outcome};
use super::servo_args::ServoArgs;

/// The paper's reported PID optimum (Figure 4c), shown for reference only.
const PAPER_PID_J: f64 = 9.5e-6;
const PAPER_PID_TS: f64 = 0.57;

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
    #[arg(long, default_value_t = 0.05, requires = "sweep")]
    from: f64,
    /// Sweep end, s (inclusive).
    #[arg(long, default_value_t = 3.0, requires = "sweep")]
    to: f64,
    /// Sweep step, s.
    #[arg(long, default_value_t = 0.01, requires = "sweep")]
    step: f64,
    #[command(flatten)]
    servo: ServoArgs,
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
        let outcome = simulate(
            &scenario,
            &mut Pid::new(gains, scenario.params().clock.control_period),
        );
        if a.json {
            print_json(&json!({
                "ts": a.ts,
                "j": number_or_null(outcome.j),
                "mse": number_or_null(outcome.mse),
                "zero_crossings": outcome.zero_crossings,
                "penalized": outcome.penalized,
                "kp": gains.kp, "ki": gains.ki, "kd": gains.kd,
            }));
        } else {
            println!("t_s            {} s", a.ts);
            println!(
                "gains          kp = {:.6}, ki = {:.6}, kd = {:.6}",
                gains.kp, gains.ki, gains.kd
            );
            print_outcome(&outcome);
        }
    }
    Ok(ExitCode::SUCCESS)
}
