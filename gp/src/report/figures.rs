//! The report's figures of many runs: the strip plot of best-of-run J per
//! configuration with the paper's mean and minimum beside ours (the
//! layout of the paper's Figures 7 and 15), best J per generation of
//! every repetition (Figure 8), mean tree size per generation (bloat), and
//! wall time and evaluations per run; each as SVG, PNG and CSV. The
//! titles say "cf. the paper's Figure N": the data are this study's.

use std::path::Path;

use plotters::style::RGBColor;

use crate::figures::chart::{Axis, Chart, Panel, ReferenceLine, Series, Span};
use crate::figures::csv::{Cell, Table as CsvTable};
use crate::figures::sensitivity::paper_pid_line;
use crate::figures::{FigureError, FigureFiles, PALETTE, save};
use crate::report::tables::format_j;

use super::data::{ConfigRuns, References, TableKind};
use super::paper::PaperTable;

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
    spread_in_column(i, k, n, 0.6)
}

/// The x of repetition `k` of `n` in column `i`, spread over `width` around its centre.
fn spread_in_column(i: usize, k: usize, n: usize, width: f64) -> f64 {
    let spread = if n > 1 {
        k as f64 / (n - 1) as f64 - 0.5
    } else {
        0.0
    };
    i as f64 + 1.0 + width * spread
}

/// A bar at `y` across column `i` (from 0), then a break (NaN) before the next.
pub(crate) fn column_bar(i: usize, y: f64) -> [(f64, f64); 3] {
    let x = i as f64 + 1.0;
    [(x - 0.4, y), (x + 0.4, y), (f64::NAN, f64::NAN)]
}

/// A bar at `y` across the left or the right half of column `i`, so that
/// two references with equal J both stay visible.
fn half_bar(i: usize, y: f64, left: bool) -> [(f64, f64); 3] {
    let x = i as f64 + 1.0;
    let (from, to) = if left {
        (x - 0.4, x - 0.03)
    } else {
        (x + 0.03, x + 0.4)
    };
    [(from, y), (to, y), (f64::NAN, f64::NAN)]
}

/// The x of a value from elsewhere (the paper's) in column `i`: its centre,
/// between the runs' dots spread to either side.
fn column_centre(i: usize) -> f64 {
    i as f64 + 1.0
}

/// Wide enough that every configuration's name fits under its column.
pub(crate) fn categorical_width(columns: usize) -> u32 {
    (300 + 80 * columns as u32).max(1000)
}

/// The PID lines a strip plot draws per configuration, in this order, and
/// the half of the column each takes (t_s = 0.57 s left, the sweep right).
const STRIP_REFERENCES: [(&str, bool); 4] = [
    ("pid_ts057", true),
    ("pid_sweep", false),
    ("pid_ts057_nopenalty", true),
    ("pid_sweep_nopenalty", false),
];

/// A PID reference of a strip plot: its key, its bars and the distinct J they draw.
type StripLine = (String, Vec<(f64, f64)>, Vec<f64>);

/// The colours of the paper's mean and minimum, darker than ours.
const PAPER_MEAN_COLOR: RGBColor = RGBColor(0x7A, 0x10, 0x10);
const PAPER_MIN_COLOR: RGBColor = RGBColor(0x10, 0x5A, 0x10);

