//! The options of the commands that look at one controller (`track`,
//! `sensitivity`, `tree`, `explain`; `eval`, `simplify` and `export` take
//! the run and its front member too): where the controller comes from (an
//! expression, a file, a run's champion or a member of its Pareto front),
//! the servo it runs on, the PID it is set beside, and the folder its
//! figures go to.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use codegen::Tree;
use gp::runs::config::{RunConfig, overrides_from_preset};
use gp::runs::pareto::{self, ParetoMember, Pick};
use gp::runs::run::{BestRecord, RunRecord};
use gp::sim::Scenario;

use gp::sim::pid::{PAPER_TS, default_sweep_best, default_sweep_len};

use super::progress::StepProgress;
use super::servo_args::{ServoArgs, flag_overrides};

/// Where the controller comes from, and which member of a run's Pareto front.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub member: MemberArgs,
}

/// Where the controller comes from: exactly one of the three. (A group of
/// its own: clap leaves a group empty when its struct flattens another.)
#[derive(Debug, Args)]
#[group(required = true, multiple = false)]
pub struct SourceArgs {
    /// The controller as an s-expression, e.g. "(- (* 600 (- R P)) (* 40 V))".
    #[arg(long, value_name = "SEXP")]
    pub expr: Option<String>,
    /// Read the controller from FILE: an s-expression, or an emitted `.rs` module
    /// (for trees too long for a command line).
    #[arg(long, value_name = "FILE")]
    pub expr_file: Option<PathBuf>,
    /// A run directory: its best of run (or, with --pareto or --max-nodes, a
    /// member of its Pareto front), on its own servo settings unless
    /// --config or --config-file says otherwise.
    #[arg(long, value_name = "DIR")]
    pub run: Option<PathBuf>,
}

/// Which member of a run's Pareto front (`pareto.json`, written when the
/// run had `gp.hall_of_fame = true`) to take instead of its best of run.
/// (Negative numbers are read as values, so clap refuses them by the flag's name.)
#[derive(Debug, Args, Default)]
pub struct MemberArgs {
    /// With --run: member N of the run's Pareto front, 0 = the simplest
    /// (`servogp pareto --run DIR` lists them).
    #[arg(
        long,
        value_name = "N",
        requires = "run",
        conflicts_with = "max_nodes",
        allow_negative_numbers = true
    )]
    pub pareto: Option<usize>,
    /// With --run: the member of the run's Pareto front with the lowest J
    /// among those of at most K simplified nodes.
    #[arg(
        long,
        value_name = "K",
        requires = "run",
        allow_negative_numbers = true
    )]
    pub max_nodes: Option<usize>,
}

impl MemberArgs {
    /// The member asked for, with the flag as written for messages.
    fn pick(&self) -> Option<(Pick, String)> {
        match (self.pareto, self.max_nodes) {
            (Some(n), _) => Some((Pick::Member(n), format!("--pareto {n}"))),
            (None, Some(k)) => Some((Pick::MaxNodes(k), format!("--max-nodes {k}"))),
            (None, None) => None,
        }
    }

    /// Refuses --pareto and --max-nodes when the controller is no run's:
    /// clap's `requires = "run"` is not checked once --expr or --expr-file,
    /// which exclude --run, is given.
    pub fn only_with_run(&self) -> anyhow::Result<()> {
        match self.pick() {
            Some((_, flag)) => anyhow::bail!(
                "{flag} picks a member of a run's Pareto front: give the run with --run DIR, \
                 not --expr or --expr-file"
            ),
            None => Ok(()),
        }
    }
}

/// A controller and, when it came from a run, that run's record.
pub struct Chosen {
    pub tree: Tree,
    /// Where it came from, for reports: the expression's source or the run.
    pub label: String,
    /// The run's record; for a member of its front, with that member in
    /// place of the champion ([`record_with_member`]).
    pub run: Option<RunRecord>,
}

