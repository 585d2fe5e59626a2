//! The PID figures (the paper's Figure 4): J against the settling time,
//! and the response at chosen settling times, with their data.

use crate::sim::closed_loop::TraceRow;
use crate::sim::pid::{PAPER_J, PAPER_TS, SweepPoint};

use super::PALETTE;
use super::chart::{Axis, Chart, Panel, ReferenceLine, Series};
use super::csv::{Cell, Table};

/// The zoom of the response figure, seconds (the paper's Figure 4b).
pub const RESPONSE_ZOOM: (f64, f64) = (2.0, 4.0);

/// The class of the response at settling time `ts` (`ts0_57`).
fn ts_class(ts: f64) -> String {
    format!("ts{ts}").replace(['.', '-'], "_")
}

/// J(t_s) on a log axis, the minimum marked, the paper's J_minPID and t_s as references.
pub fn sweep_chart(title: &str, points: &[SweepPoint], best: &SweepPoint) -> Chart {
    let mut panel = Panel::new(
        "J of the PID against its settling time",
        Axis::linear("settling time t_s (s)"),
        Axis::log("J"),
    );
    panel.series.push(Series::new(
        "sweep",
        "J(t_s)",
        PALETTE[0],
        points.iter().map(|p| (p.ts, p.outcome.j)).collect(),
    ));
    // A short cross at the minimum, as its own series.
    let (x, y) = (best.ts, best.outcome.j);
    let dx = (points.last().map_or(1.0, |p| p.ts) - points.first().map_or(0.0, |p| p.ts)) / 150.0;
    panel.series.push(Series::new(
        "minimum",
        &format!("minimum {:.3e} at t_s = {} s", y, best.ts),
        PALETTE[1],
        vec![(x - dx, y), (x + dx, y), (x, y), (x, y * 3.0), (x, y / 3.0)],
    ));
    panel.references.push(ReferenceLine::new(
        format!("J_minPID (paper) {PAPER_J:e} at t_s = {PAPER_TS} s"),
        PAPER_J,
    ));
    Chart::new(title, vec![panel])
}

/// The data of the sweep.
pub fn sweep_table(points: &[SweepPoint]) -> Table {
    let mut table = Table::new(&[
        "ts",
        "j",
        "mse",
        "zero_crossings",
        "direction_changes",
        "penalized",
        "valid",
    ]);
    for p in points {
        let o = &p.outcome;
        table.push(vec![
            p.ts.into(),
            o.j.into(),
            o.mse.into(),
            o.zero_crossings.into(),
            o.direction_changes.into(),
            o.penalized.into(),
            o.valid.into(),
        ]);
    }
    table
}

/// The response at each settling time of `runs` (t_s and trace): reference
/// and position over the whole trajectory and over [`RESPONSE_ZOOM`], the
/// position error over the zoom, and the control signal.
pub fn response_chart(title: &str, runs: &[(f64, Vec<TraceRow>)]) -> Chart {
    let colour = |i: usize| PALETTE[i % (PALETTE.len() - 1)];
    let duration = runs
        .iter()
        .filter_map(|(_, rows)| rows.last().map(|r| r.t))
        .fold(0.0, f64::max);
    let reference = runs.first().map(|(_, rows)| {
        Series::new(
            "reference",
            "reference p_ref",
            PALETTE[PALETTE.len() - 1],
            rows.iter().map(|r| (r.t, r.reference)).collect(),
        )
        .dashed()
    });
    // One series per settling time of the quantity `value`.
    let per_ts = |what: &str, value: fn(&TraceRow) -> f64| -> Vec<Series> {
        runs.iter()
            .enumerate()
            .map(|(i, (ts, rows))| {
                Series::new(
                    &ts_class(*ts),
                    &format!("{what}, t_s = {ts} s"),
                    colour(i),
                    rows.iter().map(|r| (r.t, value(r))).collect(),
                )
            })
            .collect()
    };
    let positions = per_ts("position", |r| r.position);
    let mut whole = Panel::new(
        "reference and position",
        Axis::linear("t (s)").over(0.0, duration),
        Axis::linear("p (m)"),
    );
    // The reference goes on top: the well-tuned position would hide it.
    whole.series.extend(positions.iter().cloned());
    whole.series.extend(reference.clone());
    let mut panels = vec![whole];
    let (a, b) = RESPONSE_ZOOM;
    if duration >= b {
        let mut zoom = Panel::new(
            &format!("reference and position, zoom on [{a}, {b}] s"),
            Axis::linear("t (s)").over(a, b),
            Axis::linear("p (m)"),
        );
        zoom.series.extend(positions);
        zoom.series.extend(reference);
        panels.push(zoom);
        // On the ramp the positions lie on the reference; their error tells them apart.
        let mut error = Panel::new(
            &format!("position error, zoom on [{a}, {b}] s"),
            Axis::linear("t (s)").over(a, b),
            Axis::linear("p_ref − p (m)"),
        );
        error.series = per_ts("error", |r| r.error);
        panels.push(error);
    }
    let mut control = Panel::new(
        "control signal",
        Axis::linear("t (s)").over(0.0, duration),
        Axis::linear("u (force / K)"),
    );
    control.series = per_ts("control", |r| r.control);
    panels.push(control);
    Chart {
        panel_size: (1100, 320),
        ..Chart::new(title, panels)
    }
}

/// The data of the response figure: t, the reference, then position and control per t_s.
pub fn response_table(runs: &[(f64, Vec<TraceRow>)]) -> Table {
    let mut header = vec!["t".to_string(), "reference".to_string()];
    for (ts, _) in runs {
        header.push(format!("position_ts{ts}"));
        header.push(format!("control_ts{ts}"));
    }
    let mut table = Table::new(&header);
    let Some((_, first)) = runs.first() else {
        return table;
    };
    for (k, row) in first.iter().enumerate() {
        let mut cells: Vec<Cell> = vec![row.t.into(), row.reference.into()];
        for (_, rows) in runs {
            match rows.get(k) {
                Some(r) => cells.extend([r.position.into(), r.control.into()]),
                None => cells.extend([Cell::Text(String::new()), Cell::Text(String::new())]),
            }
        }
        table.push(cells);
    }
    table
}
