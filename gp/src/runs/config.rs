//! Run configurations: the paper's 27 presets and how a user changes them.
//!
//! A [`RunConfig`] is everything that determines a run besides its seed: the
//! GP settings and the servo model. It starts from a built-in preset (`F01` …
//! `NAVC03` for ideal sensors, Table 3; `F01a` … `NA03b` for real sensors,
//! Table 5), then a TOML file and `key=value` overrides are laid over it, and
//! the result is validated as a whole. Unknown keys and wrong types are errors
//! that name the key and, for files, the line.

use std::path::Path;

use codegen::Signal;
use codegen::hash::{fnv1a64, splitmix64};
use serde::{Deserialize, Serialize};

use crate::engine::GpParams;
use crate::runs::profile::{latest_version, profile_comment, profile_layer, profile_names};
use crate::sim::params::{SensorKind, ServoParams};

/// The preset used when none is named: the paper's best configuration.
pub const DEFAULT_PRESET: &str = "NA02";

/// Everything that determines a run except its seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// The configuration's name, e.g. `NA02`; it names run directories.
    pub name: String,
    /// GP settings (population, operators, terminal set…).
    pub gp: GpParams,
    /// The servo model, sensors, trajectory and fitness.
    pub servo: ServoParams,
    /// The profile laid over the preset (docs/model.md §13.9), if any; its
    /// settings are recorded with the others. Written only when set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// The version of the profile's content (docs/model.md §13.9): the
    /// latest when a configuration names none, and always recorded with a
    /// profile, so that a record reruns as it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile_version: Option<u32>,
}

impl Default for RunConfig {
    fn default() -> Self {
        preset(DEFAULT_PRESET).expect("the default preset exists")
    }
}

/// Why a configuration could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The preset name is not one of the 27.
    #[error("unknown configuration `{name}`; known: {}", preset_names().join(" "))]
    UnknownPreset { name: String },
    /// The TOML file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    /// The TOML file is not valid TOML or does not fit the configuration schema.
    #[error("config file {path}: {message}")]
    File { path: String, message: String },
    /// A `--set key=value` override is malformed or does not fit the schema.
    #[error("override `{text}`: {message}")]
    Override { text: String, message: String },
    /// The file's `name` is not the configuration named with `--config`.
    #[error(
        "config file {path} sets name = \"{in_file}\" but the configuration named is {named}; \
         remove the file's `name` line to lay it over {named}, or drop the configuration name to run {in_file}"
    )]
    NameConflict {
        path: String,
        in_file: String,
        named: String,
    },
    /// The merged configuration has an invalid value.
    #[error("invalid configuration: {0}")]
    Invalid(String),
}

/// A terminal-set family of Table 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Family {
    prefix: &'static str,
    terminals: &'static [Signal],
}

const FAMILIES: [Family; 5] = [
    Family {
        prefix: "F",
        terminals: &[Signal::R, Signal::C, Signal::P, Signal::V, Signal::A],
    },
    Family {
        prefix: "NA",
        terminals: &[Signal::R, Signal::C, Signal::P, Signal::V],
    },
    Family {
        prefix: "NV",
        terminals: &[Signal::R, Signal::C, Signal::P, Signal::A],
    },
    Family {
        prefix: "NAV",
        terminals: &[Signal::R, Signal::C, Signal::P],
    },
    Family {
        prefix: "NAVC",
        terminals: &[Signal::R, Signal::P],
    },
];

/// Families run with real sensors in Table 5.
const REAL_SENSOR_FAMILIES: [&str; 2] = ["F", "NA"];

/// The names of all 27 presets, in the paper's order (Table 3, then Table 5).
pub fn preset_names() -> Vec<String> {
    let mut names = Vec::with_capacity(27);
    for f in &FAMILIES {
        for m in 1..=3 {
            names.push(format!("{}0{m}", f.prefix));
        }
    }
    for suffix in ["a", "b"] {
        for f in REAL_SENSOR_FAMILIES {
            for m in 1..=3 {
                names.push(format!("{f}0{m}{suffix}"));
            }
        }
    }
    names
}

