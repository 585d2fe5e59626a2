//! The captions of the report's tables and figures: for each, what the
//! paper reported (docs/model.md §10.1 and docs/paper/tables.toml) and what
//! this experiment gave, in a sentence or two.

use super::data::{ConfigRuns, TableKind};
use super::paper::PaperTables;
use super::tables::{Table, format_j};

/// What the paper's table says, then what ours counts.
pub fn table(table: &Table, paper: &PaperTables) -> String {
    let p = paper.table(table.kind);
    let paper_better: Vec<String> = p
        .configs
        .iter()
        .filter_map(|c| c.better_than_j_min_pid.map(|n| format!("{} {n}", c.name)))
        .collect();
    let said = match table.kind {
        TableKind::Ideal => format!(
            "Paper (Table 4, 15 configurations × 100 runs, ideal sensors): runs better than J_minPID = 9.5e-6: {}; the mean is worse than the PID for every configuration; the best runs are NA02 (3.94e-22) and F02 (1.03e-21).",
            paper_better.join(", ")
        ),
        TableKind::Real => format!(
            "Paper (Table 5, 12 configurations × 100 runs, real sensors): no run below 1e-10; runs better than J_minPID: {}; the best runs are in NA01b–NA03b.",
            paper_better.join(", ")
        ),
    };
    let ours: Vec<String> = table
        .columns
        .iter()
        .map(|c| {
            let below_paper = c
                .better
                .iter()
                .find(|(r, _)| r.key == "paper_j_min_pid")
                .map_or(0, |(_, n)| *n);
            format!(
                "{} {below_paper} of {}{}",
                c.name,
                c.counted,
                c.min
                    .map_or(String::new(), |m| format!(" (best {})", format_j(m)))
            )
        })
        .collect();
    format!(
        "{said} Here: runs below the paper's J_minPID: {}. Our own PID is a different reference under this model (docs/model.md §10.3), counted in rows (a) and (b).",
        ours.join(", ")
    )
}

/// The strip plot's caption (Figure 7 or 15).
pub fn strip(kind: TableKind, configs: &[&ConfigRuns]) -> String {
    let said = match kind {
        TableKind::Ideal => {
            "Paper (Figure 7): the best-of-run J of every run per configuration on a log scale, with each configuration's mean and minimum and the PID line; J spans many decades, the best 3.94e-22 (NA02)."
        }
        TableKind::Real => {
            "Paper (Figure 15): the same for F01–03 and NA01–03 with real sensors, scenarios a and b; no run below 1e-10."
        }
    };
    let best = configs
        .iter()
        .filter_map(|c| c.best_run().map(|r| (c, r)))
        .min_by(|a, b| a.1.record.best.j.total_cmp(&b.1.record.best.j));
    let ours = match best {
        Some((c, r)) => format!(
            "Here: {} runs; the best is {} r{:03} with J = {}. Dots: runs (spread sideways); red and green bars: our mean and minimum; dark diamonds at a column's centre: the paper's mean and minimum, where its table gives them legibly ({}); dashed half bars: our PID under each configuration's servo, t_s = 0.57 s on the left half of a column and the sweep minimum on the right, marked by a triangle at the plot's edge when it lies more than 8 decades beyond the other values (the legend says so); the dashed line across: the paper's J_minPID.",
            configs.iter().map(|c| c.finished.len()).sum::<usize>(),
            c.config.name,
            r.rep,
            format_j(r.record.best.j),
            match kind {
                TableKind::Ideal => "Table 4 gives minima, its means are garbled",
                TableKind::Real => "Table 5 gives means, its minima are garbled",
            }
        ),
        None => "Here: no finished run yet.".into(),
    };
    format!("{said} {ours}")
}

/// Whether a run was still improving: its best J fell during the last
/// tenth of its generations.
fn still_improving(c: &ConfigRuns) -> (usize, usize) {
    let improving = c
        .finished
        .iter()
        .filter(|r| {
            let g = &r.record.per_generation;
            let last = g.len().saturating_sub(1);
            let from = last * 9 / 10;
            last > from && g[last].best_j < g[from].best_j
        })
        .count();
    (improving, c.finished.len())
}

/// The learning curves' caption (Figure 8).
pub fn learning(configs: &[&ConfigRuns]) -> String {
    let ours: Vec<String> = configs
        .iter()
        .map(|c| {
            let (improving, n) = still_improving(c);
            format!(
                "{}: {improving} of {n} runs improved their best J during the last tenth of their generations",
                c.config.name
            )
        })
        .collect();
    format!(
        "Paper (Figure 8): best J per generation of every run, NA02 (a) and NAVC02 (b); NAVC02 learns far worse, and many NA02 runs still improve at generation 500. Here, a colour per run (the legend names its repetition), the paper's J_minPID dashed and our PID at t_s = 0.57 s dotted: {}.",
        ours.join("; ")
    )
}

/// The bloat figure's caption.
pub fn bloat(configs: &[&ConfigRuns]) -> String {
    let ours: Vec<String> = configs
        .iter()
        .map(|c| {
            let last: Vec<f64> = c
                .finished
                .iter()
                .filter_map(|r| r.record.per_generation.last().map(|s| s.mean_size))
                .collect();
            let (lo, hi) = last
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            if last.is_empty() {
                format!("{}: no finished run", c.config.name)
            } else {
                format!(
                    "{}: {:.0} … {:.0} nodes in the last generation",
                    c.config.name, lo, hi
                )
            }
        })
        .collect();
    format!(
        "Paper: not reported (it names no size limit beyond depth 17). Here, the mean tree size per generation of every run: {}.",
        ours.join("; ")
    )
}

/// The timing figure's caption.
pub fn timing(configs: &[ConfigRuns]) -> String {
    let runs: Vec<_> = configs.iter().flat_map(|c| &c.finished).collect();
    if runs.is_empty() {
        return "Paper: almost 500 000 evaluations per run of 1000 × 500. Here: no finished run yet.".into();
    }
    let n = runs.len() as f64;
    let wall = runs.iter().map(|r| r.record.timing.wall_s).sum::<f64>() / n;
    let evaluations = runs
        .iter()
        .map(|r| r.record.evaluations as f64)
        .sum::<f64>()
        / n;
    format!(
        "Paper: almost 500 000 evaluations per run of 1000 × 500 (no times given). Here: {:.0} controllers simulated per run on average (copies are not simulated again), {:.1} s of wall time per run on average over {} runs.",
        evaluations,
        wall,
        runs.len()
    )
}
