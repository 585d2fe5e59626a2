//! Hostile input through the real `servogp` binary, one table row per case:
//! malformed, truncated, absurd, deeply nested or binary s-expressions; TOML
//! configurations with unknown keys, wrong types and out-of-range values;
//! truncated, corrupted, foreign and mismatched checkpoints; `.rs` files
//! outside the emitted subset; bad experiment requests. Every case must exit
//! with code 2, name the problem (and where) on stderr, not panic, and leave
//! every file in its directory exactly as it was (nothing overwritten,
//! nothing half-written). A last test sends a million-level tree through
//! every stage the command line has, which must not overflow any stack.

use crate::common::{servogp, servogp_ok};

use std::collections::BTreeMap;
use std::path::Path;

use codegen::Tree;
use gp::engine::{Engine, Evaluator, NoObserver};
use gp::runs::config::{RunConfig, repetition_seed};
use gp::runs::experiment::{Definition, Experiment};

/// One hostile case: files to create, the command, and what stderr must say.
struct Case {
    name: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    /// Extra preparation that needs more than fixed files (a real checkpoint, an experiment).
    setup: Option<fn(&Path)>,
    args: Vec<&'static str>,
    expect: Vec<&'static str>,
}

fn case(name: &'static str, args: &[&'static str], expect: &[&'static str]) -> Case {
    Case {
        name,
        files: Vec::new(),
        setup: None,
        args: args.to_vec(),
        expect: expect.to_vec(),
    }
}

impl Case {
    fn file(mut self, path: &'static str, bytes: impl Into<Vec<u8>>) -> Case {
        self.files.push((path, bytes.into()));
        self
    }
    fn setup(mut self, f: fn(&Path)) -> Case {
        self.setup = Some(f);
        self
    }
}

/// Every file under `dir` with its bytes, except an experiment's lock files
/// (empty, and meaningless when no process holds them: a process that
/// refuses a run has taken its lock to look at it).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.file_name() == Some(std::ffi::OsStr::new(gp::runs::lock::LOCKS_DIR)) {
                assert!(
                    std::fs::read_dir(&p)
                        .unwrap()
                        .all(|l| std::fs::metadata(l.unwrap().path()).unwrap().len() == 0),
                    "lock files are empty"
                );
            } else if p.is_dir() {
                stack.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().display().to_string();
                files.insert(name, std::fs::read(&p).unwrap());
            }
        }
    }
    files
}

const PREVIOUS: &[u8] = b"previous result\n";

/// A cheap pure fitness for building real engine snapshots without simulating.
struct SizeFitness;
impl Evaluator for SizeFitness {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        trees.iter().map(|t| t.len() as f64).collect()
    }
}

fn small(name: &str) -> RunConfig {
    RunConfig::load(
        Some(name),
        None,
        &["gp.population=20".into(), "gp.generations=5".into()],
    )
    .unwrap()
}

/// A valid checkpoint of `config` and `seed` after one generation.
fn checkpoint(config: &RunConfig, seed: u64) -> Vec<u8> {
    let mut engine = Engine::new(config.gp.clone(), seed).unwrap();
    engine.step(&SizeFitness, &mut NoObserver);
    gp::runs::checkpoint::encode(config, seed, &engine, 0.0).unwrap()
}

fn write(dir: &Path, path: &str, bytes: &[u8]) {
    let p = dir.join(path);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(p, bytes).unwrap();
}

fn good_checkpoint() -> Vec<u8> {
    checkpoint(&small("NA02"), 3)
}

/// The experiment directory `ex` of NA02 × 1 (what `EXPERIMENT` below asks for).
fn experiment(dir: &Path) -> Experiment {
    let definition = Definition {
        seed: 9,
        reps: 1,
        configs: vec![small("NA02")],
    };
    Experiment::open(&dir.join("ex"), definition).unwrap()
}

/// The experiment of [`experiment`], whose one run directory holds `ckpt`.
fn experiment_with_checkpoint(dir: &Path, ckpt: &[u8]) {
    let slot = experiment(dir).slots().remove(0);
    std::fs::create_dir_all(&slot.dir).unwrap();
    std::fs::write(slot.dir.join("checkpoint.ckpt"), ckpt).unwrap();
}

const EXPERIMENT: [&str; 11] = [
    "experiment",
    "--configs",
    "NA02",
    "--reps",
    "1",
    "--seed",
    "9",
    "--pop",
    "20",
    "--gens",
    "5",
];

