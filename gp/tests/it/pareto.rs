//! A run's hall of fame on disk (`pareto.json`, `pareto.csv`), the choice
//! of a member by `--pareto N` and `--max-nodes K` in the commands that read
//! a run, and the `servogp pareto` table and figure.
//!
//! The fronts are written by hand through the library's writer into the
//! directory of a tiny real run, from trees scored by that run's own
//! evaluator, so they are fronts the engine could have kept.

use std::path::Path;

use codegen::Tree;
use serde_json::Value;

use gp::engine::{Evaluator, HallOfFame};
use gp::eval::{Backend, SimEvaluator};
use gp::runs::pareto::{PARETO_CSV, PARETO_JSON, ParetoMember, read_front, write_front};
use gp::runs::run::read_run;
use gp::sim::Scenario;

use crate::common::{csv_rows, servogp, servogp_json, servogp_ok, svg_classes};

/// Candidates, simplest first: a P controller (J 8.0e-2, 3 nodes), a PD
/// (8.5e-5, 12 nodes), the PID of t_s = 0.57 s as a tree (3.4e-14, 21
/// simplified nodes), and a PD of the same size as the first PD but
/// penalized, which the front drops.
const CANDIDATES: [&str; 4] = [
    "(- R P)",
    "(+ (* 600 (- R P)) (* 40000 (- (U P) P)))",
    "(+ C (+ (* 664.819944598338 (- (- R P) (U (- R P)))) (+ (* 2.332701559994169 (- R P)) \
     (* 47368.42105263158 (+ (- (- R P) (* 2 (U (- R P)))) (U (U (- R P))))))))",
    "(+ (* 600 (- R P)) (* 40 (- (U P) P)))",
];

/// A tiny real run in `dir/name`.
fn tiny_run(dir: &Path, name: &str, extra: &[&str]) {
    let mut args = vec![
        "evolve", "--pop", "20", "--gens", "2", "--seed", "3", "--out", name, "--json",
    ];
    args.extend_from_slice(extra);
    servogp_ok(&args, dir);
}

/// The evaluator of the run in `dir`, as the run built it.
fn evaluator_of(dir: &Path) -> SimEvaluator {
    let run = read_run(dir).unwrap();
    let training = Scenario::training(&run.config.servo).unwrap();
    SimEvaluator::for_training(training, Backend::default()).with_symmetry(run.config.gp.symmetry)
}

/// The front of `exprs` offered in order (generation = position), as the engine keeps it.
fn front_of(evaluator: &SimEvaluator, exprs: &[&str]) -> HallOfFame {
    let trees: Vec<Tree> = exprs.iter().map(|e| codegen::parse(e).unwrap()).collect();
    let refs: Vec<&Tree> = trees.iter().collect();
    let (j, complexity) = (evaluator.evaluate(&refs), evaluator.complexity(&refs));
    let mut front = HallOfFame::new();
    for (i, tree) in trees.iter().enumerate() {
        front.offer(tree, j[i], complexity[i], i);
    }
    front
}

/// A tiny run in `dir/r` with the front of [`CANDIDATES`] written into it.
fn run_with_front(dir: &Path) -> Vec<ParetoMember> {
    tiny_run(dir, "r", &[]);
    let r = dir.join("r");
    let evaluator = evaluator_of(&r);
    let front = front_of(&evaluator, &CANDIDATES);
    write_front(&r, &evaluator, front.members()).unwrap()
}

fn j_of(v: &Value) -> f64 {
    v["j"].as_f64().expect("a finite J")
}

