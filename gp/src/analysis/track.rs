//! Tracking of one trajectory by an evolved controller, by the PID and,
//! optionally, by the two switched (the paper's Figures 10, 12 and 16): the
//! traces and outcomes that `servogp track` draws and reports.

use codegen::{Interpreter, Tree};

use crate::analysis::switched::{Intervals, Switched};
use crate::sim::closed_loop::{TraceRow, simulate_traced};
use crate::sim::fitness::Outcome;
use crate::sim::pid::{Pid, PidGains};
use crate::sim::scenario::Scenario;

/// Which controller drove a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Driver {
    /// The evolved controller alone.
    Evolved,
    /// The PID alone.
    Pid,
    /// The PID in the switch intervals, the evolved controller elsewhere.
    Switched,
}

impl Driver {
    /// The short name used in files and classes (`gp`, `pid`, `pid_gp`).
    pub fn name(self) -> &'static str {
        match self {
            Driver::Evolved => "gp",
            Driver::Pid => "pid",
            Driver::Switched => "pid_gp",
        }
    }

    /// The name in legends and reports.
    pub fn label(self) -> &'static str {
        match self {
            Driver::Evolved => "GP",
            Driver::Pid => "PID",
            Driver::Switched => "PID+GP",
        }
    }
}

/// One closed-loop run with its trace.
#[derive(Clone, Debug)]
pub struct Tracked {
    pub driver: Driver,
    pub outcome: Outcome,
    pub rows: Vec<TraceRow>,
}

/// The evolved controller `tree` (as given: pass its fitness form for the
/// fitness's J), the PID of `gains`, and, when `switch` is given, the two
/// switched; each on `scn`, traced.
pub fn track(
    scn: &Scenario,
    tree: &Tree,
    gains: PidGains,
    switch: Option<&Intervals>,
) -> Vec<Tracked> {
    let period = scn.params().clock.control_period;
    let run = |driver: Driver, (outcome, rows): (Outcome, Vec<TraceRow>)| Tracked {
        driver,
        outcome,
        rows,
    };
    let mut out = vec![
        run(
            Driver::Evolved,
            simulate_traced(scn, &mut Interpreter::new(tree)),
        ),
        run(
            Driver::Pid,
            simulate_traced(scn, &mut Pid::new(gains, period)),
        ),
    ];
    if let Some(intervals) = switch {
        let mut evolved = Interpreter::new(tree);
        let mut pid = Pid::new(gains, period);
        let mut switched = Switched::new(&mut evolved, &mut pid, intervals, period);
        out.push(run(Driver::Switched, simulate_traced(scn, &mut switched)));
    }
    out
}
