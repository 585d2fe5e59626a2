//! The options that choose the simulated servo, shared by `eval` and `pid`,
//! and the settings laid over a configuration, shared by `evolve` and `experiment`.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use gp::runs::config::{DEFAULT_PRESET, RunConfig};
use gp::sim::Scenario;
use gp::sim::params::{SensorKind, ServoParams, TrajectoryKind};

/// Sensor scenario names on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SensorArg {
    /// Exact position, velocity and acceleration (paper §3.2).
    Ideal,
    /// Quantized encoder, differences (paper §3.3, scenario a).
    RealA,
    /// Quantized encoder, filtered derivative (paper §3.3, scenario b).
    RealB,
}

#[derive(Debug, Args, Default)]
pub struct ServoArgs {
    /// Built-in configuration whose servo settings are used.
    #[arg(long, value_name = "NAME", default_value = DEFAULT_PRESET)]
    pub config: String,
    /// TOML file laid over the configuration.
    #[arg(long, value_name = "FILE")]
    pub config_file: Option<PathBuf>,
    /// Override one setting, e.g. `--set servo.plant.static_friction=2.5` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Sensor scenario (overrides the configuration's).
    #[arg(long, value_enum)]
    pub sensor: Option<SensorArg>,
    /// Reference trajectory: learning, composite-a, composite-b, or a CSV file of t,p rows.
    #[arg(long, value_name = "NAME|FILE.csv")]
    pub trajectory: Option<String>,
}

impl ServoArgs {
    /// The configuration with the sensor and trajectory options applied.
    pub fn run_config(&self) -> anyhow::Result<RunConfig> {
        let mut config =
            RunConfig::load(&self.config, self.config_file.as_deref(), &self.overrides)?;
        apply(&mut config.servo, self.sensor, self.trajectory.as_deref())?;
        config.validate()?;
        Ok(config)
    }

    /// The scenario to simulate.
    pub fn scenario(&self) -> anyhow::Result<Scenario> {
        let config = self.run_config()?;
        Scenario::new(&config.servo).context("cannot set up the simulation")
    }
}

/// Applies `--sensor` and `--trajectory` to servo parameters.
pub fn apply(
    servo: &mut ServoParams,
    sensor: Option<SensorArg>,
    trajectory: Option<&str>,
) -> anyhow::Result<()> {
    if let Some(s) = sensor {
        servo.sensor.kind = match s {
            SensorArg::Ideal => SensorKind::Ideal,
            SensorArg::RealA => SensorKind::RealA,
            SensorArg::RealB => SensorKind::RealB,
        };
    }
    if let Some(t) = trajectory {
        let kind = match t {
            "learning" => TrajectoryKind::Learning,
            "composite-a" => TrajectoryKind::CompositeA,
            "composite-b" => TrajectoryKind::CompositeB,
            path if path.ends_with(".csv") || std::path::Path::new(path).exists() => {
                servo.trajectory.csv = Some(PathBuf::from(path));
                TrajectoryKind::Csv
            }
            other => anyhow::bail!(
                "--trajectory: unknown trajectory `{other}`; use learning, composite-a, composite-b or a .csv file"
            ),
        };
        if kind != servo.trajectory.kind {
            // A trajectory brings its own default fitness windows.
            servo.trajectory.windows = None;
        }
        servo.trajectory.kind = kind;
    }
    Ok(())
}

/// Settings laid over a built-in configuration, shared by `evolve` and `experiment`.
#[derive(Debug, Args, Default)]
pub struct SettingsArgs {
    /// TOML file laid over the configuration.
    #[arg(long, value_name = "FILE")]
    pub config_file: Option<PathBuf>,
    /// Override one setting, e.g. `--set gp.tournament_size=5` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Population size (overrides gp.population).
    #[arg(long, value_name = "N")]
    pub pop: Option<usize>,
    /// Number of generations (overrides gp.generations).
    #[arg(long, value_name = "G")]
    pub gens: Option<usize>,
}

impl SettingsArgs {
    /// The preset `name` with the file, the `--set` overrides, then `--pop` and `--gens` laid over it.
    pub fn load(&self, name: &str) -> anyhow::Result<RunConfig> {
        let mut overrides = self.overrides.clone();
        if let Some(p) = self.pop {
            overrides.push(format!("gp.population={p}"));
        }
        if let Some(g) = self.gens {
            overrides.push(format!("gp.generations={g}"));
        }
        Ok(RunConfig::load(
            name,
            self.config_file.as_deref(),
            &overrides,
        )?)
    }
}
