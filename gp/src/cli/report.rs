//! Report helpers every subcommand shares: one-line JSON and the lines of a
//! closed-loop simulation's outcome.

/// Prints a JSON value on one line.
pub(super) fn print_json(value: &serde_json::Value) {
    println!("{value}");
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
    if !outcome.valid {
        println!("invalid        the controller produced a non-finite control; J = +inf");
    }
}
