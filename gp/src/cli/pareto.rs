//! `servogp pareto`: a run's hall of fame, the Pareto front of J and
//! complexity it wrote to `pareto.json` (docs/model.md §13.6), as a table
//! and as a figure beside the PID and the paper's J_minPID.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use gp::figures::pareto::{PidLine, write};
use gp::json_float::number_or_null;
use gp::runs::pareto::ParetoMember;
use gp::sim::Scenario;
use gp::sim::pid::{PAPER_J, PAPER_TS, at_ts_training};

use super::controller_args::{MemberArgs, PID_TS_HELP, PidTs, load_run, pid_choice, read_front_of};
use super::output::print_json;
use super::servo_args::ServoArgs;

/// The widest expression the table prints whole (`--json` and the files hold every one).
const TABLE_EXPR_CHARS: usize = 60;

#[derive(Debug, Args)]
pub struct ParetoArgs {
    /// A run directory made with gp.hall_of_fame = true.
    #[arg(long, value_name = "DIR")]
    run: PathBuf,
    /// Folder for the figure (pareto-front.svg, .png) and its data
    /// (pareto-front.csv); created if missing (default: the run directory).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[arg(long, value_name = "SECONDS|best", allow_negative_numbers = true, help = PID_TS_HELP)]
    pid_ts: Option<PidTs>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: ParetoArgs) -> anyhow::Result<ExitCode> {
    let chosen = load_run(&a.run, &MemberArgs::default())?;
    let record = chosen.run.as_ref().context("--run: a run directory")?;
    let flag = format!("--run {}", a.run.display());
    let members = read_front_of(&a.run, record, &flag)?;
    // The PID on the run's own servo, as the front's J were scored.
    let servo = ServoArgs::default();
    let config = servo.run_config_for(&chosen)?;
    let training = Scenario::training(&config.servo).context("cannot set up the simulation")?;
    let pid = pid_choice(a.pid_ts, &servo, &chosen)?;
    let pid_line = PidLine {
        ts: pid.ts,
        j: at_ts_training(&training, pid.ts).outcome.j,
    };
    let out = a.out.clone().unwrap_or_else(|| a.run.clone());
    std::fs::create_dir_all(&out)
        .with_context(|| format!("--out: cannot create {}", out.display()))?;
    let title = format!(
        "Pareto front of run {} seed {} ({} trajectory, {} sensor)",
        record.config.name,
        record.seed,
        config.servo.trajectory.kind.name(),
        config.servo.sensor.kind.name()
    );
    let files = write(&title, &members, pid_line, &out)?;

    if a.json {
        print_json(&json!({
            "run": a.run,
            "members": members,
            "pid": pid.json_with(json!({"j": number_or_null(pid_line.j)})),
            "paper_pid": {"ts": PAPER_TS, "j": PAPER_J},
            "files": files,
        }));
    } else {
        print_table(&members);
        println!(
            "PID            t_s = {} s ({}): J = {:.6e}",
            pid.ts,
            pid.why(),
            pid_line.j
        );
        println!("paper          J_minPID = {PAPER_J:e} at t_s = {PAPER_TS} s (reference only)");
        println!("figure         {} and .png", files.svg.display());
        println!("data           {}", files.csv.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The members as a table, simplest first; long expressions cut short.
fn print_table(members: &[ParetoMember]) {
    if members.is_empty() {
        println!("the Pareto front has no members");
        return;
    }
    let counted = members.iter().any(|m| m.direction_changes.is_some());
    let d_head = if counted {
        format!("{:>6} ", "D")
    } else {
        String::new()
    };
    println!(
        "{:>5} {:>6} {:>6} {:>13} {:>13} {:>6} {d_head}{:>5}  expr",
        "index", "nodes", "size", "J", "MSE", "Z", "gen"
    );
    for m in members {
        let d = match (counted, m.direction_changes) {
            (true, Some(d)) => format!("{d:>6} "),
            (true, None) => format!("{:>6} ", ""),
            (false, _) => String::new(),
        };
        let expr: String = if m.expr.chars().count() > TABLE_EXPR_CHARS {
            let head: String = m.expr.chars().take(TABLE_EXPR_CHARS - 1).collect();
            format!("{head}…")
        } else {
            m.expr.clone()
        };
        println!(
            "{:>5} {:>6} {:>6} {:>13.6e} {:>13.6e} {:>6} {d}{:>5}  {expr}",
            m.index, m.complexity, m.size, m.j, m.mse, m.zero_crossings, m.generation
        );
    }
    println!("(--pareto N or --max-nodes K with --run picks a member in the other commands)");
}
