//! The figures of a comparison, each as SVG, PNG and the CSV of what it
//! draws: the J of every champion per variant (learning trajectory and the
//! two composite ones), J and the share of unpenalized runs across the
//! slope grid, the cost (direction changes, tree sizes, wall time), and
//! the search itself (best J and mean tree size per generation), and the
//! share of runs below the paper's J_minPID beside the paper's own. One
//! column per configuration, one colour per variant. Every panel of J
//! carries the paper's J_minPID; in a strip panel the PID has a column of
//! its own, so that a penalized PID never lies on the penalized runs.

use std::path::Path;

use plotters::style::RGBColor;

use crate::analysis::sensitivity::Simulated;
use crate::figures::chart::{Axis, Chart, Panel, Series, Span};
use crate::figures::csv::{Cell, Table as CsvTable};
use crate::figures::sensitivity::paper_pid_line;
use crate::figures::{FigureError, PALETTE, save};
use crate::median::median;

use super::super::figures::{Written, column_bar, jittered, write_csv};
use super::comparison::{Comparison, Share};
use super::metric::Metric;
use super::score::ScoredRun;

/// The colour of the median bars.
const MEDIAN_COLOR: RGBColor = RGBColor(0x22, 0x22, 0x22);
/// The colour of the PID's curve on the slope grid.
const PID_COLOR: RGBColor = RGBColor(0x80, 0x80, 0x80);

/// The colour of variant `v`.
fn color(v: usize) -> RGBColor {
    PALETTE[v % PALETTE.len()]
}

/// The SVG class of variant `v` (names are checked to be class-safe).
fn class(c: &Comparison, v: usize) -> String {
    format!("variant-{}", c.variants[v].name)
}

/// The name of the PID's column in a strip panel.
const PID_COLUMN: &str = "PID 0.57 s";

/// A strip panel of `metric` for `config`: every run as a dot in its
/// variant's column, the median as a bar, the PID as a diamond in a column
/// of its own where it has a value, and the paper's J_minPID on a panel of J.
fn strip_panel(c: &Comparison, config: &str, metric: Metric) -> Panel {
    let mut names: Vec<String> = c.variants.iter().map(|v| v.name.clone()).collect();
    let y = if metric.log_scale() {
        Axis::log(metric.label())
    } else {
        Axis::linear(metric.label())
    };
    let mut medians = Vec::new();
    let mut series = Vec::new();
    let mut not_drawn = 0;
    for v in 0..c.variants.len() {
        let values = c.values(config, v, metric);
        let n = values.len();
        let points: Vec<(f64, f64)> = values
            .iter()
            .enumerate()
            .map(|(k, &y)| (jittered(v, k, n), y))
            .collect();
        not_drawn += values
            .iter()
            .filter(|y| !y.is_finite() || (metric.log_scale() && **y <= 0.0))
            .count();
        if let Some(s) = c.summary(config, v, metric).and_then(|s| s.spread) {
            medians.extend(column_bar(v, s.median));
        }
        series.push(Series::new(&class(c, v), &c.variants[v].name, color(v), points).markers());
    }
    let hidden = if not_drawn > 0 {
        format!(", {not_drawn} not drawn (0 or not finite)")
    } else {
        String::new()
    };
    let pid = c
        .pid_of(config)
        .and_then(|p| metric.of_cases(&p.cases, &c.slope_factors));
    if let Some(j) = pid {
        series.push(
            Series::new(
                "pid",
                &format!("PID, t_s = 0.57 s: {}", metric.format(j)),
                PID_COLOR,
                vec![(names.len() as f64 + 1.0, j)],
            )
            .diamonds(),
        );
        names.push(PID_COLUMN.into());
    }
    let mut panel = Panel::new(
        &format!("{config}: {}{hidden}", metric.label()),
        Axis::categories("variant", &names),
        y,
    );
    panel.series = series;
    panel
        .series
        .push(Series::new("median", "median", MEDIAN_COLOR, medians));
    if metric.is_j() {
        panel.references.push(paper_pid_line());
    }
    panel
}

/// A chart of strip panels, a row per metric and a column per configuration.
fn strips(c: &Comparison, title: &str, metrics: &[Metric]) -> Chart {
    let panels = metrics
        .iter()
        .flat_map(|&m| {
            c.configs
                .iter()
                .map(move |config| strip_panel(c, config, m))
        })
        .collect();
    let mut chart = Chart::new(title, panels);
    chart.columns = c.configs.len().max(1);
    chart.panel_size = (column_panel_width(c), 380);
    chart
}

