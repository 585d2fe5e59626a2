//! Fitness evaluation of GP trees in the closed-loop servo simulation.
//!
//! This is where the GP engine (which knows only the [`Evaluator`] trait) meets
//! the simulator and the controller back ends. Every tree is simulated on its
//! own and the result is a pure function of the tree, so evaluating in
//! parallel never changes a result.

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

    /// The full outcome (J, MSE, zero crossings) of one tree.
    pub fn outcome(&self, tree: &Tree) -> Outcome {
        match self.engine {
            EvalEngine::Interp => simulate(&self.scenario, &mut Interpreter::new(tree)),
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
