//! Scoring the champions of several experiments on common ground: each
//! run's `best.expr` (the control as applied) on its configuration's servo
//! under the paper's fitness, on the learning trajectory, across a grid of
//! its slope (the sensitivity range) and on the two composite trajectories;
//! and the paper's PID (t_s = 0.57 s) on the same cases.
//!
//! The paper's fitness ([`ServoParams::with_paper_fitness`]) means the
//! options that change what J measures are set back to their defaults: one training trajectory (no
//! `servo.extra_trajectories`) and the zero-crossing penalty (the
//! direction-change count, limit and band at their defaults), so that a J
//! means the same in every variant. Options that change only the search
//! (`gp.parsimony`) or are part of the applied tree (`gp.symmetry`) need
//! nothing. The champions of one servo are simulated together, in lanes,
//! each case on a thread of its own and collected in case order, so the
//! result does not depend on the number of threads.

use std::path::PathBuf;

use rayon::prelude::*;

use codegen::Tree;

use crate::analysis::sensitivity::{Parameter, Simulated};
use crate::eval::evaluator::simulate_fastest;
use crate::eval::fitness_tree;
use crate::sim::Scenario;
use crate::sim::params::{ServoParams, TrajectoryKind, TrajectoryParams};
use crate::sim::pid::at_paper_ts;

use super::super::data::FinishedRun;

/// One controller's outcomes on every case.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaseOutcomes {
    /// The configured (learning) trajectory.
    pub learning: Simulated,
    /// The learning trajectory with its slope times each factor of the
    /// grid (empty when the configured trajectory is not the learning one).
    pub slopes: Vec<Simulated>,
    pub composite_a: Simulated,
    pub composite_b: Simulated,
}

impl CaseOutcomes {
    /// The outcomes at the slope grid's points with a factor in `within`
    /// (inclusive); `factors` is the grid.
    fn slopes_within(&self, factors: &[f64], within: (f64, f64)) -> Vec<&Simulated> {
        self.slopes
            .iter()
            .zip(factors)
            .filter(|&(_, &f)| within.0 <= f && f <= within.1)
            .map(|(s, _)| s)
            .collect()
    }

    /// The largest J at the slope grid's points with a factor in `within`
    /// (NaN when there are none, or when one was not simulated): how badly
    /// the controller does anywhere in that range.
    pub fn slope_worst_j(&self, factors: &[f64], within: (f64, f64)) -> f64 {
        self.slopes_within(factors, within)
            .iter()
            .map(|s| s.j())
            .reduce(|a, b| {
                if a.is_nan() || b.is_nan() {
                    f64::NAN
                } else {
                    a.max(b)
                }
            })
            .unwrap_or(f64::NAN)
    }

    /// The share of the slope grid's points with a factor in `within`
    /// (inclusive) where the controller is simulated and not penalized
    /// (NaN when there are none); `factors` is the grid.
    pub fn slope_unpenalized(&self, factors: &[f64], within: (f64, f64)) -> f64 {
        let inside = self.slopes_within(factors, within);
        if inside.is_empty() {
            return f64::NAN;
        }
        let good = inside.iter().filter(|s| s.unpenalized()).count();
        good as f64 / inside.len() as f64
    }
}

/// One finished run, scored.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScoredRun {
    /// Index of its variant.
    pub variant: usize,
    pub config: String,
    pub rep: u32,
    pub seed: u64,
    pub dir: PathBuf,
    /// Nodes of the champion as applied, and of its simplified form (what is simulated).
    pub nodes: usize,
    pub simplified_nodes: usize,
    pub cases: CaseOutcomes,
    /// The run's own wall time and the threads it had.
    pub wall_s: f64,
    pub threads: usize,
    pub generations: usize,
    /// Per generation: the best J found so far (under the variant's own
    /// fitness; at the last generation the best-of-run J) and the mean tree
    /// size of the population.
    pub best_so_far_per_generation: Vec<f64>,
    pub mean_size_per_generation: Vec<f64>,
}

/// Why a champion could not be scored.
#[derive(Debug, thiserror::Error)]
#[error("{}: best.expr: {message}", dir.display())]
pub struct ScoreError {
    pub dir: PathBuf,
    pub message: String,
}

