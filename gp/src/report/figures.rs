//! The report's figures of many runs: the strip plot of best-of-run J per
//! configuration (the paper's Figures 7 and 15), best J per generation of
//! every repetition (Figure 8), mean tree size per generation (bloat), and
//! wall time and evaluations per run; each as SVG, PNG and CSV.

use std::path::Path;

use crate::figures::chart::{Axis, Chart, Panel, ReferenceLine, Series};
use crate::figures::csv::{Cell, Table as CsvTable};
use crate::figures::sensitivity::paper_pid_line;
use crate::figures::{FigureError, FigureFiles, PALETTE, save};
use crate::report::tables::format_j;

use super::data::{ConfigRuns, References, TableKind};

/// A written figure: its files, data and what it shows.
#[derive(Clone, Debug)]
pub struct Written {
    /// The file stem, also the figure's id in the HTML.
    pub stem: String,
    pub files: FigureFiles,
    pub csv: std::path::PathBuf,
}

/// The x of repetition `k` of `n` in column `i` (from 0): spread over ±0.3
/// so that equal J stay apart.
pub(crate) fn jittered(i: usize, k: usize, n: usize) -> f64 {
    let spread = if n > 1 {
        k as f64 / (n - 1) as f64 - 0.5
    } else {
        0.0
    };
    i as f64 + 1.0 + 0.6 * spread
}

/// A bar at `y` across column `i` (from 0), then a break (NaN) before the next.
pub(crate) fn column_bar(i: usize, y: f64) -> [(f64, f64); 3] {
    let x = i as f64 + 1.0;
    [(x - 0.4, y), (x + 0.4, y), (f64::NAN, f64::NAN)]
}

/// Wide enough that every configuration's name fits under its column.
pub(crate) fn categorical_width(columns: usize) -> u32 {
    (300 + 80 * columns as u32).max(1000)
}

/// The PID lines a strip plot draws per configuration, in this order.
const STRIP_REFERENCES: [&str; 4] = [
    "pid_ts057",
    "pid_sweep",
    "pid_ts057_nopenalty",
    "pid_sweep_nopenalty",
];

/// The strip plot of one table's configurations (Figure 7 or 15).
pub fn strip(
    kind: TableKind,
    configs: &[&ConfigRuns],
    references: &[References],
    dir: &Path,
) -> Result<Written, FigureError> {
    let names: Vec<String> = configs.iter().map(|c| c.config.name.clone()).collect();
    let mut runs = Vec::new();
    let mut means = Vec::new();
    let mut mins = Vec::new();
    let mut lines: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut csv = CsvTable::new(&["config", "rep", "best_j"]);
    let mut not_drawn = 0;
    for (i, c) in configs.iter().enumerate() {
        let n = c.finished.len();
        for (k, r) in c.finished.iter().enumerate() {
            let j = r.record.best.j;
            not_drawn += usize::from(!(j.is_finite() && j > 0.0));
            runs.push((jittered(i, k, n), j));
            csv.push(vec![
                c.config.name.as_str().into(),
                r.rep.into(),
                Cell::Number(j),
            ]);
        }
        let finite: Vec<f64> = c.best_js().into_iter().filter(|j| j.is_finite()).collect();
        if !finite.is_empty() {
            let mean = finite.iter().sum::<f64>() / finite.len() as f64;
            means.extend(column_bar(i, mean));
        }
        if let Some(min) = c.best_js().into_iter().min_by(f64::total_cmp) {
            mins.extend(column_bar(i, min));
        }
        let refs = references.iter().find(|r| r.servo == c.config.servo);
        for r in refs.into_iter().flat_map(|r| &r.list) {
            if !STRIP_REFERENCES.contains(&r.key.as_str()) {
                continue;
            }
            let at = match lines.iter().position(|(key, _)| *key == r.key) {
                Some(at) => at,
                None => {
                    lines.push((r.key.clone(), Vec::new()));
                    lines.len() - 1
                }
            };
            lines[at].1.extend(column_bar(i, r.j));
        }
    }
    let mut panel = Panel::new(
        &format!(
            "best-of-run J per configuration ({} runs{})",
            runs.len(),
            if not_drawn > 0 {
                format!(", {not_drawn} with J = 0 or non-finite not drawn")
            } else {
                String::new()
            }
        ),
        Axis::categories("configuration", &names),
        Axis::log("best-of-run J"),
    );
    panel
        .series
        .push(Series::new("runs", "best of a run", PALETTE[0], runs).markers());
    panel
        .series
        .push(Series::new("mean", "mean (finite J)", PALETTE[1], means));
    panel
        .series
        .push(Series::new("min", "minimum", PALETTE[2], mins));
    for (n, (key, points)) in lines.into_iter().enumerate() {
        panel.series.push(
            Series::new(
                &key,
                &reference_legend(&key),
                PALETTE[3 + n % (PALETTE.len() - 3)],
                points,
            )
            .dashed(),
        );
    }
    panel.references.push(paper_pid_line());
    let mut chart = Chart::new(
        &format!(
            "Figure {} (paper): best-of-run J, {} sensors",
            kind.figure(),
            kind.slug()
        ),
        vec![panel],
    );
    chart.panel_size = (categorical_width(names.len()), 520);
    let stem = format!("fig{}-strip-{}", kind.figure(), kind.slug());
    let files = save(&chart, dir, &stem)?;
    let csv_path = dir.join(format!("{stem}.csv"));
    write_csv(&csv, &csv_path)?;
    Ok(Written {
        stem,
        files,
        csv: csv_path,
    })
}

