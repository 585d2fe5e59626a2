//! The hall-of-fame figure (`servogp pareto`) and its data: J against
//! complexity for a run's Pareto front (docs/model.md §13.6).
//!
//! One panel, J on a log axis over the simplified nodes. The front is drawn
//! as a step line, the lowest J within each node budget (a budget between
//! two members buys only the simpler one), with a dot per member. The PID
//! beside the run (its t_s in the label) is a dashed line of its own
//! colour, the paper's J_minPID the dashed grey reference line.

use std::path::{Path, PathBuf};

use crate::runs::pareto::ParetoMember;
use crate::sim::pid::PAPER_J;

use super::chart::{Axis, Chart, Panel, Series};
use super::csv::{Cell, Table};
use super::sensitivity::paper_pid_line;
use super::{FigureError, FigureFiles, PALETTE, save};

/// The file stem of the figure and of its CSV (`pareto.csv` is the run's own table).
pub const STEM: &str = "pareto-front";

/// The PID the front is set beside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidLine {
    /// Its settling time, s.
    pub ts: f64,
    /// Its J on the run's training scenarios.
    pub j: f64,
}

/// The step line of the front: from each member right to the next one's
/// complexity at its J, then down to the next J.
pub fn steps(members: &[ParetoMember]) -> Vec<(f64, f64)> {
    let mut points = Vec::with_capacity(2 * members.len());
    for (i, m) in members.iter().enumerate() {
        let x = m.complexity as f64;
        if i > 0 {
            points.push((x, members[i - 1].j));
        }
        points.push((x, m.j));
    }
    points
}

/// The chart of `members` with the PID's and the paper's lines.
pub fn chart(title: &str, members: &[ParetoMember], pid: PidLine) -> Chart {
    // A PID far below the front (at the rounding floor, 1e-32, say) would
    // squeeze the front into the top of the plot: it is then named in the
    // legend but not drawn.
    let lowest = members.iter().map(|m| m.j).fold(PAPER_J, f64::min);
    let pid_drawn = pid.j >= lowest / PID_DECADES_BELOW;
    let mut panel = Panel::new(
        &format!(
            "the hall of fame: {} members, the lowest J for each complexity",
            members.len()
        ),
        Axis::linear("complexity (nodes of the simplified tree)"),
        log_axis_around(
            members
                .iter()
                .map(|m| m.j)
                .chain([PAPER_J])
                .chain(pid_drawn.then_some(pid.j)),
        ),
    );
    let dots: Vec<(f64, f64)> = members.iter().map(|m| (m.complexity as f64, m.j)).collect();
    let (lo, hi) = dots
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.0), hi.max(p.0))
        });
    let span = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    panel.series = vec![
        Series::new(
            "front",
            "front: the best J within x nodes",
            PALETTE[0],
            steps(members),
        ),
        Series::new("front", "members", PALETTE[0], dots).markers(),
        Series::new(
            "pid",
            &if pid_drawn {
                format!("PID t_s = {} s: J = {:.3e}", pid.ts, pid.j)
            } else {
                format!("PID t_s = {} s: J = {:.3e}, below the axis", pid.ts, pid.j)
            },
            PALETTE[1],
            if pid_drawn {
                vec![(span.0, pid.j), (span.1, pid.j)]
            } else {
                Vec::new()
            },
        )
        .dashed(),
    ];
    panel.references.push(paper_pid_line());
    Chart {
        panel_size: (1000, 520),
        ..Chart::new(title, vec![panel])
    }
}

/// How far below the front and the paper's J the PID's line may lie and
/// still be drawn: six decades.
const PID_DECADES_BELOW: f64 = 1e6;

/// A log J axis whose decades leave room above and below every value
/// drawn (fitted to the data, the extremes would sit on the frame).
fn log_axis_around(values: impl Iterator<Item = f64>) -> Axis {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let axis = Axis::log("J");
    if !lo.is_finite() {
        return axis;
    }
    let decade = |v: f64| 10f64.powf(v);
    axis.over(
        decade((lo / 3.0).log10().floor()),
        decade((hi * 3.0).log10().ceil()),
    )
}

/// The figure's data: a row per member, then the PID and the paper's J.
pub fn table(members: &[ParetoMember], pid: PidLine) -> Table {
    let mut table = Table::new(&[
        "series",
        "index",
        "complexity",
        "size",
        "generation",
        "j",
        "ts",
    ]);
    let blank = || Cell::from("");
    for m in members {
        table.push(vec![
            "member".into(),
            m.index.into(),
            m.complexity.into(),
            m.size.into(),
            m.generation.into(),
            m.j.into(),
            blank(),
        ]);
    }
    table.push(vec![
        "pid".into(),
        blank(),
        blank(),
        blank(),
        blank(),
        pid.j.into(),
        pid.ts.into(),
    ]);
    table.push(vec![
        "paper_pid".into(),
        blank(),
        blank(),
        blank(),
        blank(),
        PAPER_J.into(),
        crate::sim::pid::PAPER_TS.into(),
    ]);
    table
}

/// The files [`write()`] leaves.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Written {
    pub svg: PathBuf,
    pub png: PathBuf,
    pub csv: PathBuf,
}

/// Writes `pareto-front.svg`/`.png` and `pareto-front.csv` in `dir`.
pub fn write(
    title: &str,
    members: &[ParetoMember],
    pid: PidLine,
    dir: &Path,
) -> Result<Written, FigureError> {
    let FigureFiles { svg, png } = save(&chart(title, members, pid), dir, STEM)?;
    let csv = dir.join(format!("{STEM}.csv"));
    table(members, pid)
        .write(&csv)
        .map_err(|source| FigureError::Write {
            path: csv.clone(),
            source,
        })?;
    Ok(Written { svg, png, csv })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runs::pareto::test_member as member;

    #[test]
    fn the_step_line_runs_right_then_down() {
        let front = [member(0, 3, 5.0), member(1, 7, 2.0), member(2, 9, 1.0)];
        assert_eq!(
            steps(&front),
            vec![(3.0, 5.0), (7.0, 5.0), (7.0, 2.0), (9.0, 2.0), (9.0, 1.0)]
        );
        assert!(steps(&[]).is_empty());
    }
}