/// The built-in configuration `name` (case-sensitive, e.g. `NA02`, `F01a`).
pub fn preset(name: &str) -> Result<RunConfig, ConfigError> {
    let unknown = || ConfigError::UnknownPreset {
        name: name.to_string(),
    };
    if !preset_names().iter().any(|n| n == name) {
        return Err(unknown());
    }
    let (stem, sensor) = match name.strip_suffix('a') {
        Some(stem) => (stem, SensorKind::RealA),
        None => match name.strip_suffix('b') {
            Some(stem) => (stem, SensorKind::RealB),
            None => (name, SensorKind::Ideal),
        },
    };
    let (prefix, digits) = stem.split_at(stem.len() - 2);
    let family = FAMILIES
        .iter()
        .find(|f| f.prefix == prefix)
        .ok_or_else(unknown)?;
    let mutation = match digits {
        "01" => 0.1,
        "02" => 0.2,
        "03" => 0.3,
        _ => return Err(unknown()),
    };
    let gp = GpParams {
        terminals: family.terminals.to_vec(),
        mutation_prob: mutation,
        ..GpParams::default()
    };
    let mut servo = ServoParams::default();
    servo.sensor.kind = sensor;
    Ok(RunConfig {
        name: name.to_string(),
        gp,
        servo,
        profile: None,
        profile_version: None,
    })
}

