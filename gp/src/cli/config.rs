//! `servogp config`: the built-in configurations, listed or shown in full as TOML.

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use gp::runs::config::{RunConfig, preset, preset_names};

use super::output::print_json;

#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// Print this configuration as TOML, every setting included (a starting point for
    /// --config-file).
    #[arg(long, value_name = "NAME")]
    show: Option<String>,
    /// Print one JSON object instead (the list, or the configuration's settings).
    #[arg(long)]
    json: bool,
}

pub fn run(a: ConfigArgs) -> anyhow::Result<ExitCode> {
    match a.show {
        Some(name) => {
            let config = preset(&name)?;
            if a.json {
                print_json(&serde_json::to_value(&config)?);
            } else {
                print!("{}", config.to_toml_annotated());
            }
        }
        None => {
            let configs = preset_names()
                .iter()
                .map(|name| preset(name))
                .collect::<Result<Vec<_>, _>>()?;
            if a.json {
                let list: Vec<_> = configs
                    .iter()
                    .map(|c| {
                        json!({
                            "name": c.name,
                            "terminals": terminal_names(c),
                            "mutation_prob": c.gp.mutation_prob,
                            "sensor": c.servo.sensor.kind.name(),
                        })
                    })
                    .collect();
                print_json(&json!({ "configs": list }));
            } else {
                for c in &configs {
                    println!(
                        "{:<7} terminals {:<10} mutation {:.1}  sensor {}",
                        c.name,
                        terminal_names(c).join(" "),
                        c.gp.mutation_prob,
                        c.servo.sensor.kind.name()
                    );
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn terminal_names(c: &RunConfig) -> Vec<&'static str> {
    c.gp.terminals.iter().map(|s| s.name()).collect()
}