/// The width of a panel with a column per variant and one more (the PID's
/// or the paper's), each wide enough for its name.
fn column_panel_width(c: &Comparison) -> u32 {
    (300 + 100 * (c.variants.len() as u32 + 1)).max(760)
}

/// The J of each champion, with the PID beside it.
pub fn fitness(c: &Comparison, dir: &Path) -> Result<Written, FigureError> {
    let chart = strips(
        c,
        "J of each variant's champions under the paper's fitness (a dot per run, a bar at the median)",
        &[
            Metric::JLearning,
            Metric::JZoomWorst,
            Metric::JCompositeA,
            Metric::JCompositeB,
        ],
    );
    beside_runs(&chart, dir, "fitness")
}

/// What the champions cost to find and to read.
pub fn cost(c: &Comparison, dir: &Path) -> Result<Written, FigureError> {
    let chart = strips(
        c,
        "Direction changes, size and run time of each variant's champions",
        &[
            Metric::DirectionChanges,
            Metric::Nodes,
            Metric::SimplifiedNodes,
            Metric::WallS,
        ],
    );
    beside_runs(&chart, dir, "cost")
}

/// J across the slope grid: the median of each variant's runs and the PID,
/// and the share of each variant's runs without the penalty.
pub fn slopes(c: &Comparison, dir: &Path) -> Result<Written, FigureError> {
    let mut j_panels = Vec::new();
    let mut share_panels = Vec::new();
    let mut csv = CsvTable::new(&[
        "variant",
        "config",
        "rep",
        "factor",
        "slope",
        "j",
        "penalized",
    ]);
    for config in &c.configs {
        let nominal = c
            .pid_of(config)
            .map_or(f64::NAN, |p| p.servo.trajectory.slope);
        let slope = |f: f64| f * nominal;
        let mut j_panel = Panel::new(
            &format!("{config}: median J of the champions across the slope"),
            Axis::log("slope of the learning trajectory (m/s)"),
            Axis::log("median J"),
        );
        let mut share_panel = Panel::new(
            &format!("{config}: share of the champions not penalized"),
            Axis::log("slope of the learning trajectory (m/s)"),
            Axis::linear("share of runs").over(-0.02, 1.02),
        );
        for v in 0..c.variants.len() {
            let runs: Vec<_> = c.runs_of(config, v).collect();
            if runs.is_empty() {
                continue;
            }
            let mut medians = Vec::new();
            let mut shares = Vec::new();
            for (i, &f) in c.slope_factors.iter().enumerate() {
                let mut js: Vec<f64> = runs
                    .iter()
                    .filter_map(|r| r.cases.slopes.get(i).map(|s| s.j()))
                    .filter(|j| !j.is_nan())
                    .collect();
                js.sort_by(f64::total_cmp);
                if let Some(m) = median(&js) {
                    medians.push((slope(f), m));
                }
                let good = runs
                    .iter()
                    .filter(|r| r.cases.slopes.get(i).is_some_and(Simulated::unpenalized))
                    .count();
                shares.push((slope(f), good as f64 / runs.len() as f64));
            }
            for r in &runs {
                for (s, &f) in r.cases.slopes.iter().zip(&c.slope_factors) {
                    csv.push(vec![
                        c.variants[v].name.as_str().into(),
                        config.as_str().into(),
                        r.rep.into(),
                        Cell::Number(f),
                        Cell::Number(slope(f)),
                        Cell::Number(s.j()),
                        s.outcome().is_some_and(|o| o.penalized).into(),
                    ]);
                }
            }
            let name = &c.variants[v].name;
            j_panel
                .series
                .push(Series::new(&class(c, v), name, color(v), medians));
            share_panel
                .series
                .push(Series::new(&class(c, v), name, color(v), shares));
        }
        if let Some(pid) = c.pid_of(config) {
            let points: Vec<(f64, f64)> = pid
                .cases
                .slopes
                .iter()
                .zip(&c.slope_factors)
                .map(|(s, &f)| (slope(f), s.j()))
                .collect();
            for (s, &f) in pid.cases.slopes.iter().zip(&c.slope_factors) {
                csv.push(vec![
                    "pid_ts057".into(),
                    config.as_str().into(),
                    Cell::Text(String::new()),
                    Cell::Number(f),
                    Cell::Number(slope(f)),
                    Cell::Number(s.j()),
                    s.outcome().is_some_and(|o| o.penalized).into(),
                ]);
            }
            j_panel
                .series
                .push(Series::new("pid", "PID, t_s = 0.57 s", PID_COLOR, points).dashed());
        }
        j_panel.references.push(paper_pid_line());
        // A thin band at the configured (training) slope.
        for panel in [&mut j_panel, &mut share_panel] {
            panel.spans.push(Span {
                from: nominal / 1.04,
                to: nominal * 1.04,
            });
            panel.span_label = format!("configured slope {nominal}");
        }
        j_panels.push(j_panel);
        share_panels.push(share_panel);
    }
    let chart = two_rows(
        c,
        "J across the slope of the learning trajectory (the champions trained at the configured slope)",
        j_panels,
        share_panels,
    );
    written(&chart, dir, "slopes", &csv)
}