impl RunConfig {
    /// Builds a configuration: the preset, then the TOML file, then the
    /// `key=value` overrides (TOML values, dotted keys such as
    /// `gp.population=100`; a bare word is taken as a string), then validation.
    ///
    /// `preset_name` is the preset the user named; `None` starts from the
    /// preset the file's `name` names (a file written by `servogp config
    /// --show`), or [`DEFAULT_PRESET`]. A file whose `name` contradicts a
    /// named preset is refused: it would run another configuration's
    /// settings under either name.
    pub fn load(
        preset_name: Option<&str>,
        file: Option<&Path>,
        overrides: &[String],
    ) -> Result<RunConfig, ConfigError> {
        let layer = match file {
            Some(path) => Some(read_layer(path)?),
            None => None,
        };
        let file_name = layer
            .as_ref()
            .and_then(|(_, table)| match table.get("name") {
                Some(toml::Value::String(name)) => Some(name.clone()),
                _ => None,
            });
        let base_name = match (preset_name, &file_name) {
            (Some(named), Some(in_file)) if named != in_file => {
                return Err(ConfigError::NameConflict {
                    path: layer.expect("a file was read").0,
                    in_file: in_file.clone(),
                    named: named.to_string(),
                });
            }
            (Some(named), _) => named.to_string(),
            (None, Some(in_file)) if preset_names().contains(in_file) => in_file.clone(),
            (None, _) => DEFAULT_PRESET.to_string(),
        };
        let base = preset(&base_name)?;
        // The user's layers first on their own, to see whether they name a
        // profile, which goes between the preset and them.
        let mut user = toml::Table::new();
        if let Some((_, table)) = layer {
            merge(&mut user, table);
        }
        for text in overrides {
            let table = parse_override(text).map_err(|message| ConfigError::Override {
                text: text.clone(),
                message,
            })?;
            merge(&mut user, table);
        }
        let mut merged = toml::Table::try_from(&base).expect("configurations serialize to TOML");
        let version = match user.get("profile_version") {
            None => None,
            Some(toml::Value::Integer(v)) if *v >= 1 && *v <= i64::from(u32::MAX) => {
                Some(*v as u32)
            }
            Some(other) => {
                return Err(ConfigError::Invalid(format!(
                    "profile_version must be a positive integer, got {other}"
                )));
            }
        };
        match user.get("profile") {
            Some(toml::Value::String(name)) => {
                merge(
                    &mut merged,
                    profile_layer(name, version).map_err(ConfigError::Invalid)?,
                );
                if version.is_none() {
                    let latest = latest_version(name).map_err(ConfigError::Invalid)?;
                    user.insert("profile_version".into(), i64::from(latest).into());
                }
            }
            Some(other) => {
                return Err(ConfigError::Invalid(format!(
                    "profile must be a profile's name ({}), got {other}",
                    profile_names().join(", ")
                )));
            }
            None if version.is_some() => {
                return Err(ConfigError::Invalid(
                    "profile_version is set without a profile".into(),
                ));
            }
            None => {}
        }
        merge(&mut merged, user);
        let mut config: RunConfig = toml::Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Invalid(e.message().to_string()))?;
        config.gp.seeds = resolve_seeds(&config.gp.seeds)?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every value of the GP and servo settings.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(ConfigError::Invalid(format!(
                "name must be non-empty and use only letters, digits, `-`, `_` and `.`, got {:?}",
                self.name
            )));
        }
        self.gp
            .validate()
            .map_err(|e| ConfigError::Invalid(e.to_string()))?;
        self.servo
            .validate()
            .map_err(|e| ConfigError::Invalid(e.to_string()))?;
        Ok(())
    }

    /// The configuration as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("configurations serialize to TOML")
    }

    /// The configuration as TOML with every setting visible (what `servogp
    /// config --show` prints): the optional trajectory settings that are not
    /// set appear as comments that say what applies instead.
    pub fn to_toml_annotated(&self) -> String {
        let text = self.to_toml();
        let t = &self.servo.trajectory;
        let mut notes = String::new();
        if t.windows.is_none() {
            let learning = format!("{:?}", crate::sim::params::LEARNING_WINDOWS);
            let own = match t.kind {
                crate::sim::params::TrajectoryKind::Learning => learning.as_str(),
                _ => "[[0.0, T]], the whole run",
            };
            notes.push_str(&format!(
                "# windows = {learning}  # fitness windows (a, b] in s; unset: the trajectory's own, here {own}\n"
            ));
        }
        if t.csv.is_none() {
            notes.push_str(
                "# csv = \"reference.csv\"  # rows of t,p; read when kind = \"csv\" (or give --trajectory FILE.csv)\n",
            );
        }
        if self.servo.extra_trajectories.is_empty() {
            notes.push_str(
                "# [[servo.extra_trajectories]]  # further training trajectories (tables like this one); J is then the mean (docs/model.md §12.4)\n",
            );
        }
        let text = append_to_table(text, "[servo.trajectory]\n", &notes);
        let text = append_to_table(
            text,
            "[servo.fitness]\n",
            &self.servo.fitness.unwritten_defaults_toml(),
        );
        let text = append_to_table(text, "[gp]\n", &self.gp.unwritten_defaults_toml());
        match &self.profile {
            Some(name) => match profile_comment(name) {
                Ok(comment) => comment + &text,
                Err(_) => text,
            },
            None => {
                let mut head = String::from(
                    "# profile: unset. `profile = \"NAME\"` (or --set profile=NAME) lays a set of \
                     search options beyond the paper over the preset (docs/model.md §13.9):\n",
                );
                for name in profile_names() {
                    head.push_str(&profile_comment(name).expect("a known profile"));
                }
                head + &text
            }
        }
    }
}

/// `lines` appended to the end of the table that starts with `header` in
/// `text` (or to the end of `text` if it has no such table).
fn append_to_table(text: String, header: &str, lines: &str) -> String {
    let Some(at) = text.find(header) else {
        return text + lines;
    };
    let body = at + header.len();
    let mut end = text[body..]
        .find("\n[")
        .map_or(text.len(), |i| body + i + 1);
    // Before the blank line that separates the table from the next.
    if text[..end].ends_with("\n\n") {
        end -= 1;
    }
    format!("{}{lines}{}", &text[..end], &text[end..])
}

