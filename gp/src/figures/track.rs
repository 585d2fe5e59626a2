//! The tracking figure (the paper's Figures 10, 12 and 16) and its data.
//!
//! Rows: the position error p_ref − p, then the control u; columns: the
//! whole trajectory, then each fitness window shorter than the trajectory
//! (at most three), zoomed. Fitness windows are shaded on the whole-run
//! panels; with switching, the PID's intervals are shaded instead.

use crate::analysis::switched::Intervals;
use crate::analysis::track::{Driver, Tracked};
use crate::sim::closed_loop::TraceRow;
use crate::sim::scenario::Scenario;

use super::chart::{Axis, Chart, Panel, Series, Span};
use super::csv::{Cell, Table};
use super::{FigureError, FigureFiles, PALETTE, save};

/// Zoom panels drawn at most.
const MAX_ZOOMS: usize = 3;

fn colour(driver: Driver) -> plotters::style::RGBColor {
    match driver {
        Driver::Evolved => PALETTE[0],
        Driver::Pid => PALETTE[1],
        Driver::Switched => PALETTE[2],
    }
}

/// The chart of `runs` on `scn`; `switch` shades the PID's intervals.
pub fn chart(title: &str, scn: &Scenario, runs: &[Tracked], switch: Option<&Intervals>) -> Chart {
    let duration = scn.trajectory().duration();
    let zooms: Vec<[f64; 2]> = scn
        .window_seconds()
        .iter()
        .copied()
        .filter(|[a, b]| b - a < duration)
        .take(MAX_ZOOMS)
        .collect();
    let (spans, span_label) = match switch {
        Some(intervals) => (
            intervals
                .as_slice()
                .iter()
                .map(|&(from, to)| Span { from, to })
                .collect(),
            "PID drives (PID+GP)",
        ),
        None => (
            scn.window_seconds()
                .iter()
                .map(|&[from, to]| Span { from, to })
                .collect(),
            "fitness windows",
        ),
    };
    let rows: [(&str, &str, Vec<Series>); 2] = [
        (
            "position error",
            "p_ref − p (m)",
            series(runs, "error", |r| r.error),
        ),
        (
            "control",
            "u (force / K)",
            series(runs, "control", |r| r.control),
        ),
    ];
    let mut panels = Vec::new();
    for (what, y_label, series) in rows {
        let mut whole = Panel::new(
            &format!("{what}, whole trajectory"),
            Axis::linear("t (s)").over(0.0, duration),
            Axis::linear(y_label),
        );
        whole.series = series.clone();
        whole.spans.clone_from(&spans);
        whole.span_label = span_label.to_string();
        panels.push(whole);
        for &[a, b] in &zooms {
            let mut zoom = Panel::new(
                &format!("{what}, fitness window ({a}, {b}] s"),
                Axis::linear("t (s)").over(a, b),
                Axis::linear(y_label),
            );
            zoom.series = series.clone();
            panels.push(zoom);
        }
    }
    Chart {
        columns: 1 + zooms.len(),
        panel_size: if zooms.is_empty() {
            (1100, 380)
        } else {
            (620, 380)
        },
        ..Chart::new(title, panels)
    }
}

/// One series per run of the quantity `value` of each trace row.
fn series(runs: &[Tracked], name: &str, value: fn(&TraceRow) -> f64) -> Vec<Series> {
    runs.iter()
        .map(|r| {
            Series::new(
                r.driver.name(),
                &format!("{} {name}", r.driver.label()),
                colour(r.driver),
                r.rows.iter().map(|row| (row.t, value(row))).collect(),
            )
        })
        .collect()
}

/// The data of the figure: per cycle, t and the reference, then for each
/// run its position, error and applied control, and whether the PID drove
/// (with switching). Runs that stopped early leave their later cells empty.
pub fn table(runs: &[Tracked], switch: Option<&Intervals>) -> Table {
    let mut header = vec!["t".to_string(), "reference".to_string()];
    for r in runs {
        for column in ["position", "error", "control"] {
            header.push(format!("{}_{column}", r.driver.name()));
        }
    }
    if switch.is_some() {
        header.push("pid_drives".into());
    }
    let mut table = Table::new(&header);
    let longest = runs.iter().map(|r| r.rows.len()).max().unwrap_or(0);
    let timeline = runs
        .iter()
        .find(|r| r.rows.len() == longest)
        .map_or(&[][..], |r| &r.rows[..]);
    for (k, base) in timeline.iter().enumerate() {
        let mut row: Vec<Cell> = vec![base.t.into(), base.reference.into()];
        for r in runs {
            match r.rows.get(k) {
                Some(x) => row.extend([x.position.into(), x.error.into(), x.control.into()]),
                None => row.extend(std::iter::repeat_n(Cell::Text(String::new()), 3)),
            }
        }
        if let Some(intervals) = switch {
            row.push(intervals.contains(base.t).into());
        }
        table.push(row);
    }
    table
}

/// Writes the figure as `DIR/STEM.svg` and `.png` and its data as `DIR/STEM.csv`.
pub fn write(
    title: &str,
    scn: &Scenario,
    runs: &[Tracked],
    switch: Option<&Intervals>,
    dir: &std::path::Path,
    stem: &str,
) -> Result<(FigureFiles, std::path::PathBuf), FigureError> {
    let files = save(&chart(title, scn, runs, switch), dir, stem)?;
    let csv = dir.join(format!("{stem}.csv"));
    table(runs, switch)
        .write(&csv)
        .map_err(|source| FigureError::Write {
            path: csv.clone(),
            source,
        })?;
    Ok((files, csv))
}
