//! `servogp track`: how a controller tracks a trajectory, beside the PID
//! and optionally switched with it, as a figure (SVG, PNG) and its CSV.

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::analysis::switched::Intervals;
use gp::analysis::track::{Tracked, track};
use gp::eval::fitness_tree;
use gp::figures;
use gp::sim::Scenario;
use gp::sim::pid::PidGains;

use super::controller_args::{
    Chosen, ControllerArgs, OutputArgs, PID_TS_HELP, PidChoice, PidTs, pid_choice,
};
use super::output::{outcome_json_with, print_json, windows_json};
use super::servo_args::ServoArgs;

#[derive(Debug, Args)]
pub struct TrackArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    servo: ServoArgs,
    #[arg(long, value_name = "SECONDS|best", allow_negative_numbers = true, help = PID_TS_HELP)]
    pid_ts: Option<PidTs>,
    /// Let the PID drive in these intervals [FROM, TO) s, the controller elsewhere,
    /// e.g. 0:3,11:14 (both are stepped every cycle; each sees the applied control as C).
    #[arg(long, value_name = "FROM:TO,...", allow_hyphen_values = true)]
    switch_pid: Option<String>,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(a: TrackArgs) -> anyhow::Result<ExitCode> {
    let chosen = a.controller.load()?;
    let scenario = a.servo.scenario_for(&chosen)?;
    let switch = match &a.switch_pid {
        Some(text) => {
            Some(Intervals::parse(text).map_err(|e| anyhow::anyhow!("--switch-pid: {e}"))?)
        }
        None => None,
    };
    let out = a.output.create()?;
    let pid = pid_choice(a.pid_ts, &a.servo, &chosen)?;
    let gains = PidGains::from_settling_time(pid.ts, &scenario.params().plant);
    let runs = track(
        &scenario,
        &fitness_tree(&chosen.tree),
        gains,
        switch.as_ref(),
    );

    let title = format!(
        "{} on the {} trajectory, {} sensor; PID t_s = {} s",
        chosen.label,
        scenario.params().trajectory.kind.name(),
        scenario.params().sensor.kind.name(),
        pid.ts
    );
    let (files, csv) =
        figures::track::write(&title, &scenario, &runs, switch.as_ref(), out, "track")?;

    if a.output.json {
        print_json(&json!({
            "controller": chosen.label,
            "trajectory": scenario.params().trajectory.kind.name(),
            "sensor": scenario.params().sensor.kind.name(),
            "windows": windows_json(&scenario),
            "pid": pid.json_with(json!({"kp": gains.kp, "ki": gains.ki, "kd": gains.kd})),
            "switch_pid": switch.as_ref().map(|s| s.as_slice().to_vec()),
            "runs": runs.iter().map(run_json).collect::<Vec<_>>(),
            "files": {"svg": files.svg, "png": files.png, "csv": csv},
        }));
    } else {
        print_report(&chosen, &scenario, &pid, &runs);
        println!("figure         {} and .png", files.svg.display());
        println!("data           {}", csv.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn run_json(r: &Tracked) -> serde_json::Value {
    outcome_json_with(&r.outcome, json!({ "driver": r.driver.name() }))
}

fn print_report(chosen: &Chosen, scenario: &Scenario, pid: &PidChoice, runs: &[Tracked]) {
    println!("controller     {}", chosen.label);
    super::output::print_windows(scenario);
    println!("PID            t_s = {} s ({})", pid.ts, pid.why());
    println!("{:<8} {:>13} {:>6} {:>6}", "", "J", "Z", "D");
    for r in runs {
        let mark = match (r.outcome.valid, r.outcome.penalized) {
            (false, _) => "  invalid: non-finite control",
            (true, true) => "  penalized",
            _ => "",
        };
        println!(
            "{:<8} {:>13.6e} {:>6} {:>6}{mark}",
            r.driver.label(),
            r.outcome.j,
            r.outcome.zero_crossings,
            r.outcome.direction_changes
        );
    }
}