impl ControllerArgs {
    /// Reads the controller; errors name the flag, the file or the run.
    pub fn load(&self) -> anyhow::Result<Chosen> {
        let source = &self.source;
        load_controller(
            source.expr.as_deref(),
            source.expr_file.as_deref(),
            source.run.as_deref(),
            &self.member,
        )
    }
}

/// The controller of `--expr`, `--expr-file` or `--run` (with `member`
/// choosing from the run's front), for the commands that spell those flags
/// themselves; errors name the flag, the file or the run.
pub fn load_controller(
    expr: Option<&str>,
    expr_file: Option<&Path>,
    run: Option<&Path>,
    member: &MemberArgs,
) -> anyhow::Result<Chosen> {
    if let Some(dir) = run {
        return load_run(dir, member);
    }
    member.only_with_run()?;
    let tree = super::load::expr_or_file(expr, expr_file)?;
    let label = match expr_file {
        Some(path) => path.display().to_string(),
        None => "--expr".to_string(),
    };
    Ok(Chosen {
        tree,
        label,
        run: None,
    })
}

/// The run in `dir`: its champion, or the member of its front `member`
/// asks for; errors name --run, --pareto or --max-nodes and the file.
pub fn load_run(dir: &Path, member: &MemberArgs) -> anyhow::Result<Chosen> {
    anyhow::ensure!(
        dir.is_dir(),
        "--run: {} is not a run directory",
        dir.display()
    );
    let run = gp::runs::run::read_run(dir)
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("--run {}", dir.display()))?;
    let Some((pick, flag)) = member.pick() else {
        let tree = codegen::parse(&run.best.expr)
            .with_context(|| format!("--run {}: best.expr", dir.display()))?;
        return Ok(Chosen {
            tree,
            label: format!(
                "{} (run {} seed {}, generation {})",
                dir.display(),
                run.config.name,
                run.seed,
                run.best.generation
            ),
            run: Some(run),
        });
    };
    let members = read_front_of(dir, &run, &flag)?;
    let path = pareto::front_path(dir);
    let chosen = pareto::select(&members, pick)
        .map_err(|e| anyhow::anyhow!("{flag}: {}: {e}", path.display()))?;
    let tree = chosen
        .tree()
        .with_context(|| format!("{flag}: {}: member {}", path.display(), chosen.index))?;
    Ok(Chosen {
        label: format!(
            "{} (run {} seed {}, Pareto member {}: {} nodes, generation {})",
            dir.display(),
            run.config.name,
            run.seed,
            chosen.index,
            chosen.complexity,
            chosen.generation
        ),
        run: Some(record_with_member(&run, chosen, &tree)),
        tree,
    })
}

/// The Pareto front of the run in `dir` whose record is `run`; errors start
/// with `flag` and name the file (a missing one says whether the run kept a
/// hall of fame at all).
pub fn read_front_of(dir: &Path, run: &RunRecord, flag: &str) -> anyhow::Result<Vec<ParetoMember>> {
    let path = pareto::front_path(dir);
    if run.config.gp.hall_of_fame && !path.exists() {
        anyhow::bail!(
            "{flag}: {} is missing, although the run kept a hall of fame \
             (gp.hall_of_fame = true): it was removed, or the run stopped while writing it",
            path.display()
        );
    }
    pareto::read_front(dir).map_err(|e| anyhow::anyhow!("{flag}: {e}"))
}