fn with(base: &[&'static str], extra: &[&'static str]) -> Vec<&'static str> {
    base.iter().chain(extra).copied().collect()
}

fn deep_sexp(levels: usize, leaf: &str) -> Vec<u8> {
    let mut s = "(+ 1 ".repeat(levels);
    s.push_str(leaf);
    s.push_str(&")".repeat(levels));
    s.into_bytes()
}

/// A binary blob: not UTF-8 (0xff never is), with NULs and brackets.
fn garbage() -> Vec<u8> {
    let mut x: u32 = 0x1234_5678;
    (0..4096)
        .map(|i| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            if i == 0 { 0xff } else { x as u8 }
        })
        .collect()
}

const EVOLVE_BAD_CONFIG: [&str; 10] = [
    "evolve",
    "--config-file",
    "c.toml",
    "--out",
    "r",
    "--force",
    "--pop",
    "20",
    "--gens",
    "2",
];

/// A config-file case: `--force` over an earlier run, which must survive.
fn config_case(name: &'static str, toml: &'static str, expect: &[&'static str]) -> Case {
    case(name, &EVOLVE_BAD_CONFIG, expect)
        .file("c.toml", toml)
        .file("r/run.json", PREVIOUS)
        .file("r/best.sexp", PREVIOUS)
}

/// An s-expression case through `export`, whose earlier output must survive.
fn export_case(name: &'static str, sexp: &'static str, expect: &[&'static str]) -> Case {
    case(
        name,
        &["export", "--expr", sexp, "--name", "c", "-o", "out.rs"],
        expect,
    )
    .file("out.rs", PREVIOUS)
}

/// A `.rs` case: the file is read as an emitted module.
fn rs_case(name: &'static str, text: impl Into<Vec<u8>>, expect: &[&'static str]) -> Case {
    case(name, &["diff", "m.rs", "P"], expect).file("m.rs", text)
}

/// An emitted module for `(I (- R P) (S (U (* 3 V))) (/ C 2))`, as the export command writes it.
fn emitted() -> String {
    let dir = tempfile::tempdir().unwrap();
    servogp_ok(
        &[
            "export",
            "--expr",
            "(I (- R P) (S (U (* 3 V))) (/ C 2))",
            "--name",
            "t",
            "-o",
            "t.rs",
        ],
        dir.path(),
    );
    std::fs::read_to_string(dir.path().join("t.rs")).unwrap()
}

fn cases() -> Vec<Case> {
    let module = emitted();
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    let mut c = vec![
        // S-expressions on the command line.
        case(
            "unclosed",
            &["eval", "--expr", "(+ P"],
            &[
                "--expr",
                "line 1, column 5",
                "`(` opened at line 1, column 1 is not closed",
            ],
        ),
        case(
            "extra close",
            &["eval", "--expr", "(+ P 1))"],
            &["column 8", "unexpected text after the end"],
        ),
        case(
            "unknown symbol",
            &["eval", "--expr", "(+ P (foo V))"],
            &["column 7", "unknown symbol `foo`"],
        ),
        case(
            "binary arity",
            &["eval", "--expr", "(+ P)"],
            &["column 1", "`+` takes 2 arguments, found 1"],
        ),
        case(
            "unary arity",
            &["simplify", "--expr", "(S P P)"],
            &["`S` takes 1 argument, found 2"],
        ),
        case(
            "delay without argument",
            &["eval", "--expr", "(U)"],
            &["`U` takes 1 argument, found 0"],
        ),
        case(
            "if arity",
            &["eval", "--expr", "(I P 1)"],
            &["`I` takes 3 arguments, found 2"],
        ),
        case(
            "overflowing literal",
            &["eval", "--expr", "(* P 1e400)"],
            &["column 6", "`1e400` is not a finite decimal"],
        ),
        case(
            "negative overflowing literal",
            &["simplify", "--expr=-1e400"],
            &["`-1e400` is not a finite decimal"],
        ),
        case(
            "underflowing literal",
            &["eval", "--expr", "(+ P 1e-400)"],
            &["`1e-400`", "would round to 0"],
        ),
        case(
            "nan literal",
            &["eval", "--expr", "nan"],
            &["unknown symbol `nan`"],
        ),
        case(
            "hex literal",
            &["eval", "--expr", "0x10"],
            &["`0x10` is not a finite decimal"],
        ),
        case(
            "empty",
            &["eval", "--expr", ""],
            &["--expr", "empty expression"],
        ),
        case(
            "blank",
            &["eval", "--expr", " \n\t "],
            &["line 2", "empty expression"],
        ),
        case(
            "empty list",
            &["eval", "--expr", "()"],
            &["expected an operator after `(`, found `)`"],
        ),
        case(
            "terminal in parentheses",
            &["eval", "--expr", "(P)"],
            &["`P` is a terminal"],
        ),
        case(
            "bare operator",
            &["eval", "--expr", "+"],
            &["operator `+` must be applied"],
        ),
        case(
            "error on a later line",
            &["eval", "--expr", "(+ P\n   (* V\n  bogus))"],
            &["line 3, column 3", "unknown symbol `bogus`"],
        ),
        export_case(
            "export of a truncated tree",
            "(- (* 600 (- R P)) (* 40",
            &["not closed"],
        ),
        export_case(
            "export of an unknown symbol",
            "(- R Q)",
            &["unknown symbol `Q`"],
        ),
        // S-expressions in files.
        case(
            "empty file",
            &["eval", "--expr-file", "e.sexp"],
            &["e.sexp", "empty expression"],
        )
        .file("e.sexp", ""),
        case(
            "binary garbage",
            &["simplify", "--expr-file", "g.sexp"],
            &["g.sexp", "not UTF-8", "at offset 0"],
        )
        .file("g.sexp", garbage()),
        case(
            "missing file",
            &["eval", "--expr-file", "none.sexp"],
            &["cannot read none.sexp"],
        ),
        case(
            "truncated million-level file",
            &["eval", "--expr-file", "d.sexp"],
            &["d.sexp", "is not closed"],
        )
        .file("d.sexp", {
            let mut d = deep_sexp(1_000_000, "P");
            d.truncate(d.len() - 10);
            d
        }),
        case(
            "unknown symbol a million levels down",
            &[
                "export",
                "--expr-file",
                "d.sexp",
                "--name",
                "c",
                "-o",
                "out.rs",
            ],
            &["d.sexp", "line 1, column 5000001", "unknown symbol `Q`"],
        )
        .file("d.sexp", deep_sexp(1_000_000, "Q"))
        .file("out.rs", PREVIOUS),
        case(
            "diff of garbage",
            &["diff", "g.sexp", "P"],
            &["g.sexp", "UTF-8"],
        )
        .file("g.sexp", garbage()),
        // Configuration files.
        config_case(
            "unknown key",
            "[gp]\npopulaton = 50\n",
            &["c.toml", "line 2", "unknown field `populaton`"],
        ),
        config_case(
            "unknown section",
            "[servo.motor]\nx = 1\n",
            &["c.toml", "line 1", "unknown field `motor`"],
        ),
        config_case(
            "wrong type",
            "[gp]\npopulation = \"many\"\n",
            &["c.toml", "line 2", "population"],
        ),
        config_case(
            "negative count",
            "[gp]\ngenerations = -5\n",
            &["c.toml", "line 2", "expected usize"],
        ),
        config_case(
            "not TOML",
            "[gp\npopulation = 3\n",
            &["c.toml", "line 1", "expected `]`"],
        ),
        config_case(
            "overflowing float",
            "[servo.plant]\ninertia = 1e400\n",
            &["c.toml", "line 2", "overflowed"],
        ),
        config_case(
            "no substeps",
            "[servo.clock]\nsubsteps = 0\n",
            &["servo.clock.substeps must be at least 1"],
        ),
        config_case(
            "zero control period",
            "[servo.clock]\ncontrol_period = 0.0\n",
            &["servo.clock.control_period must be finite and greater than 0"],
        ),
        config_case(
            "negative control period",
            "[servo.clock]\ncontrol_period = -0.001\n",
            &["servo.clock.control_period", "got -0.001"],
        ),
        config_case(
            "unrepresentable substep",
            "[servo.clock]\ncontrol_period = 1e-300\nsubsteps = 1000000000\n",
            &["control_period / servo.clock.substeps must be a positive normal number"],
        ),
        config_case(
            "zero inertia",
            "[servo.plant]\ninertia = 0.0\n",
            &["servo.plant.inertia must be finite and greater than 0"],
        ),
        config_case(
            "negative inertia",
            "[servo.plant]\ninertia = -2.0\n",
            &["servo.plant.inertia", "got -2"],
        ),
        config_case(
            "zero stick band",
            "[servo.plant]\nstick_band = 0.0\n",
            &["servo.plant.stick_band must be finite and greater than 0"],
        ),
        config_case(
            "infinite friction",
            "[servo.plant]\nstatic_friction = inf\n",
            &["servo.plant.static_friction must be finite"],
        ),
        config_case(
            "inverted control range",
            "[servo.plant]\ncontrol_min = 10.0\ncontrol_max = -10.0\n",
            &["servo.plant.control_min must be less than servo.plant.control_max"],
        ),
        case(
            "population of one",
            &["evolve", "--config-file", "c.toml", "--out", "r", "--force"],
            &["gp.population", "at least 2"],
        )
        .file("c.toml", "[gp]\npopulation = 1\ntournament_size = 1\n")
        .file("r/run.json", PREVIOUS),
        config_case(
            "tournament larger than the population",
            "[gp]\ntournament_size = 21\n",
            &["tournament", "21", "20"],
        ),
        config_case(
            "negative probability",
            "[gp]\nmutation_prob = -0.1\n",
            &["gp.mutation_prob must be finite and non-negative, got -0.1"],
        ),
        config_case(
            "NaN probability",
            "[gp]\ncrossover_prob = nan\n",
            &["gp.crossover_prob", "NaN"],
        ),
        config_case(
            "all probabilities zero",
            "[gp]\nmutation_prob = 0.0\ncrossover_prob = 0.0\nreproduction_prob = 0.0\n",
            &["are all zero"],
        ),
        config_case(
            "unknown terminal",
            "[gp]\nterminals = [\"R\", \"X\"]\n",
            &["c.toml", "line 2", "unknown variant `X`"],
        ),
        config_case(
            "unknown sensor",
            "[servo.sensor]\nkind = \"psychic\"\n",
            &["c.toml", "unknown variant `psychic`"],
        ),
        config_case(
            "non-finite trajectory slope",
            "[servo.trajectory]\nslope = nan\n",
            &["servo.trajectory.slope must be finite"],
        ),
        config_case(
            "negative penalty",
            "[servo.fitness]\npenalty = -1.0\n",
            &["servo.fitness.penalty must be finite and at least 0"],
        ),
        case(
            "override out of range",
            &[
                "evolve",
                "--set",
                "gp.population=1",
                "--out",
                "r",
                "--force",
            ],
            &["population"],
        )
        .file("r/run.json", PREVIOUS),
        case(
            "override of an unknown key",
            &["evolve", "--set", "gp.nope=1", "--out", "r"],
            &["override `gp.nope=1`", "nope"],
        ),
        case(
            "unknown preset",
            &["evolve", "--config", "NA09", "--out", "r"],
            &["unknown configuration `NA09`"],
        ),
        case(
            "trajectory file with a bad row",
            &["eval", "--expr", "P", "--trajectory", "t.csv"],
            &["t.csv:3", "got `0.5,abc`"],
        )
        .file("t.csv", "t,p\n0,0\n0.5,abc\n"),
        // Checkpoints.
        case(
            "truncated checkpoint",
            &["evolve", "--resume", "r"],
            &["r/checkpoint.ckpt", "truncated"],
        )
        .setup(|d| {
            let c = good_checkpoint();
            write(d, "r/checkpoint.ckpt", &c[..c.len() - 40]);
        }),
        case(
            "corrupted checkpoint",
            &["evolve", "--resume", "r"],
            &["r/checkpoint.ckpt", "checksum mismatch", "corrupted"],
        )
        .setup(|d| {
            let mut c = good_checkpoint();
            let i = c.len() / 2;
            c[i] ^= 0x04;
            write(d, "r/checkpoint.ckpt", &c);
        }),
        case(
            "checkpoint from another version",
            &["evolve", "--resume", "r"],
            &["r/checkpoint.ckpt", "format version 99 is not supported"],
        )
        .setup(|d| {
            let c = String::from_utf8(good_checkpoint()).unwrap();
            let c = c.replacen("servogp-checkpoint 1 ", "servogp-checkpoint 99 ", 1);
            write(d, "r/checkpoint.ckpt", c.as_bytes());
        }),
        case(
            "empty checkpoint",
            &["evolve", "--resume", "r"],
            &["r/checkpoint.ckpt", "not a servogp checkpoint"],
        )
        .file("r/checkpoint.ckpt", ""),
        case(
            "garbage checkpoint",
            &["evolve", "--resume", "r"],
            &["r/checkpoint.ckpt", "not a servogp checkpoint"],
        )
        .file("r/checkpoint.ckpt", garbage()),
        case(
            "checkpoint with a consistent header over a bad payload",
            &["evolve", "--resume", "r"],
            &["r/checkpoint.ckpt", "invalid contents"],
        )
        .setup(|d| {
            let body = br#"{"tool":"servogp","seed":1}"#;
            let mut c = format!(
                "servogp-checkpoint 1 {} {:016x}\n",
                body.len(),
                codegen::hash::fnv1a64(body)
            )
            .into_bytes();
            c.extend_from_slice(body);
            write(d, "r/checkpoint.ckpt", &c);
        }),
        case(
            "resume without checkpoint",
            &["evolve", "--resume", "r"],
            &["r has no checkpoint"],
        )
        .file("r/notes.txt", PREVIOUS),
        case(
            "resume a directory that does not exist",
            &["evolve", "--resume", "nothere"],
            &["nothere: no such directory"],
        ),
        case(
            "continue a directory that does not exist",
            &["evolve", "--resume", "nothere", "--gens", "9"],
            &["nothere: no such directory"],
        ),
        case(
            "resume a file",
            &["evolve", "--resume", "notes.txt"],
            &["notes.txt is a file, not a run directory"],
        )
        .file("notes.txt", PREVIOUS),
        // Each grid names its own flag, once.
        case(
            "sensitivity with one point",
            &["sensitivity", "--expr", "R", "--out", "s", "--points", "1"],
            &["error: --points: need 2 to 10001 points, got 1"],
        ),
        case(
            "sensitivity over a reversed range",
            &[
                "sensitivity",
                "--expr",
                "R",
                "--out",
                "s",
                "--range",
                "10:0.1",
            ],
            &["error: --range: need 0 < FROM < TO"],
        ),
        case(
            "sensitivity over a reversed zoom",
            &["sensitivity", "--expr", "R", "--out", "s", "--zoom", "2:1"],
            &["error: --zoom: need 0 < FROM < TO"],
        ),
        case(
            "compare with one slope point",
            &["compare", "x", "--out", "c", "--slope-points", "1"],
            &["error: --slope-points: need 2 to 10001 points"],
        ),
        // A command given no controller names every way to give one.
        case(
            "eval without a controller",
            &["eval"],
            &["--expr <SEXP>|--expr-file <FILE>|--run <DIR>"],
        ),
        case(
            "simplify without a controller",
            &["simplify"],
            &["--expr <SEXP>|--expr-file <FILE>|--run <DIR>"],
        ),
        case(
            "export without a controller",
            &["export", "--name", "x", "-o", "x.rs"],
            &["--expr <SEXP>|--expr-file <FILE>|--run <DIR>"],
        ),
        case(
            "eval with two controllers",
            &["eval", "--expr", "R", "--run", "r"],
            &["cannot be used with"],
        ),
        case(
            "checkpoint of another configuration",
            &with(&EXPERIMENT, &["--out", "ex"]),
            &[
                "checkpoint.ckpt",
                "written for another configuration (NAV01)",
            ],
        )
        .setup(|d| {
            let seed = repetition_seed(9, "NA02", 0);
            experiment_with_checkpoint(d, &checkpoint(&small("NAV01"), seed));
        }),
        case(
            "checkpoint of another seed",
            &with(&EXPERIMENT, &["--out", "ex"]),
            &["checkpoint.ckpt", "written for seed 4"],
        )
        .setup(|d| experiment_with_checkpoint(d, &checkpoint(&small("NA02"), 4))),
        // Comparisons.
        case(
            "compare a directory that holds no experiment",
            &["compare", "nothere", "--out", "cmp"],
            &["nothere"],
        ),
        case(
            "compare experiments without a finished run",
            &["compare", "ex", "--out", "cmp"],
            &["none of the experiments has a finished run"],
        )
        .setup(|d| {
            experiment(d);
        }),
        case(
            "compare with a variant name unfit for files",
            &["compare", "ex", "--names", "a b", "--out", "cmp"],
            &["variant name \"a b\"", "--names"],
        )
        .setup(|d| {
            experiment(d);
        }),
        case(
            "compare with one name for two directories",
            &["compare", "ex", "ex", "--names", "a", "--out", "cmp"],
            &["--names: 1 names for 2 directories"],
        ),
        case(
            "compare one directory twice under one name",
            &["compare", "ex", "ex", "--out", "cmp"],
            &["two variants are named \"ex\"", "--names"],
        )
        .setup(|d| {
            experiment(d);
        }),
        case(
            "compare on a reversed slope range",
            &["compare", "ex", "--slopes", "10:1", "--out", "cmp"],
            &["--slopes", "0 < FROM < TO"],
        )
        .setup(|d| {
            experiment(d);
        }),
        case(
            "compare a truncated run record",
            &["compare", "ex", "--out", "cmp"],
            &["NA02-r000"],
        )
        .setup(|d| {
            let slot = experiment(d).slots().remove(0);
            std::fs::create_dir_all(&slot.dir).unwrap();
            std::fs::write(slot.dir.join("run.json"), b"{\"tool\": \"servogp").unwrap();
        }),
        // Experiments.
        case(
            "experiment directory of another experiment",
            &with(
                &EXPERIMENT[..3],
                &["--reps", "2", "--seed", "9", "--out", "ex"],
            ),
            &[
                "ex/experiment.json",
                "there / requested: gp.generations: 5 / 500; gp.population: 20 / 1000",
            ],
        )
        .setup(|d| {
            experiment(d);
        }),
        case(
            "shard out of range",
            &with(&EXPERIMENT, &["--out", "ex", "--shard", "3/3"]),
            &["--shard \"3/3\"", "0 ≤ K < N"],
        ),
        case(
            "index out of range",
            &with(&EXPERIMENT, &["--out", "ex", "--only-index", "1"]),
            &["--only-index 1 is out of range", "1 runs"],
        )
        .setup(|d| {
            experiment(d);
        }),
        case(
            "configuration given twice",
            &[
                "experiment",
                "--configs",
                "NA02,NA02",
                "--reps",
                "1",
                "--out",
                "ex",
            ],
            &["NA02 appears twice"],
        ),
        case(
            "zero repetitions",
            &[
                "experiment",
                "--configs",
                "NA02",
                "--reps",
                "0",
                "--out",
                "ex",
            ],
            &["--reps must be at least 1"],
        ),
        // `.rs` files.
        rs_case(
            "module nested a million brackets deep",
            {
                let mut s = "fn f() -> f64 { ".to_string();
                s.push_str(&"(".repeat(1_000_000));
                s.push_str("1.0");
                s.push_str(&")".repeat(1_000_000));
                s.push_str(" }\n");
                s
            },
            &["m.rs", "line 1", "nesting deeper than 16 brackets"],
        ),
        rs_case(
            "module with a million unary minus signs",
            format!("fn f() -> f64 {{ {}1.0 }}\n", "-".repeat(1_000_000)),
            &["m.rs", "line 1", "a run of more than 128 tokens"],
        ),
        rs_case(
            "not Rust",
            "pub const NAME: &str = \"x\";\nfn (\n",
            &["m.rs", "line 2", "not valid Rust"],
        ),
        rs_case("binary .rs", garbage(), &["m.rs", "UTF-8"]),
        rs_case("empty .rs", "", &["m.rs", "missing"]),
        rs_case(
            "foreign function",
            "fn f() -> f64 {\n    1.0\n}\n",
            &[
                "m.rs",
                "line 1",
                "function `f` is outside the emitted subset",
            ],
        ),
        rs_case(
            "emitted module with an extra item",
            format!("{module}\nfn extra() {{}}\n"),
            &["m.rs", "`extra`", "outside the emitted subset"],
        ),
        rs_case(
            "emitted module with a loop in step",
            module.replacen("let c = self.c;", "let c = self.c;\n        loop {}", 1),
            &["m.rs", "outside the emitted subset"],
        ),
        rs_case(
            "emitted module reusing a value",
            module.replacen("{ sin_4 } else { mul_9 }", "{ sin_4 } else { sin_4 }", 1),
            &["m.rs", "`sin_4` is used a second time"],
        ),
        rs_case(
            "emitted module calling something else",
            module.replacen("sin(delay_5)", "cos(delay_5)", 1),
            &["m.rs", "cos"],
        ),
        case(
            "export from a missing run directory",
            &["export", "--run", "nowhere", "--name", "c", "-o", "out.rs"],
            &["--run nowhere", "not a run directory"],
        )
        .file("out.rs", PREVIOUS),
        case(
            "run directory with a foreign run.json",
            &["diff", "r", "P"],
            &["r/run.json", "missing field"],
        )
        .file("r/run.json", "{\"x\": 1}\n"),
    ];
    // The line of the loop in the emitted module, so the message's location is checked too.
    let loop_line = module
        .lines()
        .position(|l| l.contains("let c = self.c;"))
        .unwrap()
        + 2;
    let loop_case = c
        .iter_mut()
        .find(|k| k.name == "emitted module with a loop in step")
        .unwrap();
    loop_case.expect.push(leak(format!("line {loop_line}")));
    c
}

#[test]
fn hostile_inputs_are_clear_errors_with_exit_code_2() {
    let cases = cases();
    assert!(cases.len() >= 40, "only {} cases", cases.len());
    eprintln!("{} hostile cases", cases.len());
    let mut failures = Vec::new();
    for case in &cases {
        let dir = tempfile::tempdir().unwrap();
        for (path, bytes) in &case.files {
            write(dir.path(), path, bytes);
        }
        if let Some(f) = case.setup {
            f(dir.path());
        }
        let before = snapshot(dir.path());
        let out = servogp(&case.args, dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        let mut problems = Vec::new();
        if out.status.code() != Some(2) {
            problems.push(format!("exit status {:?}", out.status));
        }
        if stderr.contains("panicked") || stderr.contains("overflowed its stack") {
            problems.push("panicked".to_string());
        }
        for want in &case.expect {
            if !stderr.contains(want) {
                problems.push(format!("stderr lacks {want:?}"));
            }
        }
        if snapshot(dir.path()) != before {
            problems.push("files in the directory changed".to_string());
        }
        if !problems.is_empty() {
            let shown: String = stderr.chars().take(400).collect();
            failures.push(format!(
                "{}: {}\n    stderr: {shown}",
                case.name,
                problems.join("; ")
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// A tree nested a million levels deep goes through the parser, the
/// simplifier, the interpreter, the emitter and the `.rs` reader without
/// overflowing a stack, and every form agrees on what it is.
#[test]
fn a_million_levels_pass_every_stage() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A chain of delays keeps its depth through simplification (a sum would
    // fold), and the sine keeps it in the nonlinear part, so every stage sees it.
    let deep = |levels: usize| {
        format!(
            "(+ (S {}(* 3 V){}) P)",
            "(U ".repeat(levels),
            ")".repeat(levels)
        )
    };
    let levels = 1_000_000;
    write(d, "deep.sexp", deep(levels).as_bytes());
    // Reading the module back parses each statement of `step` with syn, tens
    // of microseconds apiece: a tenth of the depth keeps the test short
    // (`export.rs` exports a million levels, under a memory limit).
    write(d, "deep-export.sexp", deep(levels / 10).as_bytes());
    // Ten control cycles: the stages are what is tested, not the servo.
    write(d, "short.csv", b"t,p\n0,0\n0.01,0.001\n");
    let ok = |args: &[&str]| String::from_utf8(servogp_ok(args, d).stdout).unwrap();
    let raw: serde_json::Value = serde_json::from_str(&ok(&[
        "eval",
        "--raw",
        "--json",
        "--trajectory",
        "short.csv",
        "--expr-file",
        "deep.sexp",
    ]))
    .unwrap();
    assert_eq!(raw["nodes"], levels + 6);
    assert_eq!(raw["depth"], levels + 4);
    let simplified: serde_json::Value = serde_json::from_str(&ok(&[
        "eval",
        "--json",
        "--trajectory",
        "short.csv",
        "--expr-file",
        "deep.sexp",
    ]))
    .unwrap();
    assert!(
        simplified["j"].as_f64().is_some_and(f64::is_finite),
        "{simplified}"
    );
    let canon: serde_json::Value =
        serde_json::from_str(&ok(&["simplify", "--json", "--expr-file", "deep.sexp"])).unwrap();
    assert!(
        canon.to_string().len() > 1_000_000,
        "the canonical form stays deep"
    );
    ok(&[
        "export",
        "--expr-file",
        "deep-export.sexp",
        "--name",
        "deep",
        "-o",
        "deep.rs",
    ]);
    // The emitted module reads back to the same canonical form.
    let diff = ok(&[
        "diff",
        "--json",
        "--trajectory",
        "short.csv",
        "deep.rs",
        "deep-export.sexp",
    ]);
    let diff: serde_json::Value = serde_json::from_str(&diff).unwrap();
    assert_eq!(diff["equal"], true);
}