/// The legend text of a PID reference drawn per column.
fn reference_legend(key: &str) -> String {
    match key {
        "pid_ts057" => "our PID, t_s = 0.57 s".into(),
        "pid_sweep" => "our PID, sweep minimum".into(),
        "pid_ts057_nopenalty" => "our PID, t_s = 0.57 s, penalty off".into(),
        "pid_sweep_nopenalty" => "our PID, sweep minimum, penalty off".into(),
        other => other.into(),
    }
}

/// Best J per generation of every repetition of `configs` (Figure 8), and
/// mean tree size per generation (bloat), one panel per configuration each.
pub fn learning(
    configs: &[&ConfigRuns],
    references: &[References],
    dir: &Path,
) -> Result<[Written; 2], FigureError> {
    let mut csv = CsvTable::new(&[
        "config",
        "rep",
        "generation",
        "best_j",
        "mean_j",
        "median_j",
        "mean_size",
    ]);
    let mut j_panels = Vec::new();
    let mut size_panels = Vec::new();
    for c in configs {
        let name = &c.config.name;
        let mut j_panel = Panel::new(
            &format!("{name}: best J per generation, {} runs", c.finished.len()),
            Axis::linear("generation"),
            Axis::log("best J of the generation"),
        );
        let mut size_panel = Panel::new(
            &format!(
                "{name}: mean tree size per generation, {} runs",
                c.finished.len()
            ),
            Axis::linear("generation"),
            Axis::linear("mean tree size (nodes)"),
        );
        for (k, r) in c.finished.iter().enumerate() {
            let stats = &r.record.per_generation;
            for s in stats {
                csv.push(vec![
                    name.as_str().into(),
                    r.rep.into(),
                    s.generation.into(),
                    Cell::Number(s.best_j),
                    Cell::Number(s.mean_j),
                    Cell::Number(s.median_j),
                    Cell::Number(s.mean_size),
                ]);
            }
            let color = PALETTE[k % PALETTE.len()];
            let class = format!("rep-{}", k % PALETTE.len());
            let best: Vec<(f64, f64)> = stats
                .iter()
                .map(|s| (s.generation as f64, s.best_j))
                .collect();
            let size: Vec<(f64, f64)> = stats
                .iter()
                .map(|s| (s.generation as f64, s.mean_size))
                .collect();
            j_panel.series.push(Series::new(&class, "", color, best));
            size_panel.series.push(Series::new(&class, "", color, size));
        }
        j_panel.references.push(paper_pid_line());
        let own = references.iter().find(|r| r.servo == c.config.servo);
        if let Some(r) = own.and_then(|r| r.list.iter().find(|r| r.key == "pid_ts057")) {
            j_panel.references.push(ReferenceLine {
                label: format!("our PID, t_s = 0.57 s: {}", format_j(r.j)),
                y: r.j,
            });
        }
        j_panels.push(j_panel);
        size_panels.push(size_panel);
    }
    let mut written = Vec::new();
    for (stem, title, panels) in [
        (
            "fig8-learning",
            "Figure 8 (paper): best J per generation, every repetition",
            j_panels,
        ),
        (
            "bloat",
            "Mean tree size per generation, every repetition",
            size_panels,
        ),
    ] {
        let chart = Chart::new(title, panels);
        let files = save(&chart, dir, stem)?;
        let csv_path = dir.join("learning.csv");
        written.push(Written {
            stem: stem.into(),
            files,
            csv: csv_path,
        });
    }
    write_csv(&csv, &dir.join("learning.csv"))?;
    let [a, b]: [Written; 2] = written.try_into().expect("two figures");
    Ok([a, b])
}

/// Wall time and evaluations of every finished run, per configuration.
pub fn timing(configs: &[ConfigRuns], dir: &Path) -> Result<Written, FigureError> {
    let names: Vec<String> = configs.iter().map(|c| c.config.name.clone()).collect();
    let mut csv = CsvTable::new(&[
        "config",
        "rep",
        "wall_s",
        "evaluations",
        "evals_per_s",
        "threads",
        "engine",
    ]);
    let mut wall = Vec::new();
    let mut evaluations = Vec::new();
    for (i, c) in configs.iter().enumerate() {
        let n = c.finished.len();
        for (k, r) in c.finished.iter().enumerate() {
            let t = &r.record.timing;
            let x = jittered(i, k, n);
            wall.push((x, t.wall_s));
            evaluations.push((x, r.record.evaluations as f64));
            csv.push(vec![
                c.config.name.as_str().into(),
                r.rep.into(),
                Cell::Number(t.wall_s),
                Cell::Count(r.record.evaluations),
                Cell::Number(t.evals_per_s),
                t.threads.into(),
                t.engine.as_str().into(),
            ]);
        }
    }
    let panel = |title: &str, y: &str, class: &str, color, points| {
        let mut p = Panel::new(
            title,
            Axis::categories("configuration", &names),
            Axis::linear(y),
        );
        p.series
            .push(Series::new(class, "a run", color, points).markers());
        p
    };
    let mut chart = Chart::new(
        "Cost of the runs (machine-dependent)",
        vec![
            panel(
                "wall time per run",
                "wall time (s)",
                "wall",
                PALETTE[0],
                wall,
            ),
            panel(
                "controllers simulated per run",
                "evaluations",
                "evaluations",
                PALETTE[1],
                evaluations,
            ),
        ],
    );
    chart.panel_size = (categorical_width(names.len()), 360);
    let stem = "timing".to_string();
    let files = save(&chart, dir, &stem)?;
    let csv_path = dir.join("timing.csv");
    write_csv(&csv, &csv_path)?;
    Ok(Written {
        stem,
        files,
        csv: csv_path,
    })
}

pub(crate) fn write_csv(table: &CsvTable, path: &Path) -> Result<(), FigureError> {
    table.write(path).map_err(|source| FigureError::Write {
        path: path.to_path_buf(),
        source,
    })
}
