//! The options that choose the simulated servo, shared by `eval` and `pid`,
//! and the settings laid over a configuration, shared by `evolve` and `experiment`.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use gp::runs::config::RunConfig;
use gp::sim::Scenario;
use gp::sim::params::{SensorKind, TrajectoryKind};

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
    /// Built-in configuration whose servo settings are used (default: the config file's
    /// `name`, else NA02).
    #[arg(long, value_name = "NAME")]
    pub config: Option<String>,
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
    /// The configuration with the sensor and trajectory options applied;
    /// warns on stderr about pointless settings.
    pub fn run_config(&self) -> anyhow::Result<RunConfig> {
        let mut overrides = self.overrides.clone();
        overrides.extend(flag_overrides(self.sensor, self.trajectory.as_deref())?);
        let config = RunConfig::load(
            self.config.as_deref(),
            self.config_file.as_deref(),
            &overrides,
        )?;
        super::output::warn_pointless(&config.servo);
        Ok(config)
    }

    /// The scenario to simulate.
    pub fn scenario(&self) -> anyhow::Result<Scenario> {
        let config = self.run_config()?;
        Scenario::new(&config.servo).context("cannot set up the simulation")
    }
}

/// `--sensor` and `--trajectory` as the settings they change, laid over
/// the configuration after `--set` and validated with everything else.
/// Fitness windows set in a file or with `--set` are kept for the new
/// trajectory (and checked against its duration); unset, the trajectory's
/// own apply.
pub fn flag_overrides(
    sensor: Option<SensorArg>,
    trajectory: Option<&str>,
) -> anyhow::Result<Vec<String>> {
    let quoted = |text: &str| toml::Value::String(text.to_string()).to_string();
    let mut out = Vec::new();
    if let Some(s) = sensor {
        let kind = match s {
            SensorArg::Ideal => SensorKind::Ideal,
            SensorArg::RealA => SensorKind::RealA,
            SensorArg::RealB => SensorKind::RealB,
        };
        out.push(format!("servo.sensor.kind={}", quoted(kind.name())));
    }
    if let Some(t) = trajectory {
        let kind = match TrajectoryKind::built_in(t) {
            Some(kind) => kind,
            None if t.ends_with(".csv") || std::path::Path::new(t).exists() => {
                out.push(format!("servo.trajectory.csv={}", quoted(t)));
                TrajectoryKind::Csv
            }
            None => {
                let names: Vec<&str> = TrajectoryKind::BUILT_IN.map(TrajectoryKind::name).into();
                anyhow::bail!(
                    "--trajectory: unknown trajectory `{t}`; use {} or a .csv file",
                    names.join(", ")
                )
            }
        };
        out.push(format!("servo.trajectory.kind={}", quoted(kind.name())));
    }
    Ok(out)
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
    /// The preset `name` (`None`: the file's, else the default) with the
    /// file, the `--set` overrides, `extra` (settings given by other flags),
    /// then `--pop` and `--gens` laid over it.
    pub fn load(&self, name: Option<&str>, extra: &[String]) -> anyhow::Result<RunConfig> {
        let mut overrides = self.overrides.clone();
        overrides.extend_from_slice(extra);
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
