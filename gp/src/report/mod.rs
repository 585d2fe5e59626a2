//! The report of an experiment (`servogp report`): the paper's Tables 4
//! and 5 and Figures 7, 8 and 15 from whatever runs have finished, the
//! champions' figures, and one self-contained HTML page over all of it.
//!
//! [`data`] reads the experiment and simulates the PID references (the
//! leaf every other part shares), [`paper`] holds the paper's own values,
//! [`tables`] and [`figures`] make the tables and the figures of many runs,
//! [`champions`] the figures of the best run per sensor scenario,
//! [`captions`] say what the paper reported beside what we got, and
//! [`html`] puts the page together. [`write()`] runs them in that order.
//! [`compare`] sets several experiments side by side (`servogp compare`).

pub mod captions;
pub mod champions;
pub mod compare;
pub mod data;
pub mod figures;
pub mod html;
pub mod paper;
pub mod tables;

use std::path::{Path, PathBuf};

use crate::runs::atomic_file::{naming_path, write_atomic};
use crate::runs::experiment::ExperimentError;

pub use champions::CycleData;

use champions::Champion;
use data::{Loaded, PageFigure, Provenance, References, TableKind};
use html::Page;
use paper::PaperTables;
use tables::Table;

/// The configurations whose learning curves are drawn by default (the paper's Figure 8).
pub const DEFAULT_LEARNING: [&str; 2] = ["NA02", "NAVC02"];

/// What to write.
#[derive(Clone, Debug)]
pub struct Options {
    /// The folder of the report (created).
    pub out: PathBuf,
    /// Configurations whose learning curves are drawn (those present).
    pub learning: Vec<String>,
    /// Whether to write the champion section (a minute or two of simulation).
    pub champions: bool,
    /// Whether the champions' per-cycle CSVs are kept.
    pub cycle_data: CycleData,
}

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error("cannot simulate the PID references: {0}")]
    References(#[from] crate::sim::SimError),
    #[error(transparent)]
    Figure(#[from] crate::figures::FigureError),
    #[error("champion: {0}")]
    Champion(#[from] champions::ChampionError),
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// What was written.
#[derive(Debug)]
pub struct Written {
    pub out: PathBuf,
    pub html: PathBuf,
    /// Each table's Markdown, CSV and JSON.
    pub tables: Vec<[PathBuf; 3]>,
    /// Every figure on the page, champions' included.
    pub figures: Vec<PageFigure>,
    pub champions: usize,
    /// Runs finished and runs the experiment defines.
    pub finished: usize,
    pub total: usize,
}

/// Writes the report of the experiment in `root`; `step(what)` is told of each stage.
pub fn write(root: &Path, options: &Options, step: &dyn Fn(&str)) -> Result<Written, ReportError> {
    let experiment = Loaded::read(root)?;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|e| naming_path(e, "create", out))?;

    step("PID references");
    let mut references: Vec<References> = Vec::new();
    for c in &experiment.configs {
        if !references.iter().any(|r| r.servo == c.config.servo) {
            references.push(References::compute(&c.config.servo)?);
        }
    }

    step("tables and figures");
    let paper = PaperTables::load();
    let mut tables = Vec::new();
    let mut table_files = Vec::new();
    let mut page_figures = Vec::new();
    for kind in [TableKind::Ideal, TableKind::Real] {
        let configs = experiment.of_table(kind);
        if configs.is_empty() {
            continue;
        }
        let table = Table::build(kind, &configs, &references, paper.table(kind));
        table_files.push(table.write(out)?);
        let caption = captions::table(&table, &paper);
        tables.push((table, caption));
        let strip = figures::strip(kind, &configs, &references, paper.table(kind), out)?;
        page_figures.push(PageFigure {
            id: strip.stem.clone(),
            title: format!(
                "Best-of-run J per configuration, {} sensors, beside the paper's values (cf. the paper's Figure {})",
                kind.slug(),
                kind.figure()
            ),
            svg: strip.files.svg,
            data: Some(strip.csv),
            caption: captions::strip(kind, &configs),
        });
    }

    let learning: Vec<_> = experiment
        .configs
        .iter()
        .filter(|c| options.learning.contains(&c.config.name))
        .collect();
    if !learning.is_empty() {
        let [curves, bloat] = figures::learning(&learning, &references, out)?;
        page_figures.push(PageFigure {
            id: curves.stem,
            title: "Best J per generation, every run (cf. the paper's Figure 8)".into(),
            svg: curves.files.svg,
            data: Some(curves.csv),
            caption: captions::learning(&learning),
        });
        page_figures.push(PageFigure {
            id: bloat.stem,
            title: "Mean tree size per generation (bloat)".into(),
            svg: bloat.files.svg,
            data: Some(bloat.csv),
            caption: captions::bloat(&learning),
        });
    }
    let timing = figures::timing(&experiment.configs, out)?;
    page_figures.push(PageFigure {
        id: timing.stem,
        title: "Wall time and evaluations per run".into(),
        svg: timing.files.svg,
        data: Some(timing.csv),
        caption: captions::timing(&experiment.configs),
    });

    let champions: Option<Vec<Champion>> = if options.champions {
        let mut list = Vec::new();
        for (sensor, run) in champions::best_per_sensor(&experiment) {
            step(&format!("champion of the {} sensor", sensor.name()));
            let dir = out.join(format!("champion-{}", sensor.name()));
            list.push(champions::write(sensor, run, &dir, options.cycle_data)?);
        }
        Some(list)
    } else {
        None
    };

    step("report.html");
    let provenance = Provenance::probe(root, &experiment);
    let page = Page {
        experiment: &experiment,
        provenance: &provenance,
        tables: &tables,
        figures: &page_figures,
        champions: champions.as_deref(),
    };
    let html_path = out.join("report.html");
    write_atomic(&html_path, page.render()?.as_bytes())?;

    let mut all_figures = page_figures;
    for c in champions.iter().flatten() {
        all_figures.extend(c.figures.iter().cloned());
    }
    let (finished, total) = experiment.counts();
    Ok(Written {
        out: out.clone(),
        html: html_path,
        tables: table_files,
        figures: all_figures,
        champions: champions.map_or(0, |c| c.len()),
        finished,
        total,
    })
}
