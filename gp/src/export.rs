//! Champion controllers as Rust source: single modules and the `generated/` crate.
//!
//! A champion is emitted in its canonical simplified form, the tree whose
//! closed-loop J is its fitness, so the compiled module reproduces the J of
//! its run bit for bit. The `generated/` crate is described by a manifest
//! (`generated/controllers.toml`: each champion's expression and provenance,
//! and the PID reference); [`render_crate`] turns the manifest into the
//! crate's source files, so a freshness check is a comparison of text.

use serde::{Deserialize, Serialize};

use codegen::Tree;
use codegen::rust::emit::{EmitOptions, Provenance, emit};
use codegen::rust::emit_pid::{PidModule, emit_pid};

use crate::runs::config::RunConfig;
use crate::runs::run::RunRecord;
use crate::runs::tool_version;
use crate::sim::params::PlantParams;
use crate::sim::pid::PidGains;

/// Why a module or the crate could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// An expression in the manifest does not parse.
    #[error("controller `{name}`: {source}")]
    Parse {
        name: String,
        source: codegen::ParseError,
    },
    /// The manifest's configuration is invalid.
    #[error("controller `{name}`: {source}")]
    Config {
        name: String,
        source: crate::runs::config::ConfigError,
    },
    /// The emitter rejected a name or limit.
    #[error("controller `{name}`: {source}")]
    Emit {
        name: String,
        source: codegen::rust::emit::EmitError,
    },
    /// Two entries share a name.
    #[error("two controllers are named `{0}`")]
    DuplicateName(String),
    /// The manifest is not valid TOML or does not fit the schema.
    #[error("manifest: {0}")]
    Manifest(String),
}

/// An emitted champion module.
#[derive(Clone, Debug, PartialEq)]
pub struct ChampionModule {
    /// The module's source text.
    pub text: String,
    /// The nodes of the canonical form it computes.
    pub simplified_nodes: usize,
}

/// The module of `tree`'s canonical form, with the provenance of `record` if it came from a run.
pub fn champion_module(
    tree: &Tree,
    name: &str,
    plant: &PlantParams,
    record: Option<&RunRecord>,
) -> Result<ChampionModule, codegen::rust::emit::EmitError> {
    let provenance = record.map(|r| Origin {
        configuration: r.config.name.clone(),
        seed: r.seed,
        generation: r.best.generation,
        j: r.best.j,
    });
    module_with_origin(tree, name, plant, provenance.as_ref())
}

/// Where a champion came from.
struct Origin {
    configuration: String,
    seed: u64,
    generation: usize,
    j: f64,
}

fn module_with_origin(
    tree: &Tree,
    name: &str,
    plant: &PlantParams,
    origin: Option<&Origin>,
) -> Result<ChampionModule, codegen::rust::emit::EmitError> {
    let canon = codegen::simplify(tree);
    let provenance = Provenance {
        configuration: origin.map(|o| o.configuration.clone()),
        seed: origin.map(|o| o.seed),
        generation: origin.map(|o| o.generation),
        j: origin.map(|o| o.j),
        original: Some(tree.to_string()),
        simplified: Some(canon.to_string()),
        linear: Some(canon.difference_equation()),
        tool: tool_version(),
    };
    let options = EmitOptions {
        name: name.to_string(),
        control_min: plant.control_min,
        control_max: plant.control_max,
        provenance,
    };
    let simplified = canon.to_tree();
    Ok(ChampionModule {
        text: emit(&simplified, &options)?,
        simplified_nodes: simplified.len(),
    })
}

/// One champion of the `generated/` crate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChampionEntry {
    /// Module name (letters, digits, `_`).
    pub name: String,
    /// The preset the run started from.
    pub config: String,
    /// The `--set` overrides of the run, e.g. `gp.population=300`.
    #[serde(default)]
    pub overrides: Vec<String>,
    /// The run's seed.
    pub seed: u64,
    /// The generation the champion was found in.
    pub generation: usize,
    /// Its J as the run recorded it (`run.json`, `best.j`).
    pub j: f64,
    /// The champion as the run found it (before simplification).
    pub expr: String,
}

impl ChampionEntry {
    /// The run configuration the champion was evolved and scored with.
    pub fn run_config(&self) -> Result<RunConfig, crate::runs::config::ConfigError> {
        RunConfig::load(Some(&self.config), None, &self.overrides)
    }
}

/// The PID reference module of the `generated/` crate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidEntry {
    /// Module name.
    pub name: String,
    /// The preset whose servo settings it is scored with.
    pub config: String,
    /// The settling time t_s the gains come from (eq. 5).
    pub settling_time: f64,
    /// Its J on the learning trajectory, as `servogp pid --ts` reports it.
    pub j: f64,
}

const MANIFEST_HEADER: &str = "\
# The controllers of the generated crate: champions of real runs and the PID reference.
# Add a champion with `servogp export --run DIR --name NAME --add-to generated/controllers.toml`,
# then write the modules with `servogp generate` (`--check` tells whether they are fresh).

