//! `servogp explain`: what a controller does in PID terms. Its applied
//! control over its own closed-loop run is fitted by least squares on the
//! error, its integral and difference, V, C, a constant and a few delays
//! ([`gp::analysis::explain`]), on every cycle, inside the fitness windows
//! only, and on the PID's regressors only; the equivalent gains are set
//! beside the PID's at `--pid-ts`. Writes `explain.svg`/`.png` (u against
//! the fits), `explain.csv` (per cycle) and `explain-coefficients.csv`.

use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::analysis::explain::{Regressor, explain_tree};
use gp::figures;
use gp::figures::explain::{conditioning, fits, optional, r_squared, significant, summary};
use gp::sim::pid::PidGains;

use super::controller_args::{ControllerArgs, OutputArgs, PID_TS_HELP, PidTs, pid_choice};
use super::output::{outcome_json_with, print_json, print_outcome, print_windows, windows_json};
use super::servo_args::ServoArgs;

#[derive(Debug, Args)]
pub struct ExplainArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    servo: ServoArgs,
    /// (The equivalent gains are set beside this PID's, eq. 5.)
    #[arg(long, value_name = "SECONDS|best", allow_negative_numbers = true, help = PID_TS_HELP)]
    pid_ts: Option<PidTs>,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(a: ExplainArgs) -> anyhow::Result<ExitCode> {
    let chosen = a.controller.load()?;
    let scenario = a.servo.scenario_for(&chosen)?;
    let choice = pid_choice(a.pid_ts, &a.servo, &chosen)?;
    let pid = PidGains::from_settling_time(choice.ts, &scenario.params().plant);
    let x = explain_tree(&scenario, &chosen.tree)
        .with_context(|| format!("cannot explain {}", chosen.label))?;
    let dir = a.output.create()?;
    let written = figures::explain::write(&x, &scenario, &chosen.label, dir)?;
    let summary = summary(&x, &pid, choice.ts);

    if a.output.json {
        let fits = json!({
            "all": x.all,
            "windows": x.windows,
            "pid_only": x.pid_only,
        });
        print_json(&outcome_json_with(
            &x.outcome,
            json!({
                "controller": chosen.label,
                "expr": chosen.tree.to_string(),
                "nodes": chosen.tree.len(),
                "depth": chosen.tree.depth(),
                "windows": windows_json(&scenario),
                "cycles": x.cycles,
                "saturated_cycles": x.saturated_cycles,
                "regressors": Regressor::ALL.map(Regressor::name),
                "pid": choice.json_with(json!({ "kp": pid.kp, "ki": pid.ki, "kd": pid.kd })),
                "fits": fits,
                "condition_limit": gp::analysis::explain::CONDITION_LIMIT,
                "reading": x.reading(),
                "window_control": x.window_control,
                "summary": summary,
                "files": {
                    "svg": written.figure.svg,
                    "png": written.figure.png,
                    "csv": written.csv,
                    "coefficients": written.coefficients,
                },
            }),
        ));
        return Ok(ExitCode::SUCCESS);
    }

    println!("controller     {}", chosen.label);
    println!(
        "nodes, depth   {}, {}",
        chosen.tree.len(),
        chosen.tree.depth()
    );
    print_outcome(&x.outcome);
    print_windows(&scenario);
    println!(
        "cycles fitted  {} ({} saturated at the control range)",
        x.cycles, x.saturated_cycles
    );
    println!("PID            t_s = {} s ({})", choice.ts, choice.why());
    println!();
    println!(
        "{:<26}{:>12}{:>12}{:>12}{:>12}  condition",
        "", "k_p", "k_i (1/s)", "k_d (s)", "R²"
    );
    println!(
        "{:<26}{:>12}{:>12}{:>12}{:>12}",
        format!("PID at t_s = {} s", choice.ts),
        significant(pid.kp),
        significant(pid.ki),
        significant(pid.kd),
        ""
    );
    for (name, fit) in fits(&x) {
        let mark = if fit.ill_conditioned {
            ": ill-conditioned"
        } else {
            ""
        };
        println!(
            "{:<26}{:>12}{:>12}{:>12}{:>12}  {}{mark}",
            name,
            optional(fit.gains.kp),
            optional(fit.gains.ki),
            optional(fit.gains.kd),
            r_squared(fit),
            conditioning(fit)
        );
    }
    println!();
    println!(
        "{:<14}{:>14}{:>14}{:>14}{:>12}",
        "coefficient", "all cycles", "windows", "PID only", "VIF (all)"
    );
    for r in Regressor::ALL {
        println!(
            "{:<14}{:>14}{:>14}{:>14}{:>12}",
            r.name(),
            optional(x.all.coefficient(r)),
            optional(x.windows.coefficient(r)),
            if Regressor::PID.contains(&r) {
                optional(x.pid_only.coefficient(r))
            } else {
                String::new()
            },
            x.all.vif(r).map_or(String::new(), significant)
        );
    }
    for (name, fit) in fits(&x) {
        for d in &fit.dropped {
            let why = if d.aliased_with.is_empty() {
                "its column is zero".to_string()
            } else {
                format!("a combination of {}", d.aliased_with.join(", "))
            };
            println!("dropped        {name}: {} ({why})", d.regressor);
        }
    }
    println!();
    for w in &x.window_control {
        println!(
            "u in ({}, {}]    mean {}, std {} ({} cycles)",
            w.from,
            w.to,
            significant(w.mean),
            significant(w.std),
            w.cycles
        );
    }
    println!();
    println!("{summary}");
    println!();
    println!(
        "figure         {}, {}",
        written.figure.svg.display(),
        written.figure.png.display()
    );
    println!(
        "data           {}, {}",
        written.csv.display(),
        written.coefficients.display()
    );
    Ok(ExitCode::SUCCESS)
}
