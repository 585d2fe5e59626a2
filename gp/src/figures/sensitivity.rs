//! The sensitivity figure (the paper's Figure 11) and its data.
//!
//! Four panels: J of the evolved controller over the whole range of
//! factors and over the zoom range, then the same for the PID; one curve
//! per parameter (the same colour in every panel), log axes on both, the
//! paper's J_minPID as a dashed reference line.

use std::path::{Path, PathBuf};

use crate::analysis::sensitivity::{Parameter, Point, Rounding, RoundingCheck, Simulated, Study};
use crate::sim::pid::PAPER_J;

use super::chart::{Axis, Chart, Panel, ReferenceLine, Series};
use super::csv::{Cell, Table};
use super::{FigureError, FigureFiles, PALETTE, save};

fn colour(p: Parameter) -> plotters::style::RGBColor {
    let index = Parameter::ALL.iter().position(|&q| q == p).unwrap_or(0);
    PALETTE[index % PALETTE.len()]
}

/// The reference line of the paper's tuned PID.
pub fn paper_pid_line() -> ReferenceLine {
    ReferenceLine::new(format!("J_minPID (paper) {PAPER_J:e}"), PAPER_J)
}

/// The chart of the whole-range and zoom points.
pub fn chart(title: &str, whole: &[Point], zoom: &[Point], parameters: &[Parameter]) -> Chart {
    let mut panels = Vec::new();
    type Pick = fn(&Point) -> &Simulated;
    let subjects: [(&str, Pick); 2] = [("controller", |p| &p.controller), ("PID", |p| &p.pid)];
    for (who, pick) in subjects {
        for (range, points) in [("whole range", whole), ("zoom", zoom)] {
            let mut panel = Panel::new(
                &format!("J of the {who}, {range}"),
                Axis::log("factor on the parameter (1 = nominal)"),
                Axis::log("J"),
            );
            if let (Some(first), Some(last)) = (points.first(), points.last()) {
                let (lo, hi) = points
                    .iter()
                    .fold((first.factor, last.factor), |(lo, hi), p| {
                        (lo.min(p.factor), hi.max(p.factor))
                    });
                panel.x = panel.x.over(lo, hi);
            }
            panel.series = parameters
                .iter()
                .map(|&parameter| {
                    let curve = points
                        .iter()
                        .filter(|p| p.parameter == parameter)
                        .map(|p| (p.factor, pick(p).j()))
                        .collect();
                    Series::new(
                        parameter.symbol(),
                        parameter.symbol(),
                        colour(parameter),
                        curve,
                    )
                })
                .collect();
            panel.references.push(paper_pid_line());
            panels.push(panel);
        }
    }
    Chart {
        columns: 2,
        panel_size: (760, 440),
        ..Chart::new(title, panels)
    }
}

/// One row per point: which grid, the parameter and factor, then J, zero
/// crossings, direction changes and penalty of the controller and of the PID, and why the
/// settings were refused if they were.
pub fn table(whole: &[Point], zoom: &[Point]) -> Table {
    let mut table = Table::new(&[
        "grid",
        "parameter",
        "factor",
        "controller_j",
        "controller_zero_crossings",
        "controller_direction_changes",
        "controller_penalized",
        "pid_j",
        "pid_zero_crossings",
        "pid_direction_changes",
        "pid_penalized",
        "setting_error",
    ]);
    for (grid, points) in [("whole", whole), ("zoom", zoom)] {
        for p in points {
            let mut row: Vec<Cell> =
                vec![grid.into(), p.parameter.symbol().into(), p.factor.into()];
            for s in [&p.controller, &p.pid] {
                match s.outcome() {
                    Some(o) => row.extend([
                        o.j.into(),
                        o.zero_crossings.into(),
                        o.direction_changes.into(),
                        o.penalized.into(),
                    ]),
                    None => row.extend([f64::NAN.into(), "".into(), "".into(), "".into()]),
                }
            }
            // The CSV has no quoting: the reason keeps its words, not its commas.
            let reason = p.controller.setting_error().unwrap_or_default();
            row.push(reason.replace(',', ";").as_str().into());
            table.push(row);
        }
    }
    table
}

/// The rounding check as a table: one row per controller and parameter.
fn rounding_table(rounding: &Rounding) -> Table {
    let mut table = Table::new(&[
        "controller",
        "parameter",
        "j_minus",
        "j",
        "j_plus",
        "zero_crossings_minus",
        "zero_crossings",
        "zero_crossings_plus",
        "direction_changes_minus",
        "direction_changes",
        "direction_changes_plus",
        "relative_change",
        "penalty_flips",
        "fragile",
    ]);
    let rows: [(&str, &[RoundingCheck]); 2] =
        [("controller", &rounding.controller), ("pid", &rounding.pid)];
    for (who, checks) in rows {
        for c in checks {
            table.push(vec![
                who.into(),
                c.parameter.symbol().into(),
                c.j[0].into(),
                c.j[1].into(),
                c.j[2].into(),
                c.zero_crossings[0].into(),
                c.zero_crossings[1].into(),
                c.zero_crossings[2].into(),
                c.direction_changes[0].into(),
                c.direction_changes[1].into(),
                c.direction_changes[2].into(),
                c.relative_change.into(),
                c.penalty_flips.into(),
                c.fragile().into(),
            ]);
        }
    }
    table
}

/// The files [`write()`] leaves.
#[derive(Clone, Debug)]
pub struct Written {
    pub figure: FigureFiles,
    pub csv: PathBuf,
    pub rounding_csv: PathBuf,
}

/// Writes `sensitivity.svg`/`.png`, `sensitivity.csv` and `sensitivity-rounding.csv` in `dir`.
pub fn write(title: &str, study: &Study, dir: &Path) -> Result<Written, FigureError> {
    let figure = save(
        &chart(title, &study.whole, &study.zoom, &study.parameters),
        dir,
        "sensitivity",
    )?;
    let written = Written {
        figure,
        csv: dir.join("sensitivity.csv"),
        rounding_csv: dir.join("sensitivity-rounding.csv"),
    };
    for (table, path) in [
        (table(&study.whole, &study.zoom), &written.csv),
        (rounding_table(&study.rounding), &written.rounding_csv),
    ] {
        table.write(path).map_err(|source| FigureError::Write {
            path: path.clone(),
            source,
        })?;
    }
    Ok(written)
}
