//! The options of the commands that look at one controller (`track`,
//! `sensitivity`, `tree`, `explain`): where the controller comes from, the
//! servo it runs on, the PID it is set beside, and the folder its figures go to.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use codegen::Tree;
use gp::runs::config::{RunConfig, overrides_from_preset};
use gp::runs::run::RunRecord;
use gp::sim::Scenario;

use gp::sim::pid::{default_sweep_best, default_sweep_len};

use super::progress::StepProgress;
use super::servo_args::{ServoArgs, flag_overrides};

/// Where the controller comes from: exactly one of the three.
#[derive(Debug, Args)]
#[group(required = true, multiple = false)]
pub struct ControllerArgs {
    /// The controller as an s-expression, e.g. "(- (* 600 (- R P)) (* 40 V))".
    #[arg(long, value_name = "SEXP")]
    pub expr: Option<String>,
    /// Read the controller from FILE: an s-expression, or an emitted `.rs` module
    /// (for trees too long for a command line).
    #[arg(long, value_name = "FILE")]
    pub expr_file: Option<PathBuf>,
    /// A run directory: its best of run, on its own servo settings unless
    /// --config or --config-file says otherwise.
    #[arg(long, value_name = "DIR")]
    pub run: Option<PathBuf>,
}

/// A controller and, when it came from a run, that run's record.
pub struct Chosen {
    pub tree: Tree,
    /// Where it came from, for reports: the expression's source or the run.
    pub label: String,
    pub run: Option<RunRecord>,
}

impl ControllerArgs {
    /// Reads the controller; errors name the flag, the file or the run.
    pub fn load(&self) -> anyhow::Result<Chosen> {
        if let Some(dir) = &self.run {
            return load_run(dir);
        }
        let tree = super::load::expr_or_file(self.expr.as_deref(), self.expr_file.as_deref())?;
        let label = match &self.expr_file {
            Some(path) => path.display().to_string(),
            None => "--expr".to_string(),
        };
        Ok(Chosen {
            tree,
            label,
            run: None,
        })
    }
}

fn load_run(dir: &Path) -> anyhow::Result<Chosen> {
    anyhow::ensure!(
        dir.is_dir(),
        "--run: {} is not a run directory",
        dir.display()
    );
    let run = gp::runs::run::read_run(dir)
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("--run {}", dir.display()))?;
    let tree = codegen::parse(&run.best.expr)
        .with_context(|| format!("--run {}: best.expr", dir.display()))?;
    Ok(Chosen {
        tree,
        label: format!(
            "{} (run {} seed {}, generation {})",
            dir.display(),
            run.config.name,
            run.seed,
            run.best.generation
        ),
        run: Some(run),
    })
}

impl ServoArgs {
    /// The configuration to simulate `chosen` on: a run's own settings
    /// (unless --config or --config-file names others), then --set,
    /// --sensor and --trajectory.
    pub fn run_config_for(&self, chosen: &Chosen) -> anyhow::Result<RunConfig> {
        let Some(run) = chosen
            .run
            .as_ref()
            .filter(|_| self.config.is_none() && self.config_file.is_none())
        else {
            return self.run_config();
        };
        let mut overrides = overrides_from_preset(&run.config);
        overrides.extend(self.overrides.iter().cloned());
        overrides.extend(flag_overrides(self.sensor, self.trajectory.as_deref())?);
        let config = RunConfig::load(Some(&run.config.name), None, &overrides)
            .with_context(|| "the run's configuration with the given settings")?;
        super::report::warn_pointless(&config.servo);
        Ok(config)
    }

    /// The scenario to simulate `chosen` on (see [`ServoArgs::run_config_for`]).
    pub fn scenario_for(&self, chosen: &Chosen) -> anyhow::Result<Scenario> {
        let config = self.run_config_for(chosen)?;
        Scenario::new(&config.servo).context("cannot set up the simulation")
    }
}

/// Where a command writes its figures and data, and how it reports.
#[derive(Debug, Args)]
pub struct OutputArgs {
    /// Folder for the figures (SVG and PNG) and their data (CSV); created if missing.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Print one JSON object instead of a report.
    #[arg(long)]
    pub json: bool,
}

impl OutputArgs {
    /// Creates the output folder.
    pub fn create(&self) -> anyhow::Result<&Path> {
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("--out: cannot create {}", self.out.display()))?;
        Ok(&self.out)
    }
}

/// The PID's settling time: given, or the sweep's best on the tuning scenario.
pub struct PidChoice {
    pub ts: f64,
    /// Whether it came from the sweep (else from the command line).
    pub swept: bool,
}

/// `--pid-ts` checked, or the best of the default sweep on the servo of
/// `servo` and `chosen` (the configuration's own trajectory: the PID is
/// tuned where the controller was evolved).
pub fn pid_choice(
    given: Option<f64>,
    servo: &ServoArgs,
    chosen: &Chosen,
) -> anyhow::Result<PidChoice> {
    if let Some(ts) = given {
        anyhow::ensure!(
            ts > 0.0 && ts.is_finite(),
            "--pid-ts must be a positive number of seconds, got {ts}"
        );
        return Ok(PidChoice { ts, swept: false });
    }
    let tuning_args = ServoArgs {
        config: servo.config.clone(),
        config_file: servo.config_file.clone(),
        overrides: servo.overrides.clone(),
        sensor: servo.sensor,
        trajectory: None,
    };
    let tuning = tuning_args.scenario_for(chosen)?;
    let progress = StepProgress::new("PID sweep simulations", default_sweep_len());
    let best = default_sweep_best(&tuning, &|| progress.step());
    progress.finish();
    Ok(PidChoice {
        ts: best.ts,
        swept: true,
    })
}