/// The servos of every case of `nominal` (itself under the paper's
/// fitness): the learning trajectory, its slope times each of
/// `slope_factors` (when it is the learning trajectory), composite (a), (b).
fn case_servos(nominal: &ServoParams, slope_factors: &[f64]) -> Vec<ServoParams> {
    let mut servos = vec![nominal.clone()];
    if nominal.trajectory.kind == TrajectoryKind::Learning {
        servos.extend(
            slope_factors
                .iter()
                .map(|&f| Parameter::Slope.scaled(nominal, f)),
        );
    }
    for kind in [TrajectoryKind::CompositeA, TrajectoryKind::CompositeB] {
        servos.push(nominal.with_trajectory(&TrajectoryParams {
            kind,
            ..TrajectoryParams::default()
        }));
    }
    servos
}

/// Case outcomes from one column per case servo (see [`case_servos`]).
fn gather(columns: &[Simulated]) -> CaseOutcomes {
    let n = columns.len();
    CaseOutcomes {
        learning: columns[0].clone(),
        slopes: columns[1..n - 2].to_vec(),
        composite_a: columns[n - 2].clone(),
        composite_b: columns[n - 1].clone(),
    }
}

/// Simulates every tree (as simulated: its fitness form) on every case of
/// `nominal`, each case on its own thread; one `CaseOutcomes` per tree and
/// that of the paper's PID.
fn simulate_cases(
    nominal: &ServoParams,
    slope_factors: &[f64],
    trees: &[Tree],
) -> (Vec<CaseOutcomes>, CaseOutcomes) {
    let servos = case_servos(nominal, slope_factors);
    // Per case: the outcome of every tree, then the PID's.
    let per_case: Vec<Vec<Simulated>> = servos
        .par_iter()
        .map(|servo| match Scenario::new(servo) {
            Ok(scn) => {
                let mut column: Vec<Simulated> = simulate_fastest(&scn, trees)
                    .into_iter()
                    .map(Simulated::Ran)
                    .collect();
                column.push(Simulated::Ran(at_paper_ts(&scn).outcome));
                column
            }
            Err(e) => vec![
                Simulated::Refused {
                    setting_error: e.to_string(),
                };
                trees.len() + 1
            ],
        })
        .collect();
    let of = |i: usize| -> CaseOutcomes {
        gather(&per_case.iter().map(|c| c[i].clone()).collect::<Vec<_>>())
    };
    ((0..trees.len()).map(of).collect(), of(trees.len()))
}

/// A run to score: its variant and the run itself.
#[derive(Debug)]
pub struct ToScore<'a> {
    pub variant: usize,
    pub run: &'a FinishedRun,
}

/// The paper's PID on the cases of one servo, and the configurations it serves.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PidCases {
    pub configs: Vec<String>,
    pub servo: ServoParams,
    pub cases: CaseOutcomes,
}

