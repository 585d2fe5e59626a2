//! Numerically bad controllers: a tree whose output is NaN or ±∞ gets
//! J = +∞ (never 0, which would count as ideal and stop the run, as ECJ's
//! stored 0 would) and the run carries on to its last generation.

use codegen::Tree;
use gp::engine::{Engine, Evaluator, GpParams, NoObserver};
use gp::eval::{Backend, SimEvaluator};
use gp::sim::Scenario;
use gp::sim::params::ServoParams;

fn evaluator() -> SimEvaluator {
    SimEvaluator::new(
        Scenario::new(&ServoParams::default()).unwrap(),
        Backend::Interp,
    )
}

#[test]
fn nan_and_infinite_controls_score_infinity() {
    let ev = evaluator();
    let trees: Vec<Tree> = [
        // (1e300·1e300)·R is ∞·0 = NaN in the first cycle.
        "(* (* 1e300 1e300) R)",
        // +∞ once the reference moves.
        "(* (* 1e300 1e300) (+ R 1))",
        // −∞.
        "(- 0 (* (* 1e300 1e300) (+ R 1)))",
        // Finite, NaN only through a delay: ∞ − ∞ after the first cycle.
        "(- (U (* 1e300 (* 1e300 (+ 1 R)))) (U (* 1e300 (* 1e300 (+ 1 R)))))",
        // A sound proportional controller for comparison.
        "(* 600 (- R P))",
    ]
    .iter()
    .map(|s| codegen::parse(s).unwrap())
    .collect();
    let refs: Vec<&Tree> = trees.iter().collect();
    let js = ev.evaluate(&refs);
    for (t, j) in trees.iter().zip(&js).take(4) {
        assert_eq!(*j, f64::INFINITY, "{t}");
        let outcome = ev.outcome(t);
        assert!(!outcome.valid, "{t}");
    }
    assert!(js[4].is_finite() && js[4] > 0.0, "{}", js[4]);
}

/// Every individual non-finite: the engine keeps breeding and never declares an ideal.
struct AllBroken;
impl Evaluator for AllBroken {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
            .into_iter()
            .cycle()
            .take(trees.len())
            .collect()
    }
}

#[test]
fn a_generation_of_invalid_controllers_neither_stops_nor_wins_the_run() {
    let params = GpParams {
        population: 30,
        generations: 4,
        ..GpParams::default()
    };
    let mut engine = Engine::new(params, 5).unwrap();
    engine.run(&AllBroken, &mut NoObserver);
    let summary = engine.summary().unwrap();
    assert_eq!(
        summary.generations, 4,
        "the run went on to its last generation"
    );
    assert!(!summary.ideal_found);
    assert_eq!(summary.best.fitness, f64::INFINITY);
    assert!(summary.stats.iter().all(|s| s.invalid == 30));
}

#[test]
fn the_command_line_reports_an_invalid_controller_as_infinite() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_servogp"))
        .args(["eval", "--raw", "--json", "--expr", "(* (* 1e300 1e300) R)"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["j"], serde_json::Value::Null, "{v}");
    assert_eq!(v["valid"], false, "{v}");
}