#[test]
fn the_front_round_trips_and_every_command_reads_its_members() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let members = run_with_front(d);
    let r = d.join("r");

    // The front as written: simplest first, the penalized PD dropped.
    let shape: Vec<(usize, usize, usize)> = members
        .iter()
        .map(|m| (m.index, m.complexity, m.generation))
        .collect();
    assert_eq!(shape, vec![(0, 3, 0), (1, 12, 1), (2, 21, 2)]);
    assert_eq!(members[0].expr, CANDIDATES[0]);
    assert_eq!(members[2].size, 37, "the applied tree's nodes");
    assert!(members.windows(2).all(|w| w[0].j > w[1].j));
    assert!(members.iter().all(|m| m.direction_changes.is_none()));

    // pareto.json reads back as written, with the tool's name.
    assert_eq!(read_front(&r).unwrap(), members);
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(r.join(PARETO_JSON)).unwrap()).unwrap();
    assert!(file["tool"].as_str().unwrap().starts_with("servogp "));
    assert_eq!(file["members"].as_array().unwrap().len(), 3);
    // pareto.csv holds the same rows, the numbers bit for bit.
    let rows = csv_rows(&r.join(PARETO_CSV));
    assert_eq!(rows.len(), 3);
    for (row, m) in rows.iter().zip(&members) {
        assert_eq!(row["index"], m.index.to_string());
        assert_eq!(row["expr"], m.expr);
        assert_eq!(row["j"].parse::<f64>().unwrap().to_bits(), m.j.to_bits());
        assert_eq!(
            row["mse"].parse::<f64>().unwrap().to_bits(),
            m.mse.to_bits()
        );
        assert_eq!(row["complexity"], m.complexity.to_string());
        assert_eq!(row["size"], m.size.to_string());
        assert_eq!(row["generation"], m.generation.to_string());
        assert!(!row.contains_key("direction_changes"));
    }

    // `eval --pareto N` reproduces each member's J bit for bit.
    for m in &members {
        let n = m.index.to_string();
        let v = servogp_json(&["eval", "--run", "r", "--pareto", &n, "--json"], d);
        assert_eq!(j_of(&v).to_bits(), m.j.to_bits(), "member {n}");
        assert_eq!(v["nodes"], m.size);
    }
    // `--max-nodes K`: the lowest J within K simplified nodes.
    for (k, index) in [
        ("3", 0),
        ("11", 0),
        ("12", 1),
        ("20", 1),
        ("21", 2),
        ("1000", 2),
    ] {
        let v = servogp_json(&["eval", "--run", "r", "--max-nodes", k, "--json"], d);
        assert_eq!(j_of(&v).to_bits(), members[index].j.to_bits(), "K = {k}");
    }
    // Without either flag the run's champion, as before.
    let run: Value =
        serde_json::from_str(&std::fs::read_to_string(r.join("run.json")).unwrap()).unwrap();
    let v = servogp_json(&["eval", "--run", "r", "--json"], d);
    assert_eq!(j_of(&v), run["best"]["j"].as_f64().unwrap());

    // The other commands take the same member.
    let v = servogp_json(&["simplify", "--run", "r", "--pareto", "2", "--json"], d);
    assert_eq!(v["nodes_after"], members[2].complexity);
    let v = servogp_json(
        &[
            "track", "--run", "r", "--pareto", "1", "--pid-ts", "0.57", "--out", "t", "--json",
        ],
        d,
    );
    assert!(
        v["controller"]
            .as_str()
            .unwrap()
            .contains("Pareto member 1"),
        "{v}"
    );
    assert_eq!(j_of(&v["runs"][0]).to_bits(), members[1].j.to_bits());
    let v = servogp_json(
        &[
            "export",
            "--run",
            "r",
            "--max-nodes",
            "12",
            "--name",
            "pd",
            "-o",
            "pd.rs",
            "--json",
        ],
        d,
    );
    assert_eq!(v["nodes"], members[1].size);
    let module = std::fs::read_to_string(d.join("pd.rs")).unwrap();
    assert!(module.contains("40000"), "the member's tree");
    let v = servogp_json(
        &[
            "tree", "--run", "r", "--pareto", "0", "--out", "tr", "--json",
        ],
        d,
    );
    assert!(v.to_string().contains("Pareto member 0"), "{v}");
}

#[test]
fn a_bad_choice_of_member_is_refused_by_flag_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_with_front(d);
    tiny_run(d, "plain", &[]);
    tiny_run(d, "kept", &["--set", "gp.hall_of_fame=true"]);
    std::fs::remove_file(d.join("kept").join(PARETO_JSON)).unwrap();
    let put = |name: &str, text: &str| {
        std::fs::create_dir_all(d.join(name)).unwrap();
        std::fs::copy(d.join("r/run.json"), d.join(name).join("run.json")).unwrap();
        std::fs::write(d.join(name).join(PARETO_JSON), text).unwrap();
    };
    let whole = std::fs::read_to_string(d.join("r").join(PARETO_JSON)).unwrap();
    put("cut", &whole[..whole.len() / 2]);
    put("foreign", "{\"x\": 1}\n");
    let mut swapped: Value = serde_json::from_str(&whole).unwrap();
    swapped["members"].as_array_mut().unwrap().swap(0, 1);
    put("swapped", &swapped.to_string());

    let cases: &[(&[&str], &[&str])] = &[
        (
            &["eval", "--run", "r", "--pareto", "3", "--json"],
            &["--pareto 3", "3 members", "0 to 2"],
        ),
        (
            &["eval", "--run", "r", "--max-nodes", "2"],
            &["--max-nodes 2", "simplest member", "has 3"],
        ),
        (
            &["eval", "--run", "plain", "--pareto", "0"],
            &["--pareto 0", "pareto.json", "gp.hall_of_fame was off"],
        ),
        (
            &["track", "--run", "plain", "--max-nodes", "5", "--out", "x"],
            &["--max-nodes 5", "gp.hall_of_fame was off"],
        ),
        (
            &["eval", "--run", "kept", "--pareto", "0"],
            &["--pareto 0", "pareto.json", "gp.hall_of_fame = true"],
        ),
        (
            &["eval", "--run", "cut", "--pareto", "0"],
            &["--pareto 0", "pareto.json", "truncated"],
        ),
        (
            &[
                "sensitivity",
                "--run",
                "foreign",
                "--pareto",
                "0",
                "--out",
                "x",
            ],
            &["--pareto 0", "pareto.json", "malformed"],
        ),
        (
            &[
                "export", "--run", "swapped", "--pareto", "0", "--name", "c", "-o", "c.rs",
            ],
            &["--pareto 0", "pareto.json", "malformed", "index 1"],
        ),
        (
            &["eval", "--expr", "(- R P)", "--pareto", "0"],
            &["--pareto", "--run"],
        ),
        (
            &[
                "tree",
                "--expr",
                "(- R P)",
                "--max-nodes",
                "4",
                "--out",
                "x",
            ],
            &["--max-nodes", "--run"],
        ),
        (
            &["eval", "--run", "r", "--pareto", "0", "--max-nodes", "30"],
            &["--pareto", "--max-nodes", "cannot be used with"],
        ),
        (
            &["simplify", "--run", "r", "--pareto", "-1"],
            &["--pareto", "-1"],
        ),
        (
            &["pareto", "--run", "plain", "--out", "x"],
            &["--run plain", "gp.hall_of_fame was off"],
        ),
        (&["pareto", "--run", "nowhere"], &["--run", "nowhere"]),
    ];
    for (args, needles) in cases {
        let out = servogp(args, d);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        for needle in *needles {
            assert!(stderr.contains(needle), "{args:?}: {stderr}");
        }
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!d.join("x").exists(), "nothing written on a refusal");
    assert!(!d.join("c.rs").exists());
}

