//! The champion section: for the best run of each sensor scenario (ideal,
//! real-a, real-b), on that run's own configuration, the figures the
//! single-controller commands draw: tracking beside the PID (`servogp
//! track`), the composite trajectory (a) with the PID driving in [0, 3) s
//! and [11, 14) s (the paper's Figure 12), the sensitivity to each servo
//! parameter (`servogp sensitivity`), the PID-terms fit (`servogp
//! explain`), the trees (`servogp tree`) and the simplified form as text
//! (`servogp simplify`). The per-cycle CSVs (tracking, composite, the
//! explain fit: megabytes each) may be left out ([`CycleData::Drop`]);
//! the page then links the small tables instead and says how to get them.

use std::path::{Path, PathBuf};

use codegen::Tree;

use crate::analysis::explain::explain_tree;
use crate::analysis::sensitivity::{
    DEFAULT_POINTS, DEFAULT_RANGE, DEFAULT_ZOOM, Parameter, Subjects, log_grid,
};
use crate::analysis::switched::Intervals;
use crate::analysis::track::{Tracked, track};
use crate::eval::{Backend, fitness_tree};
use crate::figures::tree::{TreeOptions, write_figures};
use crate::runs::atomic_file::write_atomic;
use crate::sim::Scenario;
use crate::sim::params::{SensorKind, TrajectoryKind};
use crate::sim::pid::{PAPER_TS, PidGains};

use super::data::{FinishedRun, Loaded, PageFigure};
use super::tables::format_j;

/// The PID's intervals on the composite trajectory, as in the paper's Figure 12.
pub const COMPOSITE_SWITCH: &str = "0:3,11:14";

/// What the champion section shows of one sensor scenario's best run.
#[derive(Clone, Debug)]
pub struct Champion {
    /// The sensor scenario's name (`ideal`, `real-a`, `real-b`).
    pub sensor: String,
    pub config: String,
    pub rep: u32,
    pub seed: u64,
    pub j: f64,
    pub generation: usize,
    pub dir: PathBuf,
    pub nodes: usize,
    /// The simplified form as text (`servogp simplify`).
    pub simplified: String,
    /// The explain command's plain-words summary.
    pub explanation: String,
    /// J of GP and PID on the learning trajectory, and of GP, PID and PID+GP on composite (a).
    pub tracking: Vec<Tracked>,
    pub composite: Vec<Tracked>,
    /// The PID's settling time beside the champion on its own trajectory.
    pub pid_ts: f64,
    pub figures: Vec<PageFigure>,
}

/// Why a champion could not be shown.
#[derive(Debug, thiserror::Error)]
pub enum ChampionError {
    #[error("{}: best.expr: {message}", dir.display())]
    Parse { dir: PathBuf, message: String },
    #[error("{}: cannot set up its simulation: {source}", dir.display())]
    Scenario {
        dir: PathBuf,
        source: crate::sim::SimError,
    },
    #[error(transparent)]
    Figure(#[from] crate::figures::FigureError),
    #[error("{0}")]
    Other(String),
}

/// The best finished run (finite J) of each sensor scenario present, in the order ideal, real-a, real-b.
pub fn best_per_sensor(experiment: &Loaded) -> Vec<(SensorKind, &FinishedRun)> {
    let mut out = Vec::new();
    for sensor in [SensorKind::Ideal, SensorKind::RealA, SensorKind::RealB] {
        let best = experiment
            .configs
            .iter()
            .filter(|c| c.config.servo.sensor.kind == sensor)
            .filter_map(|c| c.best_run())
            .filter(|r| r.record.best.j.is_finite())
            .min_by(|a, b| a.record.best.j.total_cmp(&b.record.best.j));
        if let Some(run) = best {
            out.push((sensor, run));
        }
    }
    out
}

/// Whether the champions' per-cycle CSVs are kept beside their figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CycleData {
    Keep,
    /// Removed once written (`servogp report --no-cycle-data`), so that a
    /// committed report links only files that are there.
    Drop,
}