/// A chart of `top` above `bottom`, one panel per configuration in each.
fn two_rows(c: &Comparison, title: &str, top: Vec<Panel>, bottom: Vec<Panel>) -> Chart {
    let mut panels = top;
    panels.extend(bottom);
    let mut chart = Chart::new(title, panels);
    chart.columns = c.configs.len().max(1);
    chart.panel_size = (720, 380);
    chart
}

/// The median over `runs` of `per_run(run)[g]` for each generation g that
/// every one of them reached.
fn median_per_generation<'a>(
    runs: &[&'a ScoredRun],
    per_run: impl Fn(&'a ScoredRun) -> &'a [f64],
) -> Vec<(f64, f64)> {
    let reached = runs.iter().map(|r| per_run(r).len()).min().unwrap_or(0);
    (0..reached)
        .filter_map(|g| {
            let mut values: Vec<f64> = runs.iter().map(|r| per_run(r)[g]).collect();
            values.sort_by(f64::total_cmp);
            median(&values).map(|m| (g as f64, m))
        })
        .collect()
}

/// The search itself: the median over each variant's runs of the best J
/// found up to each generation (under the variant's own fitness: what a
/// run stopped there would give) and of the mean tree size per generation
/// (bloat).
pub fn learning(c: &Comparison, dir: &Path) -> Result<Written, FigureError> {
    let mut j_panels = Vec::new();
    let mut size_panels = Vec::new();
    let mut csv = CsvTable::new(&[
        "variant",
        "config",
        "generation",
        "runs",
        "median_best_so_far_j",
        "median_mean_size",
    ]);
    for config in &c.configs {
        let mut j_panel = Panel::new(
            &format!("{config}: median best J so far (each variant's own fitness)"),
            Axis::linear("generation"),
            Axis::log("median of the best J so far"),
        );
        let mut size_panel = Panel::new(
            &format!("{config}: median of the mean tree size per generation"),
            Axis::linear("generation"),
            Axis::linear("mean tree size (nodes)"),
        );
        j_panel.references.push(paper_pid_line());
        for v in 0..c.variants.len() {
            let runs: Vec<&ScoredRun> = c.runs_of(config, v).collect();
            if runs.is_empty() {
                continue;
            }
            let best = median_per_generation(&runs, |r| &r.best_so_far_per_generation);
            let size = median_per_generation(&runs, |r| &r.mean_size_per_generation);
            for (&(g, j), &(_, n)) in best.iter().zip(&size) {
                csv.push(vec![
                    c.variants[v].name.as_str().into(),
                    config.as_str().into(),
                    Cell::Number(g),
                    runs.len().into(),
                    Cell::Number(j),
                    Cell::Number(n),
                ]);
            }
            let name = &c.variants[v].name;
            j_panel
                .series
                .push(Series::new(&class(c, v), name, color(v), best));
            size_panel
                .series
                .push(Series::new(&class(c, v), name, color(v), size));
        }
        j_panels.push(j_panel);
        size_panels.push(size_panel);
    }
    let chart = two_rows(
        c,
        "The search: best J so far and bloat per generation, median over each variant's runs",
        j_panels,
        size_panels,
    );
    written(&chart, dir, "learning", &csv)
}

/// The colour of the paper's share.
const PAPER_COLOR: RGBColor = RGBColor(0x1B, 0x5E, 0x20);

/// The share of runs below the paper's J_minPID: per variant (and the
/// paper, where its tables give the count) the share with its exact 95 %
/// interval, and per generation the share of runs that had got there.
pub fn below_j_min_pid(c: &Comparison, dir: &Path) -> Result<Written, FigureError> {
    let mut share_panels = Vec::new();
    let mut time_panels = Vec::new();
    let mut csv = CsvTable::new(&[
        "variant",
        "config",
        "generation",
        "runs",
        "below_j_min_pid",
        "share",
        "ci_low",
        "ci_high",
    ]);
    let share_row = |name: &str, config: &str, generation: Option<usize>, s: &Share| {
        vec![
            name.into(),
            config.into(),
            generation.map_or(Cell::Text(String::new()), |g| g.into()),
            s.runs.into(),
            s.below.into(),
            Cell::Number(s.fraction()),
            Cell::Number(s.low),
            Cell::Number(s.high),
        ]
    };
    for config in &c.configs {
        let mut names: Vec<String> = c.variants.iter().map(|v| v.name.clone()).collect();
        let mut series = Vec::new();
        let mut column = |i: usize, class: &str, label: String, color, s: &Share, diamond: bool| {
            let x = i as f64 + 1.0;
            let point = Series::new(class, &label, color, vec![(x, s.fraction())]);
            series.push(if diamond {
                point.diamonds()
            } else {
                point.markers()
            });
            series.push(Series::new(class, "", color, vec![(x, s.low), (x, s.high)]));
        };
        for v in 0..c.variants.len() {
            if let Some(s) = c.below_j_min_pid(config, v) {
                let name = &c.variants[v].name;
                column(
                    v,
                    &class(c, v),
                    format!("{name}: {}", s.describe()),
                    color(v),
                    &s,
                    false,
                );
                csv.push(share_row(name, config, None, &s));
            }
        }
        if let Some(s) = Share::paper(config) {
            column(
                names.len(),
                "paper",
                format!("the paper: {}", s.describe()),
                PAPER_COLOR,
                &s,
                true,
            );
            // "the paper", not "paper": a study may call its baseline `paper/`.
            csv.push(share_row("the paper", config, None, &s));
            names.push("the paper".into());
        }
        let mut share_panel = Panel::new(
            &format!("{config}: share below J_minPID at the end, 95 % CI"),
            Axis::categories("variant", &names),
            Axis::linear("share of runs").over(0.0, 1.0),
        );
        share_panel.series = series;
        share_panels.push(share_panel);

        let mut time_panel = Panel::new(
            &format!("{config}: share below J_minPID by generation"),
            Axis::linear("generation"),
            Axis::linear("share of runs").over(0.0, 1.0),
        );
        for v in 0..c.variants.len() {
            let runs = c.runs_of(config, v).count();
            let by_generation = c.below_j_min_pid_by_generation(config, v);
            if runs == 0 || by_generation.is_empty() {
                continue;
            }
            let points = by_generation
                .iter()
                .enumerate()
                .map(|(g, &k)| (g as f64, k as f64 / runs as f64))
                .collect();
            for (g, &k) in by_generation.iter().enumerate() {
                if let Some(s) = Share::of(k, runs) {
                    csv.push(share_row(&c.variants[v].name, config, Some(g), &s));
                }
            }
            time_panel.series.push(Series::new(
                &class(c, v),
                &c.variants[v].name,
                color(v),
                points,
            ));
        }
        time_panels.push(time_panel);
    }
    let mut chart = two_rows(
        c,
        "Runs below the paper's J_minPID: the share at the end beside the paper's, and when they got there",
        share_panels,
        time_panels,
    );
    chart.panel_size.0 = column_panel_width(c);
    written(&chart, dir, "below-j-min-pid", &csv)
}

/// Every scored run with every metric: the data of the strip figures.
pub fn runs_table(c: &Comparison) -> CsvTable {
    let mut header: Vec<&str> = vec!["variant", "config", "rep", "seed", "generations", "threads"];
    header.extend(Metric::ALL.iter().map(|m| m.key()));
    let mut csv = CsvTable::new(&header);
    for r in &c.runs {
        let mut row: Vec<Cell> = vec![
            c.variants[r.variant].name.as_str().into(),
            r.config.as_str().into(),
            r.rep.into(),
            Cell::Count(r.seed),
            r.generations.into(),
            r.threads.into(),
        ];
        row.extend(
            Metric::ALL
                .iter()
                .map(|m| Cell::Number(m.of(r, &c.slope_factors))),
        );
        csv.push(row);
    }
    csv
}

/// The file of [`runs_table`], the data of the strip figures.
pub const RUNS_CSV: &str = "runs.csv";

/// Saves `chart` as `DIR/STEM.svg|png`, its data being `DIR/runs.csv`
/// (written once, by the caller, from [`runs_table`]).
fn beside_runs(chart: &Chart, dir: &Path, stem: &str) -> Result<Written, FigureError> {
    Ok(Written {
        stem: stem.into(),
        files: save(chart, dir, stem)?,
        csv: dir.join(RUNS_CSV),
    })
}

/// Saves `chart` as `DIR/STEM.svg|png` and its data as `DIR/STEM.csv`.
fn written(chart: &Chart, dir: &Path, stem: &str, csv: &CsvTable) -> Result<Written, FigureError> {
    let files = save(chart, dir, stem)?;
    let csv_path = dir.join(format!("{stem}.csv"));
    write_csv(csv, &csv_path)?;
    Ok(Written {
        stem: stem.into(),
        files,
        csv: csv_path,
    })
}
