//! Output helpers every subcommand shares: one-line JSON, the lines of a
//! closed-loop simulation's outcome and of the windows its J covers, the
//! trace CSV, warnings about pointless settings.

use std::path::Path;

use gp::sim::{Scenario, TraceRow};

/// Prints a JSON value on one line.
pub(super) fn print_json(value: &serde_json::Value) {
    println!("{value}");
}

/// One closed-loop outcome as JSON: `Outcome`'s own serialization (`j`,
/// `mse` with +∞ as `null`, `zero_crossings`, `direction_changes`,
/// `penalized`, `valid`), the one every command prints.
pub(super) fn outcome_json(o: &gp::sim::Outcome) -> serde_json::Value {
    serde_json::to_value(o).expect("an outcome serializes")
}

/// An outcome as [`outcome_json`] writes it, with the keys of `extra` added.
pub(super) fn outcome_json_with(
    o: &gp::sim::Outcome,
    extra: serde_json::Value,
) -> serde_json::Value {
    with_keys(outcome_json(o), extra)
}

/// The JSON object `value` with the keys of the object `extra` added.
pub(super) fn with_keys(
    mut value: serde_json::Value,
    extra: serde_json::Value,
) -> serde_json::Value {
    if let (Some(object), serde_json::Value::Object(extra)) = (value.as_object_mut(), extra) {
        object.extend(extra);
    }
    value
}

/// The report lines of one closed-loop simulation.
pub(super) fn print_outcome(outcome: &gp::sim::Outcome) {
    let mark = if outcome.penalized {
        "  (penalized)"
    } else {
        ""
    };
    println!("J              {:.6e}{mark}", outcome.j);
    println!("MSE            {:.6e}", outcome.mse);
    println!("zero crossings {}", outcome.zero_crossings);
    println!("dir. changes   {}", outcome.direction_changes);
    if !outcome.valid {
        println!("invalid        the controller produced a non-finite control; J = +inf");
    }
}

/// The line saying which trajectory was simulated and which windows J covers.
pub(super) fn print_windows(scenario: &Scenario) {
    let windows: Vec<String> = scenario
        .window_seconds()
        .iter()
        .map(|[a, b]| format!("({a}, {b}]"))
        .collect();
    println!(
        "J covers       {} s of the {} trajectory ({} s)",
        windows.join(" ∪ "),
        scenario.params().trajectory.kind.name(),
        scenario.trajectory().duration()
    );
}

/// The windows J covers, as `[[a, b], …]` in seconds.
pub(super) fn windows_json(scenario: &Scenario) -> serde_json::Value {
    serde_json::json!(scenario.window_seconds())
}

/// Writes a per-cycle trace as CSV, atomically.
pub(super) fn write_trace(path: &Path, rows: &[TraceRow]) -> anyhow::Result<()> {
    let mut buf = Vec::new();
    gp::sim::write_trace_csv(rows, &mut buf)?;
    gp::runs::atomic_file::write_atomic(path, &buf)?;
    Ok(())
}

/// Prints each warning about pointless settings on stderr.
pub(super) fn warn_pointless(servo: &gp::sim::params::ServoParams) {
    for warning in servo.warnings() {
        eprintln!("servogp: warning: {warning}");
    }
}