impl CycleData {
    /// The figure's link to `csv`, or none (the file removed) and the
    /// sentence that says how to get it.
    fn link(self, csv: PathBuf) -> Result<(Option<PathBuf>, String), ChampionError> {
        match self {
            CycleData::Keep => Ok((Some(csv), String::new())),
            CycleData::Drop => {
                std::fs::remove_file(&csv).map_err(|e| {
                    ChampionError::Other(format!("cannot remove {}: {e}", csv.display()))
                })?;
                let name = csv
                    .file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
                Ok((
                    None,
                    format!(
                        " Its per-cycle data ({name}) are not kept with this report (--no-cycle-data); `servogp report` without that flag writes them beside the figure."
                    ),
                ))
            }
        }
    }
}

/// Writes the champion section of `run` into `dir` (created).
pub fn write(
    sensor: SensorKind,
    run: &FinishedRun,
    dir: &Path,
    cycle_data: CycleData,
) -> Result<Champion, ChampionError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| ChampionError::Other(format!("cannot create {}: {e}", dir.display())))?;
    let record = &run.record;
    let servo = &record.config.servo;
    let tree = codegen::parse(&record.best.expr).map_err(|e| ChampionError::Parse {
        dir: run.dir.clone(),
        message: e.to_string(),
    })?;
    let fitness = fitness_tree(&tree);
    let scenario_err = |source| ChampionError::Scenario {
        dir: run.dir.clone(),
        source,
    };
    let scenario = Scenario::new(servo).map_err(scenario_err)?;
    // Short: it heads every figure (the run's seed and directory are in the HTML).
    let label = format!("{} r{:03}", record.config.name, run.rep);
    // The PID beside it is the one every command sets beside a controller by default.
    let pid_ts = PAPER_TS;
    let plant = &scenario.params().plant;
    let mut figures = Vec::new();
    let mut figure = |stem: &str, svg: PathBuf, data: Option<PathBuf>, caption: String| {
        figures.push(PageFigure {
            id: format!("champion-{}-{stem}", sensor.name()),
            title: format!("{label}, {} sensor: {stem}", sensor.name()),
            svg,
            data,
            caption,
        });
    };

    let tracking = track(
        &scenario,
        &fitness,
        PidGains::from_settling_time(pid_ts, plant),
        None,
    );
    let title = format!(
        "{label}: learning trajectory, {} sensor; PID t_s = {pid_ts} s",
        sensor.name()
    );
    let (files, csv) =
        crate::figures::track::write(&title, &scenario, &tracking, None, dir, "track")?;
    let (data, how) = cycle_data.link(csv)?;
    figure(
        "track",
        files.svg,
        data,
        format!(
            "Paper (Figures 10 and 16): the best controllers' position error and control, whole run and fitness windows; with ideal sensors the error settles at about ±2e-11 and the control is constant during ramp tracking, with real sensors the control oscillates without changing sign. Here, on the learning trajectory: GP J = {}, PID (t_s = {pid_ts} s, the paper's) J = {}.{how}",
            format_j(tracking[0].outcome.j),
            format_j(tracking[1].outcome.j)
        ),
    );

    let mut composite_servo = servo.clone();
    composite_servo.trajectory.kind = TrajectoryKind::CompositeA;
    let composite_scenario = Scenario::new(&composite_servo).map_err(scenario_err)?;
    let intervals = Intervals::parse(COMPOSITE_SWITCH)
        .map_err(|e| ChampionError::Other(format!("{COMPOSITE_SWITCH}: {e}")))?;
    let composite = track(
        &composite_scenario,
        &fitness,
        PidGains::from_settling_time(PAPER_TS, plant),
        Some(&intervals),
    );
    let title = format!(
        "{label}: composite (a), {} sensor; PID (t_s = {PAPER_TS} s) in [0, 3) and [11, 14) s",
        sensor.name()
    );
    let (files, csv) = crate::figures::track::write(
        &title,
        &composite_scenario,
        &composite,
        Some(&intervals),
        dir,
        "composite-a",
    )?;
    let (data, how) = cycle_data.link(csv)?;
    figure(
        "composite-a",
        files.svg,
        data,
        format!(
            "Paper (Figure 12): composite trajectories tracked by the champion, by the PID and by PID+GP switching (the PID drives in [0, 3] s and [11, 14] s). Here, composite (a): GP J = {}, PID (t_s = {PAPER_TS} s) J = {}, PID+GP J = {}.{how}",
            format_j(composite[0].outcome.j),
            format_j(composite[1].outcome.j),
            format_j(composite[2].outcome.j)
        ),
    );

    let grid = |(from, to): (f64, f64)| {
        log_grid(from, to, DEFAULT_POINTS).map_err(|e| ChampionError::Other(e.to_string()))
    };
    let subjects = Subjects {
        nominal: servo,
        controller: &fitness,
        backend: Backend::default(),
        pid: PidGains::from_settling_time(pid_ts, plant),
    };
    let study = subjects.study(
        Parameter::applicable(servo),
        &grid(DEFAULT_RANGE)?,
        &grid(DEFAULT_ZOOM)?,
        &|| {},
    );
    let title = format!(
        "{label}: J as one parameter is scaled ({} sensor; PID t_s = {pid_ts} s)",
        sensor.name()
    );
    let written = crate::figures::sensitivity::write(&title, &study, dir)?;
    let fragile: Vec<&str> = study
        .rounding
        .fragile_parameters()
        .iter()
        .map(|p| p.symbol())
        .collect();
    figure(
        "sensitivity",
        written.figure.svg,
        Some(written.csv),
        format!(
            "Paper (Figure 11): J of the best controller and of the PID as one of K, I, F_s, F_c, F_v, v_s or the slope is scaled over [0.1, 10] (zoom [0.5, 2]). Here, the same for this champion; {}",
            if fragile.is_empty() {
                "its J does not depend on the last bit of any parameter.".to_string()
            } else {
                format!(
                    "its J depends on the last bit of {}: another CPU or libm may score it differently.",
                    fragile.join(", ")
                )
            }
        ),
    );

    let explanation = match explain_tree(&scenario, &tree) {
        Ok(x) => {
            let written = crate::figures::explain::write(&x, &scenario, &label, dir)?;
            let pid = PidGains::from_settling_time(PAPER_TS, plant);
            let summary = crate::figures::explain::summary(&x, &pid, PAPER_TS);
            // Without the per-cycle data the coefficients' table is the figure's data.
            let (data, how) = cycle_data.link(written.csv)?;
            figure(
                "explain",
                written.figure.svg,
                data.or(Some(written.coefficients)),
                format!(
                    "Paper: no such fit (it reads the trees, Figures 9, 13 and 14). Here, the champion's control fitted by PID-like terms (`servogp explain`): {summary}{how}"
                ),
            );
            summary
        }
        Err(e) => format!("not explained: {e}"),
    };

    let report = write_figures(&tree, &label, TreeOptions::default(), dir)?;
    figure(
        "tree-raw",
        report.raw.svg,
        None,
        format!(
            "Paper (Figures 9 and 13): the parse trees of the two globally best controllers (NA02, J = 3.94e-22; F02, J = 1.03e-21). Here, this champion's raw tree: {} nodes, depth {}.",
            report.raw.nodes, report.raw.depth
        ),
    );
    figure(
        "tree-simplified",
        report.simplified.svg,
        None,
        format!(
            "Paper (Figure 14): the F02 controller simplified into a linear and a nonlinear part. Here, this champion's simplified form: {} linear terms and a nonlinear part of {} nodes.",
            report.linear_terms, report.nonlinear_nodes
        ),
    );

    let simplified = simplified_text(&tree);
    write_atomic(&dir.join("simplified.txt"), simplified.as_bytes())
        .map_err(|e| ChampionError::Other(format!("{}: {e}", dir.display())))?;
    Ok(Champion {
        sensor: sensor.name().to_string(),
        config: record.config.name.clone(),
        rep: run.rep,
        seed: record.seed,
        j: record.best.j,
        generation: record.best.generation,
        dir: dir.to_path_buf(),
        nodes: tree.len(),
        simplified,
        explanation,
        tracking,
        composite,
        pid_ts,
        figures,
    })
}

/// The simplified form as `servogp simplify` prints it.
fn simplified_text(tree: &Tree) -> String {
    let canon = codegen::simplify(tree);
    let nonlinear = canon.nonlinear.as_ref().map_or(
        "none (the controller is affine)".to_string(),
        Tree::to_string,
    );
    format!(
        "difference equation\n{}\n\nnonlinear part\n{nonlinear}\n\nsimplified     {canon}\nnodes          {} before, {} after\n",
        canon.difference_equation().trim_end(),
        tree.len(),
        canon.node_count()
    )
}