/// The `key=value` overrides that turn the preset named `config.name` into
/// `config` (empty when it is the preset itself or has a name of its own).
pub fn overrides_from_preset(config: &RunConfig) -> Vec<String> {
    let Ok(base) = preset(&config.name) else {
        return Vec::new();
    };
    setting_differences(&base, config)
        .into_iter()
        .filter_map(|d| d.right.map(|v| format!("{}={v}", d.key)))
        .collect()
}

/// One setting that differs between two configurations.
#[derive(Clone, Debug, PartialEq)]
pub struct SettingDifference {
    /// The dotted key, e.g. `gp.population`.
    pub key: String,
    /// Its value on the left, as TOML (`None`: not set, the default applies).
    pub left: Option<String>,
    /// Its value on the right.
    pub right: Option<String>,
}

impl std::fmt::Display for SettingDifference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let show = |v: &Option<String>| v.clone().unwrap_or_else(|| "(not set)".to_string());
        write!(
            f,
            "{}: {} / {}",
            self.key,
            show(&self.left),
            show(&self.right)
        )
    }
}

/// Every setting whose value differs between `left` and `right`, by dotted key.
pub fn setting_differences(left: &RunConfig, right: &RunConfig) -> Vec<SettingDifference> {
    let left = toml::Table::try_from(left).expect("configurations serialize to TOML");
    let right = toml::Table::try_from(right).expect("configurations serialize to TOML");
    let mut out = Vec::new();
    table_differences("", &left, &right, &mut out);
    out
}

fn table_differences(
    prefix: &str,
    left: &toml::Table,
    right: &toml::Table,
    out: &mut Vec<SettingDifference>,
) {
    let mut keys: Vec<&String> = left.keys().chain(right.keys()).collect();
    keys.sort();
    keys.dedup();
    for key in keys {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match (left.get(key), right.get(key)) {
            (Some(toml::Value::Table(l)), Some(toml::Value::Table(r))) => {
                table_differences(&path, l, r, out)
            }
            (l, r) if l == r => {}
            (l, r) => out.push(SettingDifference {
                key: path,
                left: l.map(toml::Value::to_string),
                right: r.map(toml::Value::to_string),
            }),
        }
    }
}

/// Reads a config file as one layer; returns its shown path and its table.
/// The seeds as s-expressions: a file, module or run directory is read into
/// its controller's expression, so that the configuration a run records
/// holds the trees themselves and reruns without the files.
fn resolve_seeds(seeds: &[String]) -> Result<Vec<String>, ConfigError> {
    seeds
        .iter()
        .enumerate()
        .map(|(index, spec)| {
            crate::runs::controller::read_controller(spec)
                .map(|read| read.tree.to_string())
                .map_err(|message| ConfigError::Invalid(format!("gp.seeds[{index}]: {message}")))
        })
        .collect()
}

fn read_layer(path: &Path) -> Result<(String, toml::Table), ConfigError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: shown.clone(),
        source,
    })?;
    let table = parse_layer(&text).map_err(|message| ConfigError::File {
        path: shown.clone(),
        message,
    })?;
    Ok((shown, table))
}

/// Parses one layer (file text) and checks its keys and types against the
/// schema, so that errors carry the file's line and column.
fn parse_layer(text: &str) -> Result<toml::Table, String> {
    toml::from_str::<RunConfig>(text).map_err(|e| e.to_string().trim_end().to_string())?;
    toml::from_str::<toml::Table>(text).map_err(|e| e.to_string().trim_end().to_string())
}