";

/// `generated/controllers.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The evolved controllers.
    #[serde(default, rename = "champion", skip_serializing_if = "Vec::is_empty")]
    pub champions: Vec<ChampionEntry>,
    /// The PID reference modules.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pid: Vec<PidEntry>,
}

impl Manifest {
    /// Parses a manifest.
    pub fn from_toml(text: &str) -> Result<Manifest, ExportError> {
        toml::from_str(text).map_err(|e| ExportError::Manifest(e.to_string()))
    }

    /// The manifest as TOML, under a comment saying how it is maintained.
    pub fn to_toml(&self) -> String {
        let mut text = String::from(MANIFEST_HEADER);
        text.push_str(&toml::to_string_pretty(self).expect("manifests serialize"));
        text
    }
}

/// The source files of the `generated/` crate: `(path under src/, text)`,
/// one module per entry plus `lib.rs`.
pub fn render_crate(manifest: &Manifest) -> Result<Vec<(String, String)>, ExportError> {
    let mut names: Vec<&str> = Vec::new();
    let mut files = Vec::new();
    for c in &manifest.champions {
        let err_name = || c.name.clone();
        if names.contains(&c.name.as_str()) {
            return Err(ExportError::DuplicateName(c.name.clone()));
        }
        names.push(&c.name);
        let tree = codegen::parse(&c.expr).map_err(|source| ExportError::Parse {
            name: err_name(),
            source,
        })?;
        let config = c.run_config().map_err(|source| ExportError::Config {
            name: err_name(),
            source,
        })?;
        let origin = Origin {
            configuration: config_label(c),
            seed: c.seed,
            generation: c.generation,
            j: c.j,
        };
        let module = module_with_origin(&tree, &c.name, &config.servo.plant, Some(&origin))
            .map_err(|source| ExportError::Emit {
                name: err_name(),
                source,
            })?;
        files.push((format!("{}.rs", c.name), module.text));
    }
    for p in &manifest.pid {
        if names.contains(&p.name.as_str()) {
            return Err(ExportError::DuplicateName(p.name.clone()));
        }
        names.push(&p.name);
        let config =
            RunConfig::load(Some(&p.config), None, &[]).map_err(|source| ExportError::Config {
                name: p.name.clone(),
                source,
            })?;
        let gains = PidGains::from_settling_time(p.settling_time, &config.servo.plant);
        let module = PidModule {
            kp: gains.kp,
            ki: gains.ki,
            kd: gains.kd,
            control_period: config.servo.clock.control_period,
            settling_time: p.settling_time,
        };
        let plant = &config.servo.plant;
        let text = emit_pid(
            &module,
            &p.name,
            plant.control_min,
            plant.control_max,
            Some(p.j),
            &tool_version(),
        )
        .map_err(|source| ExportError::Emit {
            name: p.name.clone(),
            source,
        })?;
        files.push((format!("{}.rs", p.name), text));
    }
    files.push(("lib.rs".to_string(), render_lib(&names)));
    Ok(files)
}

/// A champion's configuration as the preamble shows it: the preset and its overrides.
fn config_label(c: &ChampionEntry) -> String {
    if c.overrides.is_empty() {
        c.config.clone()
    } else {
        format!("{} with {}", c.config, c.overrides.join(", "))
    }
}

/// `lib.rs`: the modules and a table of all controllers behind one trait.
fn render_lib(names: &[&str]) -> String {
    let mut s = String::from(
        "//! Champion controllers emitted by `servogp generate` from `controllers.toml`, and the\n\
         //! PID reference. Generated code only: never edit by hand; change the manifest and run\n\
         //! `servogp generate` (`--check` tells whether these files are fresh).\n\n",
    );
    for n in names {
        // Emitted by prettyplease, not rustfmt: `cargo fmt` must leave them as they are.
        s.push_str(&format!("#[rustfmt::skip]\npub mod {n};\n"));
    }
    s.push_str(
        "\n/// What every emitted controller offers.\n\
         pub trait Step {\n    \
         /// Returns to the state before the first cycle.\n    \
         fn reset(&mut self);\n    \
         /// One control cycle: the clamped control.\n    \
         fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64;\n\
         }\n",
    );
    for n in names {
        s.push_str(&format!(
            "\nimpl Step for {n}::Controller {{\n    fn reset(&mut self) {{\n        {n}::Controller::reset(self)\n    }}\n    \
             fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64 {{\n        {n}::Controller::step(self, r, p, v, a)\n    }}\n}}\n"
        ));
    }
    s.push_str("\n/// Every controller in the crate, by module name, each in its initial state.\n");
    s.push_str("pub fn controllers() -> Vec<(&'static str, Box<dyn Step>)> {\n    vec![\n");
    for n in names {
        s.push_str(&format!(
            "        (\"{n}\", Box::new({n}::Controller::new())),\n"
        ));
    }
    s.push_str("    ]\n}\n");
    s
}