/// Scores every run of `runs` (in that order) on the cases of its servo
/// under the paper's fitness, with the PID on each distinct servo.
pub fn score(
    runs: &[ToScore],
    slope_factors: &[f64],
) -> Result<(Vec<ScoredRun>, Vec<PidCases>), ScoreError> {
    // Trees first, so a malformed record stops before any simulation.
    let mut trees = Vec::with_capacity(runs.len());
    for r in runs {
        let tree = codegen::parse(&r.run.record.best.expr).map_err(|e| ScoreError {
            dir: r.run.dir.clone(),
            message: e.to_string(),
        })?;
        trees.push(tree);
    }
    let fitness: Vec<Tree> = trees.par_iter().map(fitness_tree).collect();

    let servos: Vec<ServoParams> = runs
        .iter()
        .map(|r| r.run.record.config.servo.with_paper_fitness())
        .collect();
    let mut distinct: Vec<ServoParams> = Vec::new();
    for s in &servos {
        if !distinct.contains(s) {
            distinct.push(s.clone());
        }
    }

    let mut cases: Vec<Option<CaseOutcomes>> = vec![None; runs.len()];
    let mut pids = Vec::new();
    for servo in distinct {
        let members: Vec<usize> = (0..runs.len()).filter(|&i| servos[i] == servo).collect();
        let group: Vec<Tree> = members.iter().map(|&i| fitness[i].clone()).collect();
        let (outcomes, pid) = simulate_cases(&servo, slope_factors, &group);
        let mut configs: Vec<String> = Vec::new();
        for (&i, o) in members.iter().zip(outcomes) {
            cases[i] = Some(o);
            let name = &runs[i].run.record.config.name;
            if !configs.contains(name) {
                configs.push(name.clone());
            }
        }
        pids.push(PidCases {
            configs,
            servo,
            cases: pid,
        });
    }

    let scored = runs
        .iter()
        .zip(trees.iter().zip(&fitness))
        .zip(cases)
        .map(|((r, (tree, simplified)), cases)| {
            let record = &r.run.record;
            ScoredRun {
                variant: r.variant,
                config: record.config.name.clone(),
                rep: r.run.rep,
                seed: record.seed,
                dir: r.run.dir.clone(),
                nodes: tree.len(),
                simplified_nodes: simplified.len(),
                cases: cases.expect("every run belongs to one servo"),
                wall_s: record.timing.wall_s,
                threads: record.timing.threads,
                generations: record.generations,
                best_so_far_per_generation: record
                    .per_generation
                    .iter()
                    .scan(f64::INFINITY, |best, g| {
                        *best = best.min(g.best_j);
                        Some(*best)
                    })
                    .collect(),
                mean_size_per_generation: record
                    .per_generation
                    .iter()
                    .map(|g| g.mean_size)
                    .collect(),
            }
        })
        .collect();
    Ok((scored, pids))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_the_learning_trajectory_the_slopes_and_both_composites() {
        let nominal = ServoParams::default();
        let servos = case_servos(&nominal, &[0.5, 1.0, 2.0]);
        let slopes: Vec<f64> = servos.iter().map(|s| s.trajectory.slope).collect();
        assert_eq!(&slopes[..4], &[0.1, 0.05, 0.1, 0.2]);
        assert_eq!(servos[0], nominal);
        assert_eq!(servos[4].trajectory.kind, TrajectoryKind::CompositeA);
        assert_eq!(servos[5].trajectory.kind, TrajectoryKind::CompositeB);
        // No slope grid for a trajectory without a slope.
        let other = nominal.with_trajectory(&TrajectoryParams {
            kind: TrajectoryKind::CompositeB,
            ..TrajectoryParams::default()
        });
        assert_eq!(case_servos(&other, &[0.5, 2.0]).len(), 3);
    }

    #[test]
    fn a_controller_is_scored_as_eval_scores_it() {
        let nominal = ServoParams::default();
        let tree = codegen::parse("(- (* 600 (- R P)) (* 40 V))").unwrap();
        let (outcomes, pid) = simulate_cases(&nominal, &[0.5, 1.0], std::slice::from_ref(&tree));
        let direct = crate::sim::simulate(
            &Scenario::new(&nominal).unwrap(),
            &mut codegen::Interpreter::new(&tree),
        );
        let o = &outcomes[0];
        assert_eq!(o.learning, Simulated::Ran(direct));
        // Factor 1 of the grid is the learning trajectory itself.
        assert_eq!(o.slopes[1], o.learning);
        assert_ne!(o.slopes[0], o.learning);
        let pid_direct = at_paper_ts(&Scenario::new(&nominal).unwrap()).outcome;
        assert_eq!(pid.learning, Simulated::Ran(pid_direct));
        assert_eq!(o.slopes.len(), 2);
        let everywhere = (f64::NEG_INFINITY, f64::INFINITY);
        let share = |o: &CaseOutcomes, within| o.slope_unpenalized(&[0.5, 1.0], within);
        let at = |s: &Simulated| f64::from(u8::from(!s.outcome().unwrap().penalized));
        assert_eq!(
            share(o, everywhere),
            (at(&o.slopes[0]) + at(&o.slopes[1])) / 2.0
        );
        assert_eq!(share(o, (0.9, 1.1)), at(&o.slopes[1]));
        assert!(share(o, (3.0, 4.0)).is_nan(), "no point in the range");
        let worst = |within| o.slope_worst_j(&[0.5, 1.0], within);
        assert_eq!(worst(everywhere), o.slopes[0].j().max(o.slopes[1].j()));
        assert_eq!(worst((0.9, 1.1)), o.slopes[1].j());
        assert!(worst((3.0, 4.0)).is_nan());
        assert!(o.composite_a.outcome().is_some() && o.composite_b.outcome().is_some());
    }
}
