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
use codegen::rust::emit::{EmitOptions, NamedConstant, Provenance, emit};
use codegen::rust::emit_pid::{PidModule, emit_pid};

use crate::runs::config::RunConfig;
use crate::runs::run::RunRecord;
use crate::runs::tool_version;
use crate::sim::Scenario;
use crate::sim::params::{Oscillation, SensorKind, ServoParams, TrajectoryKind};
use crate::sim::pid::{PAPER_TS, PidGains, at_paper_ts_training};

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
    /// The servo settings a champion was tuned on cannot be simulated
    /// (for its PID's J), e.g. a trajectory file that is gone.
    #[error("controller `{name}`: {source}")]
    Scenario {
        name: String,
        source: crate::sim::SimError,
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

/// The module of `tree`'s canonical form, with the provenance of `record`
/// if it came from a run (its servo settings, J and the PID's J there), on
/// the default servo's control limits and period otherwise.
pub fn champion_module(
    tree: &Tree,
    name: &str,
    record: Option<&RunRecord>,
) -> Result<ChampionModule, ExportError> {
    let origin = record.map(|r| Origin {
        configuration: r.config.name.clone(),
        seed: r.seed,
        generation: r.best.generation,
        j: r.best.j,
        servo: r.config.servo.clone(),
        recorded: "`config.servo` in the run's `run.json`".to_string(),
    });
    module_with_origin(tree, name, origin.as_ref())
}

/// Where a champion came from, and the servo it was tuned on.
struct Origin {
    configuration: String,
    seed: u64,
    generation: usize,
    j: f64,
    servo: ServoParams,
    /// Where every setting of `servo` is written down.
    recorded: String,
}

fn module_with_origin(
    tree: &Tree,
    name: &str,
    origin: Option<&Origin>,
) -> Result<ChampionModule, ExportError> {
    let canon = codegen::simplify(tree);
    let default_servo = ServoParams::default();
    let servo = origin.map_or(&default_servo, |o| &o.servo);
    let (purpose, constants) = purpose(servo, origin).map_err(|source| ExportError::Scenario {
        name: name.to_string(),
        source,
    })?;
    let provenance = Provenance {
        configuration: origin.map(|o| o.configuration.clone()),
        seed: origin.map(|o| o.seed),
        generation: origin.map(|o| o.generation),
        j: origin.map(|o| o.j),
        original: Some(tree.to_string()),
        simplified: Some(canon.to_string()),
        linear: Some(linear_part(&canon)),
        tool: tool_version(),
        purpose,
        constants,
    };
    let options = EmitOptions {
        name: name.to_string(),
        control_min: servo.plant.control_min,
        control_max: servo.plant.control_max,
        provenance,
    };
    let simplified = canon.to_tree();
    let text = emit(&simplified, &options).map_err(|source| ExportError::Emit {
        name: name.to_string(),
        source,
    })?;
    Ok(ChampionModule {
        text,
        simplified_nodes: simplified.len(),
    })
}

/// The difference equation with the nonlinear remainder named, not
/// written out again: it is part of the expression the preamble shows.
fn linear_part(canon: &codegen::Canonical) -> String {
    let equation = canon.linear_equation();
    match &canon.nonlinear {
        None => equation,
        Some(_) if canon.linear.is_empty() && canon.constant == 0.0 => {
            format!("{equation}\nN[k]: the whole expression above (there is no linear part)")
        }
        Some(n) => format!(
            "{equation}\nN[k]: the nonlinear remainder, the {}-node subtree of the expression above \
             that is no linear term",
            n.len()
        ),
    }
}

/// What the module says it was made for: Markdown lines and the constants
/// code can use. Without an origin, only what holds for any servo of the
/// default's period and limits.
fn purpose(
    servo: &ServoParams,
    origin: Option<&Origin>,
) -> Result<(Vec<String>, Vec<NamedConstant>), crate::sim::SimError> {
    let period = servo.clock.control_period;
    let plant = &servo.plant;
    let mut lines = vec![
        format!(
            "- **Control period**: call `step` once every {period} s (`CONTROL_PERIOD_S`) and \
             apply its output until the next call (a zero-order hold); each `U` delays by one period."
        ),
        "- **Inputs** of `step(r, p, v, a)`: `r` the reference position, `p` the measured \
         position (both in the paper's length unit, the metre), `v` the measured velocity \
         (unit/s), `a` the measured acceleration (unit/s²), as the sensor below gives them; \
         `C`, its previous output, the controller keeps itself."
            .to_string(),
        format!(
            "- **Output**: u, the force command divided by the plant gain K (F = K·u), clamped \
             to [`CONTROL_MIN`, `CONTROL_MAX`] = [{}, {}].",
            plant.control_min, plant.control_max
        ),
    ];
    let mut constants = vec![NamedConstant {
        name: "CONTROL_PERIOD_S".into(),
        doc: "The control period Δ* in seconds: `step` is called once per period.".into(),
        value: period,
    }];
    let Some(origin) = origin else {
        lines.push(
            "- **Tuned on**: not recorded (exported from an expression, not a run); the \
             period and the limits above are the default servo's (docs/model.md §1, §2)."
                .to_string(),
        );
        return Ok((lines, constants));
    };
    let sensor = &servo.sensor;
    lines.push(format!(
        "- **Sensor** (docs/model.md §4): {}.",
        match sensor.kind {
            SensorKind::Ideal => {
                "ideal: P, V and A are the true position, velocity and acceleration".to_string()
            }
            SensorKind::RealA => format!(
                "real-a: an encoder of {} counts per unit (P = floor(n·p)/n), V and A by \
                 differences of P over the period",
                sensor.counts_per_unit
            ),
            SensorKind::RealB => format!(
                "real-b: an encoder of {} counts per unit (P = floor(n·p)/n), V and A by the \
                 filtered derivative with T_f = {} s",
                sensor.counts_per_unit, sensor.filter_time_constant
            ),
        }
    ));
    lines.push(format!(
        "- **Plant** (docs/model.md §2): K = {}, I = {}, F_s = {}, F_c = {}, F_v = {}, \
         v_s = {}, α = {}, {} sub-steps per period.",
        plant.gain,
        plant.inertia,
        plant.static_friction,
        plant.coulomb_friction,
        plant.viscous_friction,
        plant.stribeck_velocity,
        plant.stick_band,
        servo.clock.substeps
    ));
    let training = Scenario::training(servo)?;
    let trajectories: Vec<String> = training
        .iter()
        .map(|scn| {
            let t = &scn.params().trajectory;
            let windows: Vec<String> = scn
                .window_seconds()
                .iter()
                .map(|[a, b]| format!("({a}, {b}]"))
                .collect();
            let name = match (t.kind, &t.csv) {
                (TrajectoryKind::Learning, _) => {
                    format!("the learning trajectory (slope {})", t.slope)
                }
                (_, Some(csv)) => format!("the trajectory of {}", csv.display()),
                (kind, None) => format!("the {} trajectory", kind.name()),
            };
            format!("{name} over {} s", windows.join(" ∪ "))
        })
        .collect();
    let fitness = &servo.fitness;
    let penalty = if fitness.penalty_enabled {
        format!(
            "; a control with more than {} {} scores {:e}",
            fitness.zero_crossing_limit,
            match fitness.oscillation {
                Oscillation::ZeroCrossings => "sign changes".to_string(),
                Oscillation::DirectionChanges => format!(
                    "sign changes, or more than {} direction changes,",
                    fitness.direction_change_limit
                ),
            },
            fitness.penalty
        )
    } else {
        "; no oscillation penalty".to_string()
    };
    lines.push(format!(
        "- **Fitness** (docs/model.md §6): J, the mean squared error p_ref − p on {}{}{penalty}. \
         Every setting: {}.",
        trajectories.join(", and on "),
        if training.len() > 1 {
            " (J the mean over them)"
        } else {
            ""
        },
        origin.recorded
    ));
    let pid = at_paper_ts_training(&training);
    lines.push(format!(
        "- **J = {}** there (`J`); the PID at t_s = {PAPER_TS} s (docs/model.md §7), the \
         reference of Tables 4 and 5, has J = {} on the same servo (`PID_J`).",
        format_j(origin.j),
        format_j(pid.outcome.j)
    ));
    constants.extend([
        NamedConstant {
            name: "J".into(),
            doc: "Its fitness J on the servo it was tuned on (docs/model.md §6).".into(),
            value: origin.j,
        },
        NamedConstant {
            name: "PID_J".into(),
            doc: "The J of the PID at t_s = `PID_SETTLING_TIME_S` on the same servo.".into(),
            value: pid.outcome.j,
        },
        NamedConstant {
            name: "PID_SETTLING_TIME_S".into(),
            doc: "The settling time of that PID (the paper's), in seconds.".into(),
            value: PAPER_TS,
        },
    ]);
    // A non-finite J (an invalid or penalized run) has no constant to hold it.
    constants.retain(|c| c.value.is_finite());
    Ok((lines, constants))
}

/// J with four significant digits.
fn format_j(j: f64) -> String {
    if j.is_finite() {
        format!("{j:.3e}")
    } else {
        format!("{j}")
    }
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
            recorded: format!(
                "the preset {} with the overrides above (`servogp config --show {}` prints the preset)",
                c.config, c.config
            ),
            servo: config.servo,
        };
        let module = module_with_origin(&tree, &c.name, Some(&origin))?;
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