/// The run's record with `member` in place of its champion: what every
/// command that reads a run's champion (its label, an export's provenance,
/// a manifest entry) reads instead. `tree` is the member's parsed tree.
fn record_with_member(record: &RunRecord, member: &ParetoMember, tree: &Tree) -> RunRecord {
    RunRecord {
        best: BestRecord {
            expr: member.expr.clone(),
            j: member.j,
            mse: member.mse,
            zero_crossings: member.zero_crossings,
            direction_changes: member.direction_changes,
            generation: member.generation,
            size: member.size,
            depth: tree.depth(),
        },
        ..record.clone()
    }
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
        super::output::warn_pointless(&config.servo);
        Ok(config)
    }

    /// The scenario to simulate `chosen` on (see [`ServoArgs::run_config_for`]).
    pub fn scenario_for(&self, chosen: &Chosen) -> anyhow::Result<Scenario> {
        let config = self.run_config_for(chosen)?;
        Scenario::new(&config.servo).context("cannot set up the simulation")
    }

    /// The training scenarios of `chosen` (the trajectory, then any extra
    /// ones), whose mean J is the fitness (see [`ServoArgs::run_config_for`]).
    pub fn training_for(&self, chosen: &Chosen) -> anyhow::Result<Vec<Scenario>> {
        let config = self.run_config_for(chosen)?;
        Scenario::training(&config.servo).context("cannot set up the simulation")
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

/// `--pid-ts`: a settling time in seconds, or `best` for the best of the
/// PID sweep (docs/model.md §7). Without it every command sets the PID at
/// the paper's t_s = 0.57 s beside a controller, the PID of Tables 4 and 5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PidTs {
    Seconds(f64),
    Best,
}

impl std::str::FromStr for PidTs {
    type Err = String;

    fn from_str(text: &str) -> Result<PidTs, String> {
        if text == "best" {
            return Ok(PidTs::Best);
        }
        match text.parse::<f64>() {
            Ok(ts) if ts > 0.0 && ts.is_finite() => Ok(PidTs::Seconds(ts)),
            _ => Err(format!(
                "`{text}` is neither a positive number of seconds nor `best` (the PID sweep's best)"
            )),
        }
    }
}

/// The help of every `--pid-ts`, written once.
pub const PID_TS_HELP: &str = "The PID's settling time: SECONDS, or `best` for the best of the \
     PID sweep (t_s from 0.05 to 3 s) on the same servo and sensor, on the configuration's own \
     trajectory [default: the paper's 0.57 s, the PID of Tables 4 and 5]";

/// The PID set beside a controller, and why that one.
pub struct PidChoice {
    pub ts: f64,
    /// Whether it came from the sweep (`--pid-ts best`).
    pub swept: bool,
    /// Whether it is the default (no `--pid-ts`).
    pub default: bool,
}

impl PidChoice {
    /// Why this t_s, for reports: "the default", "--pid-ts", "the sweep's best".
    pub fn why(&self) -> &'static str {
        match (self.default, self.swept) {
            (true, _) => "the default: the paper's t_s, as in Tables 4 and 5",
            (false, true) => "--pid-ts best: the sweep's best on this servo and sensor",
            (false, false) => "--pid-ts",
        }
    }

    /// The choice as JSON: `ts`, `from_sweep`, `default` and `why`.
    pub fn json(&self) -> serde_json::Value {
        self.json_with(serde_json::json!({}))
    }

    /// [`PidChoice::json`] with the fields of the object `extra` added (gains, J).
    pub fn json_with(&self, extra: serde_json::Value) -> serde_json::Value {
        let value = serde_json::json!({
            "ts": self.ts,
            "from_sweep": self.swept,
            "default": self.default,
            "why": self.why(),
        });
        super::output::with_keys(value, extra)
    }
}

/// The PID of `--pid-ts` (`given`): the paper's t_s when not given, the
/// given seconds, or the best of the default sweep on the servo of `servo`
/// and `chosen` (the configuration's own trajectory: the PID is tuned where
/// the controller was evolved).
pub fn pid_choice(
    given: Option<PidTs>,
    servo: &ServoArgs,
    chosen: &Chosen,
) -> anyhow::Result<PidChoice> {
    let ts = match given {
        None => {
            return Ok(PidChoice {
                ts: PAPER_TS,
                swept: false,
                default: true,
            });
        }
        Some(PidTs::Seconds(ts)) => {
            return Ok(PidChoice {
                ts,
                swept: false,
                default: false,
            });
        }
        Some(PidTs::Best) => {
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
            best.ts
        }
    };
    Ok(PidChoice {
        ts,
        swept: true,
        default: false,
    })
}
