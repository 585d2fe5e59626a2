//! The comparison of experiments (`servogp compare DIR...`): the variants
//! of a study side by side, such as the paper's settings against each
//! option beyond the paper, from whatever runs have finished.
//!
//! [`score`] simulates every champion on common cases under the paper's
//! fitness (the leaf the others build on), [`stats`] gives medians, ranges
//! and the exact rank-sum test, [`metric`] names what is measured,
//! [`comparison`] gathers the variants, their differences and summaries,
//! [`figures`] draws them and [`page`] writes the Markdown and the HTML
//! page. [`write()`] runs them in that order.

pub mod comparison;
pub mod figures;
pub mod metric;
pub mod page;
pub mod score;
pub mod stats;

use std::path::{Path, PathBuf};

use crate::analysis::sensitivity::{DEFAULT_POINTS, DEFAULT_RANGE, log_grid};
use crate::figures::csv::{Cell, Table as CsvTable};
use crate::runs::atomic_file::{naming_path, write_atomic};

use super::data::{PageFigure, Provenance};
use comparison::{CompareError, Comparison};
use metric::Metric;

/// What to compare and where to write it.
#[derive(Clone, Debug)]
pub struct Options {
    /// The folder of the comparison (created).
    pub out: PathBuf,
    /// The slope grid: factors of the configured slope, log-spaced.
    pub slope_range: (f64, f64),
    pub slope_points: usize,
}

impl Options {
    /// The defaults of `servogp sensitivity`: 0.1 … 10 in 41 points.
    pub fn new(out: PathBuf) -> Options {
        Options {
            out,
            slope_range: DEFAULT_RANGE,
            slope_points: DEFAULT_POINTS,
        }
    }
}

/// Why a comparison could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error(transparent)]
    Compare(#[from] CompareError),
    /// The slope grid of `--slopes` and `--slope-points` is refused.
    #[error("{}", .0.for_flags("--slopes", "--slope-points"))]
    Grid(#[from] crate::analysis::sensitivity::GridError),
    #[error(transparent)]
    Figure(#[from] crate::figures::FigureError),
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// What was written.
#[derive(Debug)]
pub struct Written {
    pub comparison: Comparison,
    pub html: PathBuf,
    pub markdown: PathBuf,
    /// summary.csv, runs.csv, compare.json.
    pub data: Vec<PathBuf>,
    pub figures: Vec<PageFigure>,
}

/// Every summary as one CSV row.
fn summary_table(c: &Comparison) -> CsvTable {
    let mut csv = CsvTable::new(&[
        "config",
        "variant",
        "metric",
        "runs",
        "median",
        "min",
        "max",
        "p_vs_baseline",
        "p_holm",
        "q_bh",
    ]);
    for s in &c.summaries {
        let number = |v: Option<f64>| v.map_or(Cell::Text(String::new()), Cell::Number);
        csv.push(vec![
            s.config.as_str().into(),
            c.variants[s.variant].name.as_str().into(),
            s.metric.key().into(),
            s.spread.map_or(0, |sp| sp.n).into(),
            number(s.spread.map(|sp| sp.median)),
            number(s.spread.map(|sp| sp.min)),
            number(s.spread.map(|sp| sp.max)),
            number(s.p_vs_baseline),
            number(s.p_holm),
            number(s.q_bh),
        ]);
    }
    csv
}

/// Compares the experiments of `inputs` (name and directory; the first
/// is the baseline) and writes the comparison to `options.out`; `step(what)`
/// is told of each stage.
pub fn write(
    inputs: &[(String, PathBuf)],
    options: &Options,
    step: &dyn Fn(&str),
) -> Result<Written, WriteError> {
    let (from, to) = options.slope_range;
    let grid = log_grid(from, to, options.slope_points)?;
    let comparison = Comparison::build(inputs, grid, step)?;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|e| naming_path(e, "create", out))?;

    step("tables");
    let data = vec![
        out.join("summary.csv"),
        out.join(figures::RUNS_CSV),
        out.join("compare.json"),
    ];
    summary_table(&comparison).write(&data[0])?;
    figures::runs_table(&comparison).write(&data[1])?;
    let json = serde_json::to_string_pretty(&comparison).expect("a comparison serializes");
    write_atomic(&data[2], json.as_bytes())?;
    let markdown = out.join("compare.md");
    write_atomic(&markdown, page::markdown(&comparison).as_bytes())?;

    step("figures");
    let fitness = figures::fitness(&comparison, out)?;
    let slopes = figures::slopes(&comparison, out)?;
    let cost = figures::cost(&comparison, out)?;
    let learning = figures::learning(&comparison, out)?;
    let below = figures::below_j_min_pid(&comparison, out)?;
    let page_figures: Vec<PageFigure> = [
        (
            fitness,
            "J of the champions",
            "Rows: J on the learning trajectory, the worst J over the slopes from ½ to 2× the configured one, J on composite (a) and on composite (b). Each dot is one run's champion, a bar marks the median; the dashed line is the PID (t_s = 0.57 s) on the same case. A J of 10⁶ or more is penalized.",
        ),
        (
            slopes,
            "J across the slope of the learning trajectory",
            "Top: the median J of each variant's champions at each slope, and the PID. Bottom: the share of each variant's champions that are not penalized there. The shaded band marks the configured (training) slope.",
        ),
        (
            cost,
            "Direction changes, size and wall time",
            "D on the learning trajectory, the champion's nodes as applied and simplified, and the run's wall time (machine-dependent: see each run's threads in runs.csv).",
        ),
        (
            learning,
            "The search, generation by generation",
            "Top: the median over each variant's runs of the best J found up to each generation (what a run stopped there would give), under the variant's own fitness (a mean over several trajectories, or with the direction-change penalty, where the variant trains so), so these curves compare how each search converges rather than the champions themselves. Bottom: the median of the population's mean tree size, the bloat.",
        ),
        (
            below,
            "Runs below the paper's J_minPID",
            "Top: the share of each variant's champions whose J on the learning trajectory (the paper's fitness) is below the paper's J_minPID = 9.5 × 10⁻⁶, with its exact (Clopper–Pearson) 95 % interval, and the paper's own share of 100 runs where its tables give it (the 'J < J_minPID' row). Bottom: the share of runs whose best J so far, under the variant's own fitness, is below J_minPID at each generation: when the runs got there.",
        ),
    ]
    .into_iter()
    .map(|(w, title, caption)| PageFigure {
        id: w.stem,
        title: title.into(),
        svg: w.files.svg,
        data: Some(w.csv),
        caption: caption.into(),
    })
    .collect();

    step("compare.html");
    let root = inputs.first().map_or(Path::new("."), |(_, d)| d.as_path());
    let provenance = Provenance::probe_with(
        root,
        comparison.tools.clone(),
        comparison.run_commits.clone(),
    );
    let html = out.join("compare.html");
    write_atomic(
        &html,
        page::html(&comparison, &provenance, &page_figures)?.as_bytes(),
    )?;
    Ok(Written {
        comparison,
        html,
        markdown,
        data,
        figures: page_figures,
    })
}

/// The metrics a summary line of the command prints per variant.
pub const HEADLINE: [Metric; 4] = [
    Metric::JLearning,
    Metric::SlopeZoomUnpenalized,
    Metric::Nodes,
    Metric::WallS,
];
