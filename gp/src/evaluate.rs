//! Fitness evaluation of GP trees in the closed-loop servo simulation.
//!
//! This is where the GP engine (which knows only the [`Evaluator`] trait) meets
//! the simulator and the controller back ends. Every tree is simulated on its
//! own and the result is a pure function of the tree, so evaluating in
//! parallel never changes a result.
//!
//! The fitness of a tree is the closed-loop J of its canonical simplified
//! form ([`fitness_tree`]): every back end (interpreter, JIT, emitted Rust)
//! runs that same tree, so all of them reproduce the same J bit for bit. The
//! simplified form matches the raw tree up to floating-point rounding
//! (SPEC §11); `servogp eval --raw` simulates the tree as written.

use codegen::{Interpreter, Tree};
use rayon::prelude::*;

use crate::engine::Evaluator;
use crate::sim::{Outcome, Scenario, simulate};

/// Which controller back end runs the trees.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum EvalEngine {
    /// The reference tree interpreter.
    #[default]
    Interp,
}

impl EvalEngine {
    /// The name used on the command line and in run files.
    pub fn name(self) -> &'static str {
        match self {
            EvalEngine::Interp => "interp",
        }
    }
}

/// The tree whose closed-loop J is a tree's fitness: its canonical simplified form.
pub fn fitness_tree(tree: &Tree) -> Tree {
    codegen::simplify(tree).to_tree()
}

/// Simulates trees on one scenario and returns their fitness J.
#[derive(Debug)]
pub struct SimEvaluator {
    scenario: Scenario,
    engine: EvalEngine,
}

impl SimEvaluator {
    /// An evaluator for `scenario` using `engine`.
    pub fn new(scenario: Scenario, engine: EvalEngine) -> SimEvaluator {
        SimEvaluator { scenario, engine }
    }

    /// The scenario trees are simulated on.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The full outcome (J, MSE, zero crossings) of one tree, simulated in its canonical form.
    pub fn outcome(&self, tree: &Tree) -> Outcome {
        let tree = fitness_tree(tree);
        match self.engine {
            EvalEngine::Interp => simulate(&self.scenario, &mut Interpreter::new(&tree)),
        }
    }
}

impl Evaluator for SimEvaluator {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        // One tree per task: simulations cost about the same, and rayon's
        // work stealing evens out the rest.
        trees
            .par_iter()
            .with_max_len(1)
            .map(|t| self.outcome(t).j)
            .collect()
    }
}
