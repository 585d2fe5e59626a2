//! `servogp sensitivity`: J of a controller and of the PID as each servo
//! parameter is scaled, as a figure (SVG, PNG) and CSV, with the check of
//! whether J depends on the last bit of a parameter.

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::analysis::sensitivity::{Parameter, Point, Study, Subjects, log_grid};
use gp::eval::{Backend, fitness_tree};
use gp::figures;
use gp::json_float::number_or_null;
use gp::sim::pid::PidGains;

use super::controller_args::{ControllerArgs, OutputArgs, PID_TS_HELP, PidTs, pid_choice};
use super::output::{outcome_json, print_json};
use super::progress::StepProgress;
use super::servo_args::ServoArgs;

#[derive(Debug, Args)]
pub struct SensitivityArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    servo: ServoArgs,
    /// Factors FROM:TO on each parameter, on a log grid.
    #[arg(long, value_name = "FROM:TO", default_value = "0.1:10")]
    range: String,
    /// The zoomed range FROM:TO (its own grid of as many points).
    #[arg(long, value_name = "FROM:TO", default_value = "0.5:2")]
    zoom: String,
    /// Points per grid.
    #[arg(long, value_name = "N", default_value_t = 41)]
    points: usize,
    /// (The PID's gains stay those of the nominal plant at every factor.)
    #[arg(long, value_name = "SECONDS|best", allow_negative_numbers = true, help = PID_TS_HELP)]
    pid_ts: Option<PidTs>,
    #[command(flatten)]
    output: OutputArgs,
}

/// Parses `FROM:TO` for `flag`.
pub(super) fn parse_range(flag: &str, text: &str) -> anyhow::Result<(f64, f64)> {
    let parsed = text
        .split_once(':')
        .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)));
    parsed.ok_or_else(|| anyhow::anyhow!("{flag}: `{text}` is not FROM:TO, e.g. 0.1:10"))
}

pub fn run(a: SensitivityArgs) -> anyhow::Result<ExitCode> {
    let chosen = a.controller.load()?;
    let config = a.servo.run_config_for(&chosen)?;
    let grid = |flag: &str, text: &str| -> anyhow::Result<Vec<f64>> {
        let (from, to) = parse_range(flag, text)?;
        log_grid(from, to, a.points).map_err(|e| anyhow::anyhow!(e.for_flags(flag, "--points")))
    };
    let (whole_grid, zoom_grid) = (grid("--range", &a.range)?, grid("--zoom", &a.zoom)?);
    // The nominal servo must run: a failure here is the user's settings, not a factor.
    let scenario = gp::sim::Scenario::new(&config.servo)
        .map_err(|e| anyhow::anyhow!("cannot set up the simulation: {e}"))?;
    let out = a.output.create()?;
    let pid = pid_choice(a.pid_ts, &a.servo, &chosen)?;
    let tree = fitness_tree(&chosen.tree);
    let subjects = Subjects {
        nominal: &config.servo,
        controller: &tree,
        backend: Backend::default(),
        pid: PidGains::from_settling_time(pid.ts, &scenario.params().plant),
    };
    let parameters = Parameter::applicable(&config.servo);

    let progress = StepProgress::new(
        "points",
        Subjects::study_len(&parameters, &whole_grid, &zoom_grid),
    );
    let study = subjects.study(parameters, &whole_grid, &zoom_grid, &|| progress.step());
    progress.finish();

    let title = format!(
        "{}: J as one parameter is scaled ({} sensor; PID t_s = {} s, gains of the nominal plant)",
        chosen.label,
        config.servo.sensor.kind.name(),
        pid.ts
    );
    let written = figures::sensitivity::write(&title, &study, out)?;
    let (files, csv, rounding_csv) = (&written.figure, &written.csv, &written.rounding_csv);
    let Study {
        parameters,
        whole,
        zoom,
        rounding,
    } = study;

    let nominal = whole
        .iter()
        .find(|p| p.factor == 1.0)
        .or_else(|| zoom.iter().find(|p| p.factor == 1.0));
    let fragile = rounding.fragile_parameters();
    if a.output.json {
        print_json(&json!({
            "controller": chosen.label,
            "sensor": config.servo.sensor.kind.name(),
            "pid": pid.json(),
            "parameters": parameters.iter().map(|p| json!({"symbol": p.symbol(), "key": p.key()})).collect::<Vec<_>>(),
            "nominal": nominal.map(|p| json!({"controller_j": number_or_null(p.controller.j()), "pid_j": number_or_null(p.pid.j())})),
            "whole": points_json(&whole),
            "zoom": points_json(&zoom),
            "rounding": rounding,
            "depends_on_last_bit": !fragile.is_empty(),
            "fragile_parameters": fragile.iter().map(|p| p.symbol()).collect::<Vec<_>>(),
            "files": {"svg": files.svg, "png": files.png, "csv": csv, "rounding_csv": rounding_csv},
        }));
        return Ok(ExitCode::SUCCESS);
    }
    println!("controller     {}", chosen.label);
    println!(
        "PID            t_s = {} s ({}), gains kept for every factor",
        pid.ts,
        pid.why()
    );
    if let Some(p) = nominal {
        println!(
            "nominal J      controller {:.6e}, PID {:.6e}",
            p.controller.j(),
            p.pid.j()
        );
    }
    println!(
        "{:<6} {:>24} {:>24}",
        "", "controller J (min … max)", "PID J (min … max)"
    );
    for &parameter in &parameters {
        let of = |pick: fn(&Point) -> f64| {
            span(whole.iter().filter(|p| p.parameter == parameter).map(pick))
        };
        println!(
            "{:<6} {:>24} {:>24}",
            parameter.symbol(),
            of(|p| p.controller.j()),
            of(|p| p.pid.j())
        );
    }
    if fragile.is_empty() {
        println!(
            "rounding       J moves by at most {:.1e} (relative) when a parameter is scaled by 1 ± 1e-12: it does not depend on the last bit",
            rounding
                .controller
                .iter()
                .map(|c| c.relative_change)
                .fold(0.0, f64::max)
        );
    } else {
        let names: Vec<&str> = fragile.iter().map(|p| p.symbol()).collect();
        println!(
            "rounding       WARNING: J depends on the last bit of {}: scaled by 1 ± 1e-12 it moves beyond 1e-6 or changes its zero crossings (or the direction changes the penalty counts). \
             Another CPU or libm may score this controller differently; it is not one an engineer can rely on.",
            names.join(", ")
        );
    }
    println!("figure         {} and .png", files.svg.display());
    println!(
        "data           {}, {}",
        csv.display(),
        rounding_csv.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `min … max` of the finite values, or a note when none is.
fn span(values: impl Iterator<Item = f64>) -> String {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() {
        format!("{lo:.2e} … {hi:.2e}")
    } else {
        "none finite".into()
    }
}

fn points_json(points: &[Point]) -> serde_json::Value {
    json!(
        points
            .iter()
            .map(|p| json!({
                "parameter": p.parameter.symbol(),
                "factor": p.factor,
                "controller": p.controller.outcome().map(outcome_json),
                "pid": p.pid.outcome().map(outcome_json),
                "setting_error": p.controller.setting_error(),
            }))
            .collect::<Vec<_>>()
    )
}