#[test]
fn the_pareto_command_lists_the_front_and_draws_it_beside_the_pid() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let members = run_with_front(d);

    let v = servogp_json(
        &[
            "pareto", "--run", "r", "--out", "f", "--pid-ts", "0.57", "--json",
        ],
        d,
    );
    let listed: Vec<ParetoMember> = serde_json::from_value(v["members"].clone()).unwrap();
    assert_eq!(listed, members);
    let pid = servogp_json(&["pid", "--ts", "0.57", "--json"], d);
    assert_eq!(v["pid"]["ts"], 0.57);
    assert_eq!(v["pid"]["from_sweep"], false);
    assert_eq!(j_of(&v["pid"]), j_of(&pid), "the PID on the run's servo");
    assert_eq!(v["paper_pid"]["j"], 9.5e-6);

    let f = d.join("f");
    let classes = svg_classes(&f.join("pareto-front.svg"));
    for class in ["series-front", "series-pid", "series-reference"] {
        assert!(classes.iter().any(|c| c == class), "{class} in {classes:?}");
    }
    let png = std::fs::read(f.join("pareto-front.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 5_000);
    let rows = csv_rows(&f.join("pareto-front.csv"));
    assert_eq!(rows.len(), members.len() + 2);
    for (row, m) in rows.iter().zip(&members) {
        assert_eq!(row["series"], "member");
        assert_eq!(row["complexity"], m.complexity.to_string());
        assert_eq!(row["j"].parse::<f64>().unwrap().to_bits(), m.j.to_bits());
    }
    let pid_row = &rows[members.len()];
    assert_eq!(pid_row["series"], "pid");
    assert_eq!(pid_row["ts"], "0.57");
    assert_eq!(pid_row["j"].parse::<f64>().unwrap(), j_of(&pid));
    assert_eq!(rows[members.len() + 1]["series"], "paper_pid");
    assert_eq!(rows[members.len() + 1]["j"], "9.5e-6");

    // Without --out the figure goes into the run directory, beside its
    // own pareto.csv; without --pid-ts the PID is the default, the paper's.
    let out = servogp_ok(&["pareto", "--run", "r"], d);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("t_s = 0.57 s (the default"), "{text}");
    assert!(text.lines().any(|l| l.contains("(- R P)")), "{text}");
    for name in ["pareto-front.svg", "pareto-front.png", "pareto-front.csv"] {
        assert!(d.join("r").join(name).exists(), "{name}");
    }
    assert_eq!(
        read_front(&d.join("r")).unwrap(),
        members,
        "pareto.csv untouched"
    );
    assert_eq!(csv_rows(&d.join("r").join(PARETO_CSV)).len(), members.len());
}

#[test]
fn a_run_with_the_hall_of_fame_writes_its_front_and_a_run_without_removes_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    tiny_run(d, "r", &["--set", "gp.hall_of_fame=true"]);
    let r = d.join("r");
    let members = read_front(&r).unwrap();
    assert!(r.join(PARETO_CSV).exists());
    // The front's lowest J is the best of run (when the engine fills it).
    if let Some(last) = members.last() {
        assert_eq!(last.j, read_run(&r).unwrap().best.j);
    }
    // The same directory run again without it keeps no stale front.
    tiny_run(d, "r", &["--force"]);
    assert!(!r.join(PARETO_JSON).exists() && !r.join(PARETO_CSV).exists());
}