/// The strip plot of one table's configurations (Figure 7 or 15), with
/// the paper's mean and minimum beside ours where its table gives them.
pub fn strip(
    kind: TableKind,
    configs: &[&ConfigRuns],
    references: &[References],
    paper: &PaperTable,
    dir: &Path,
) -> Result<Written, FigureError> {
    let names: Vec<String> = configs.iter().map(|c| c.config.name.clone()).collect();
    let mut runs = Vec::new();
    let mut means = Vec::new();
    let mut mins = Vec::new();
    let mut paper_means = Vec::new();
    let mut paper_mins = Vec::new();
    let mut lines: Vec<StripLine> = Vec::new();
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
        if let Some(p) = paper.config(&c.config.name) {
            paper_means.extend(p.mean.map(|m| (column_centre(i), m)));
            paper_mins.extend(p.min.map(|m| (column_centre(i), m)));
        }
        let refs = references.iter().find(|r| r.servo == c.config.servo);
        for r in refs.into_iter().flat_map(|r| &r.list) {
            let Some(&(_, left)) = STRIP_REFERENCES.iter().find(|(key, _)| *key == r.key) else {
                continue;
            };
            let at = match lines.iter().position(|(key, _, _)| *key == r.key) {
                Some(at) => at,
                None => {
                    lines.push((r.key.clone(), Vec::new(), Vec::new()));
                    lines.len() - 1
                }
            };
            lines[at].1.extend(half_bar(i, r.j, left));
            if !lines[at].2.contains(&r.j) {
                lines[at].2.push(r.j);
            }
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
    let table = kind.number();
    if !paper_means.is_empty() {
        panel.series.push(
            Series::new(
                "paper-mean",
                &format!("paper: mean (Table {table})"),
                PAPER_MEAN_COLOR,
                paper_means,
            )
            .diamonds(),
        );
    }
    if !paper_mins.is_empty() {
        panel.series.push(
            Series::new(
                "paper-min",
                &format!("paper: minimum (Table {table})"),
                PAPER_MIN_COLOR,
                paper_mins,
            )
            .diamonds(),
        );
    }
    for (n, (key, points, js)) in lines.into_iter().enumerate() {
        panel.series.push(
            Series::new(
                &key,
                &reference_legend(&key, &js),
                PALETTE[3 + n % (PALETTE.len() - 3)],
                points,
            )
            .dashed()
            .context(),
        );
    }
    panel.references.push(paper_pid_line());
    let mut chart = Chart::new(
        &format!(
            "This study's best-of-run J, {} sensors, beside the paper's values (cf. the paper's Figure {})",
            kind.slug(),
            kind.figure()
        ),
        vec![panel],
    );
    // Room for the legend, which names each reference with its J.
    chart.panel_size = (categorical_width(names.len()) + 300, 520);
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

/// The legend text of a PID reference drawn per column: which one, the
/// half of the column it takes, and its J when every column has the same.
fn reference_legend(key: &str, js: &[f64]) -> String {
    let what = match key {
        "pid_ts057" => "our PID, t_s = 0.57 s",
        "pid_sweep" => "our PID, sweep minimum",
        "pid_ts057_nopenalty" => "our PID, t_s = 0.57 s, penalty off",
        "pid_sweep_nopenalty" => "our PID, sweep minimum, penalty off",
        other => other,
    };
    let half = match STRIP_REFERENCES.iter().find(|(k, _)| *k == key) {
        Some((_, true)) => ", left half",
        Some((_, false)) => ", right half",
        None => "",
    };
    match js {
        [j] => format!("{what}{half}: {}", format_j(*j)),
        _ => format!("{what}{half}"),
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
            let label = format!("r{:03}", r.rep);
            let best: Vec<(f64, f64)> = stats
                .iter()
                .map(|s| (s.generation as f64, s.best_j))
                .collect();
            let size: Vec<(f64, f64)> = stats
                .iter()
                .map(|s| (s.generation as f64, s.mean_size))
                .collect();
            j_panel
                .series
                .push(Series::new(&class, &label, color, best));
            size_panel.series.push(Series::new(&class, "", color, size));
        }
        j_panel.references.push(paper_pid_line());
        let own = references.iter().find(|r| r.servo == c.config.servo);
        if let Some(r) = own.and_then(|r| r.list.iter().find(|r| r.key == "pid_ts057")) {
            // Dotted: the paper's J_minPID beside it is dashed.
            j_panel.references.push(
                ReferenceLine::new(format!("our PID, t_s = 0.57 s: {}", format_j(r.j)), r.j)
                    .dotted(),
            );
        }
        j_panels.push(j_panel);
        size_panels.push(size_panel);
    }
    let mut written = Vec::new();
    for (stem, title, panels) in [
        (
            "fig8-learning",
            "This study's best J per generation, every repetition (cf. the paper's Figure 8)",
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
            // Close together: the shading, not the gaps, tells the configurations apart.
            let x = spread_in_column(i, k, n, 0.3);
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
        p.series.push(
            Series::new(class, "a run (one column per configuration)", color, points).markers(),
        );
        // Every other configuration's column shaded, so its runs read as one group.
        p.spans = (1..names.len())
            .step_by(2)
            .map(|i| Span {
                from: i as f64 + 0.5,
                to: i as f64 + 1.5,
            })
            .collect();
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
