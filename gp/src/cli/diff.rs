//! `servogp diff A B`: compare two controllers, by what they do to the servo
//! first, then by their canonical forms.
//!
//! Both canonical forms (the trees whose J is the fitness) are simulated on
//! the one scenario the servo options choose, with the reference
//! interpreter, as `eval` does; the report leads with the J of each and the
//! largest difference between their controls along the trajectory, then
//! shows the linear parts as a table and the nonlinear parts by structure
//! (`codegen::compare`).

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use codegen::compare::diff::CanonicalDiff;
use gp::eval::Backend;
use gp::eval::evaluator::simulate_traced_with;
use gp::json_float::number_or_null;
use gp::sim::params::TrajectoryKind;
use gp::sim::{ControlDifference, Outcome, Scenario, largest_control_difference};

use super::load::load;
use super::output::print_json;
use super::servo_args::ServoArgs;

#[derive(Debug, Args)]
pub struct DiffArgs {
    /// First controller: an s-expression, a .sexp file, a run directory or an emitted .rs.
    a: String,
    /// Second controller, in any of the same forms.
    b: String,
    #[command(flatten)]
    servo: ServoArgs,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    json: bool,
}

/// What the two controllers do on one scenario.
struct Behaviour {
    scenario: Where,
    a: Outcome,
    b: Outcome,
    largest: Option<ControlDifference>,
}

/// The scenario, named for the report.
#[derive(serde::Serialize)]
struct Where {
    config: String,
    /// A built-in trajectory's name or the CSV file.
    trajectory: String,
    sensor: String,
    cycles: usize,
}

/// Exit code 0 when the canonical forms are equal, 1 when they differ (2 on error, like `diff`).
pub fn run(a: DiffArgs) -> anyhow::Result<ExitCode> {
    let left = load(&a.a)?;
    let right = load(&a.b)?;
    let scenario = a.servo.scenario()?;
    let (ca, cb) = (
        codegen::simplify(&left.tree),
        codegen::simplify(&right.tree),
    );
    let d = codegen::compare::diff::diff(&ca, &cb, &left.label, &right.label);
    // `to_tree` of a canonical form is `gp::eval::fitness_tree`, without simplifying again.
    let traced =
        |c: &codegen::Canonical| simulate_traced_with(&scenario, &c.to_tree(), Backend::Interp);
    let (outcome_a, trace_a) = traced(&ca);
    // Equal canonical forms behave alike bit for bit: one simulation serves both.
    let run_b = (!d.equal).then(|| traced(&cb));
    let (outcome_b, trace_b) = match &run_b {
        Some((outcome, trace)) => (*outcome, trace.as_slice()),
        None => (outcome_a, trace_a.as_slice()),
    };
    let behaviour = Behaviour {
        scenario: describe(&a.servo, &scenario),
        a: outcome_a,
        b: outcome_b,
        largest: largest_control_difference(&trace_a, trace_b),
    };
    if a.json {
        print_json(&report_json(&d, &ca, &cb, &behaviour));
    } else {
        print!("{}\n{}\n{}", d.header(), render(&behaviour), d.forms());
    }
    Ok(if d.equal {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The scenario's names: configuration (with the file and settings laid
/// over it), trajectory, sensor, and its cycles.
fn describe(servo: &ServoArgs, scenario: &Scenario) -> Where {
    let mut parts: Vec<String> = servo.config.iter().cloned().collect();
    parts.extend(servo.config_file.iter().map(|f| f.display().to_string()));
    if parts.is_empty() {
        parts.push(gp::runs::config::DEFAULT_PRESET.to_string());
    }
    parts.extend(servo.overrides.iter().cloned());
    let params = scenario.params();
    Where {
        config: parts.join(" + "),
        trajectory: match (&params.trajectory.kind, &params.trajectory.csv) {
            (TrajectoryKind::Csv, Some(path)) => path.display().to_string(),
            (kind, _) => kind.name().to_string(),
        },
        sensor: params.sensor.kind.name().to_string(),
        cycles: scenario.cycles(),
    }
}

/// The behaviour section of the report.
fn render(b: &Behaviour) -> String {
    let w = &b.scenario;
    let mut out = format!(
        "behaviour on {}: trajectory {}, sensor {}, {} cycles\n",
        w.config, w.trajectory, w.sensor, w.cycles
    );
    out.push_str(&format!(
        "     {:<13}  {:<13}  zero crossings, direction changes\n",
        "J", "MSE"
    ));
    for (side, o) in [("A", &b.a), ("B", &b.b)] {
        let note = match (o.valid, o.penalized) {
            (false, _) => "  (invalid: a non-finite control stopped the run)",
            (true, true) => "  (penalized)",
            (true, false) => "",
        };
        out.push_str(&format!(
            "  {side}  {:<13.6e}  {:<13.6e}  {}, {}{note}\n",
            o.j, o.mse, o.zero_crossings, o.direction_changes
        ));
    }
    match &b.largest {
        Some(l) if l.difference == 0.0 => {
            out.push_str("  u_A = u_B in every cycle\n");
        }
        Some(l) => out.push_str(&format!(
            "  largest |u_B - u_A| = {:.6e} at t = {} s (cycle {}: u_A = {:.6e}, u_B = {:.6e})\n",
            l.difference,
            seconds(l.t),
            l.cycle,
            l.a,
            l.b,
        )),
        None => out.push_str("  largest |u_B - u_A|: no cycle where both controls are finite\n"),
    }
    out
}

/// A time in seconds with at most six decimals, without trailing zeros.
fn seconds(t: f64) -> String {
    let text = format!("{t:.6}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The report as one JSON object.
fn report_json(
    d: &CanonicalDiff,
    ca: &codegen::Canonical,
    cb: &codegen::Canonical,
    b: &Behaviour,
) -> serde_json::Value {
    let terms: Vec<_> = d
        .terms
        .iter()
        .map(|t| {
            json!({
                "signal": t.signal.name(),
                "delay": t.delay,
                "a": t.a.map(number_or_null),
                "b": t.b.map(number_or_null),
                "difference": number_or_null(t.difference()),
            })
        })
        .collect();
    json!({
        "equal": d.equal,
        "behaviour": {
            "scenario": b.scenario,
            "a": b.a,
            "b": b.b,
            "largest_control_difference": b.largest,
        },
        "constant": [number_or_null(d.constant.0), number_or_null(d.constant.1)],
        "a": ca.to_string(),
        "b": cb.to_string(),
        "linear": terms,
        "nonlinear_equal": d.nonlinear_equal,
        "nonlinear_nodes": [d.nonlinear_sizes.0, d.nonlinear_sizes.1],
        "structure": d.structure,
    })
}