/// Parses `key=value` as a one-line TOML document; a value that is not TOML
/// (such as `real-a`) is taken as a string.
fn parse_override(text: &str) -> Result<toml::Table, String> {
    let (key, value) = text
        .split_once('=')
        .ok_or("expected KEY=VALUE, e.g. gp.population=100")?;
    let (key, value) = (key.trim(), value.trim());
    if key.is_empty() {
        return Err("empty key".into());
    }
    let doc = format!("{key} = {value}");
    let table = match toml::from_str::<toml::Table>(&doc) {
        Ok(t) => t,
        Err(_) => {
            toml::from_str::<toml::Table>(&format!("{key} = {}", toml::Value::String(value.into())))
                .map_err(|e| e.message().to_string())?
        }
    };
    toml::from_str::<RunConfig>(&toml::to_string(&table).map_err(|e| e.to_string())?)
        .map_err(|e| e.message().to_string())?;
    Ok(table)
}

/// Lays `top` over `base`: tables merge key by key, other values replace.
fn merge(base: &mut toml::Table, top: toml::Table) {
    for (key, value) in top {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => merge(b, t),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// The seed of repetition `rep` of configuration `config` in an experiment
/// seeded with `experiment_seed`: a stable hash (FNV-1a over the name, mixed
/// with SplitMix64), identical on every platform and release.
pub fn repetition_seed(experiment_seed: u64, config: &str, rep: u32) -> u64 {
    let name = fnv1a64(config.as_bytes());
    splitmix64(splitmix64(experiment_seed ^ name) ^ u64::from(rep))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_27_presets_matching_tables_3_and_5() {
        let names = preset_names();
        assert_eq!(names.len(), 27);
        assert_eq!(names[0], "F01");
        assert_eq!(names[14], "NAVC03");
        assert_eq!(names[15], "F01a");
        assert_eq!(names[26], "NA03b");
        for n in &names {
            let c = preset(n).unwrap();
            c.validate().unwrap();
            assert_eq!(&c.name, n);
        }
    }

    #[test]
    fn presets_set_terminals_mutation_and_sensor() {
        let c = preset("NAVC03").unwrap();
        assert_eq!(c.gp.terminals, vec![Signal::R, Signal::P]);
        assert_eq!(c.gp.mutation_prob, 0.3);
        assert_eq!(c.servo.sensor.kind, SensorKind::Ideal);
        let c = preset("F01b").unwrap();
        assert_eq!(c.gp.terminals.len(), 5);
        assert_eq!(c.gp.mutation_prob, 0.1);
        assert_eq!(c.servo.sensor.kind, SensorKind::RealB);
        assert_eq!(
            preset("NA02a").unwrap().servo.sensor.kind,
            SensorKind::RealA
        );
        assert!(matches!(
            preset("NV01a"),
            Err(ConfigError::UnknownPreset { .. })
        ));
        assert!(matches!(
            preset("NA04"),
            Err(ConfigError::UnknownPreset { .. })
        ));
    }

    #[test]
    fn layers_override_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("c.toml");
        std::fs::write(
            &file,
            "[gp]\npopulation = 50\ngenerations = 7\n[servo.plant]\nstatic_friction = 2.5\n",
        )
        .unwrap();
        let c = RunConfig::load(
            Some("NA01"),
            Some(&file),
            &["gp.generations=3".into(), "servo.sensor.kind=real-b".into()],
        )
        .unwrap();
        assert_eq!(c.gp.population, 50);
        assert_eq!(c.gp.generations, 3);
        assert_eq!(c.gp.mutation_prob, 0.1);
        assert_eq!(c.servo.plant.static_friction, 2.5);
        assert_eq!(c.servo.sensor.kind, SensorKind::RealB);
    }

    #[test]
    fn bad_layers_name_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, "[gp]\npopulaton = 50\n").unwrap();
        let e = RunConfig::load(Some("NA02"), Some(&file), &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.toml") && e.contains("populaton") && e.contains("line 2"),
            "{e}"
        );

        std::fs::write(&file, "[gp]\npopulation = \"many\"\n").unwrap();
        let e = RunConfig::load(Some("NA02"), Some(&file), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("population") && e.contains("line 2"), "{e}");

        let e = RunConfig::load(Some("NA02"), None, &["gp.population=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("population"), "{e}");
        let e = RunConfig::load(Some("NA02"), None, &["gp.nope=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope"), "{e}");
        let e = RunConfig::load(Some("NA02"), None, &["population".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("KEY=VALUE"), "{e}");
    }

    #[test]
    fn overrides_from_preset_rebuild_the_configuration() {
        let sets = vec![
            "gp.population=300".to_string(),
            "servo.sensor.kind=real-b".into(),
            "gp.terminals=[\"R\",\"P\"]".into(),
        ];
        let c = RunConfig::load(Some("NA02"), None, &sets).unwrap();
        let found = overrides_from_preset(&c);
        assert_eq!(found.len(), 3, "{found:?}");
        assert_eq!(RunConfig::load(Some("NA02"), None, &found).unwrap(), c);
        assert!(overrides_from_preset(&preset("F01").unwrap()).is_empty());
    }

    #[test]
    fn a_file_name_contradicting_the_named_preset_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("na02.toml");
        std::fs::write(&file, preset("NA02").unwrap().to_toml()).unwrap();
        let e = RunConfig::load(Some("F01"), Some(&file), &[]).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("name = \"NA02\"") && text.contains("F01"),
            "{text}"
        );
        // Unnamed, the file's own preset is the base; named the same, it is accepted.
        let unnamed = RunConfig::load(None, Some(&file), &[]).unwrap();
        assert_eq!(unnamed, preset("NA02").unwrap());
        assert!(RunConfig::load(Some("NA02"), Some(&file), &[]).is_ok());
        // A file without a name lays over whatever is named.
        let plain = dir.path().join("plain.toml");
        std::fs::write(&plain, "[gp]\npopulation = 40\n").unwrap();
        let c = RunConfig::load(Some("F01"), Some(&plain), &[]).unwrap();
        assert_eq!((c.name.as_str(), c.gp.population), ("F01", 40));
        let c = RunConfig::load(None, Some(&plain), &[]).unwrap();
        assert_eq!(c.name, DEFAULT_PRESET);
    }

    #[test]
    fn setting_differences_name_each_key_both_ways() {
        let a = preset("NA02").unwrap();
        let mut b = a.clone();
        b.gp.population = 10;
        b.servo.trajectory.windows = Some(vec![[1.0, 2.0]]);
        let d = setting_differences(&a, &b);
        let keys: Vec<&str> = d.iter().map(|d| d.key.as_str()).collect();
        assert_eq!(keys, ["gp.population", "servo.trajectory.windows"]);
        assert_eq!(d[0].left.as_deref(), Some("1000"));
        assert_eq!(d[0].right.as_deref(), Some("10"));
        assert_eq!(d[1].left, None);
        assert_eq!(
            d[1].to_string(),
            "servo.trajectory.windows: (not set) / [[1.0, 2.0]]"
        );
        assert!(setting_differences(&a, &a).is_empty());
    }

    #[test]
    fn toml_round_trip() {
        let c = preset("F03a").unwrap();
        let back: RunConfig = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn repetition_seeds_are_stable_and_distinct() {
        assert_eq!(repetition_seed(1, "NA02", 0), repetition_seed(1, "NA02", 0));
        // The values themselves are fixed: experiments rerun with the same seeds.
        assert_eq!(repetition_seed(1, "NA02", 0), 0x13e7_49fd_acd8_d09d);
        assert_eq!(repetition_seed(7, "F01a", 3), 0x8335_9221_1aa6_a21a);
        let mut seen = std::collections::HashSet::new();
        for name in preset_names() {
            for rep in 0..100 {
                assert!(seen.insert(repetition_seed(7, &name, rep)));
            }
        }
    }
}
