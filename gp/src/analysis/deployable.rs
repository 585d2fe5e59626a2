//! Whether a controller could go into a drive (docs/model.md §13.10): the
//! checks behind `servogp deployable`, the criterion that picks a study's
//! showcase among its champions and their Pareto fronts.
//!
//! A controller passes when it is unpenalized, under the zero-crossing
//! limit and the direction-change limit at once, on its servo's learning
//! trajectory and at every point of a ½–2× grid of that trajectory's
//! slope, unpenalized under the zero-crossing limit on the composite
//! trajectories (a) and (b) (whose reference reverses several times, so
//! that a good control reverses with it), and when no servo parameter's
//! last bit moves its J, Z or D (the rounding check of
//! [`super::sensitivity`]). Every case runs under the paper's fitness,
//! with the direction-change count also limited on the learning
//! trajectory's cases, so a J means what it means in every report. The
//! candidates of one servo are simulated together in lanes, each case on a
//! thread of its own, and results are collected in case order, so nothing
//! depends on the thread count.

use rayon::prelude::*;

use codegen::Tree;

use super::sensitivity::{Parameter, Rounding, Subjects, log_grid};
use crate::eval::evaluator::simulate_fastest;
use crate::eval::{Backend, fitness_tree};
use crate::sim::params::{Oscillation, ServoParams, TrajectoryKind, TrajectoryParams};
use crate::sim::pid::{PAPER_TS, PidGains};
use crate::sim::{Outcome, Scenario, SimError};

/// The slope factors every candidate must pass: ½ to 2 on a log grid.
pub const SLOPE_RANGE: (f64, f64) = (0.5, 2.0);
/// Points of that grid.
pub const SLOPE_POINTS: usize = 9;

/// What the checks found for one controller.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Verdict {
    /// The nominal case (the learning trajectory) under the paper's fitness
    /// with direction changes limited too.
    pub nominal: Outcome,
    /// The paper's J: the nominal MSE, plus the penalty only if the
    /// zero crossings exceed their limit.
    pub paper_j: f64,
    /// The slope factors at which it is penalized (or invalid).
    pub penalized_slopes: Vec<f64>,
    /// The composite trajectories on which it is penalized (or invalid).
    pub penalized_composites: Vec<&'static str>,
    /// The parameters whose last bit moves its J, Z or D.
    pub fragile: Vec<&'static str>,
}

impl Verdict {
    /// Whether the nominal case is unpenalized under both limits.
    pub fn smooth(&self) -> bool {
        self.nominal.valid && !self.nominal.penalized
    }

    /// Whether it passes every check.
    pub fn deployable(&self) -> bool {
        self.smooth()
            && self.penalized_slopes.is_empty()
            && self.penalized_composites.is_empty()
            && self.fragile.is_empty()
    }
}

/// The servo every check runs on: `servo` under the paper's fitness, with
/// the direction-change count limited as well as the zero crossings.
fn judged_servo(servo: &ServoParams) -> ServoParams {
    let mut judged = servo.with_paper_fitness();
    judged.fitness.oscillation = Oscillation::DirectionChanges;
    judged
}

/// The slope grid of the check.
pub fn slope_factors() -> Vec<f64> {
    log_grid(SLOPE_RANGE.0, SLOPE_RANGE.1, SLOPE_POINTS).expect("a valid built-in grid")
}

/// Judges every tree (as applied) on `servo`'s cases; one verdict per
/// tree, in order. `done()` is called after each simulated case column
/// and each rounding check.
pub fn judge(
    servo: &ServoParams,
    trees: &[Tree],
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Verdict>, SimError> {
    let judged = judged_servo(servo);
    // The nominal servo must run; any other case that cannot is a failure.
    let nominal = Scenario::new(&judged)?;
    let simulated: Vec<Tree> = trees.par_iter().map(fitness_tree).collect();
    let factors = slope_factors();
    let learning = judged.trajectory.kind == TrajectoryKind::Learning;
    let mut cases: Vec<(Case, ServoParams)> = vec![(Case::Nominal, judged.clone())];
    if learning {
        cases.extend(
            factors
                .iter()
                .map(|&f| (Case::Slope(f), Parameter::Slope.scaled(&judged, f))),
        );
    }
    // The composites reverse the reference several times, so a good
    // control reverses with it (the PID at t_s = 0.57 s: D = 79 on (a)):
    // only the paper's zero-crossing limit applies there.
    let paper = servo.with_paper_fitness();
    for (name, kind) in [
        ("composite-a", TrajectoryKind::CompositeA),
        ("composite-b", TrajectoryKind::CompositeB),
    ] {
        let trajectory = TrajectoryParams {
            kind,
            ..TrajectoryParams::default()
        };
        cases.push((Case::Composite(name), paper.with_trajectory(&trajectory)));
    }
    let columns: Vec<Option<Vec<Outcome>>> = cases
        .par_iter()
        .map(|(case, params)| {
            let column = match case {
                Case::Nominal => Some(simulate_fastest(&nominal, &simulated)),
                _ => Scenario::new(params)
                    .ok()
                    .map(|scn| simulate_fastest(&scn, &simulated)),
            };
            done();
            column
        })
        .collect();
    let pid = PidGains::from_settling_time(PAPER_TS, &judged.plant);
    let parameters = Parameter::applicable(&judged);
    let fragile: Vec<Vec<&'static str>> = simulated
        .iter()
        .map(|tree| {
            let subjects = Subjects {
                nominal: &judged,
                controller: tree,
                backend: Backend::default(),
                pid,
            };
            let rounding = Rounding::check(&subjects, &parameters, &|| {});
            done();
            rounding
                .fragile_parameters()
                .into_iter()
                .map(Parameter::key)
                .collect()
        })
        .collect();
    let limit = judged.fitness.zero_crossing_limit;
    let penalty = judged.fitness.penalty;
    Ok((0..trees.len())
        .map(|i| {
            let nominal = columns[0].as_ref().expect("the nominal case runs")[i];
            let over_z = nominal.zero_crossings > limit && judged.fitness.penalty_enabled;
            let fails = |column: &Option<Vec<Outcome>>| {
                column
                    .as_ref()
                    .is_none_or(|c| !c[i].valid || c[i].penalized)
            };
            let mut penalized_slopes = Vec::new();
            let mut penalized_composites = Vec::new();
            for ((case, _), column) in cases.iter().zip(&columns).skip(1) {
                if fails(column) {
                    match case {
                        Case::Slope(f) => penalized_slopes.push(*f),
                        Case::Composite(name) => penalized_composites.push(*name),
                        Case::Nominal => {}
                    }
                }
            }
            Verdict {
                nominal,
                paper_j: if !nominal.valid {
                    f64::INFINITY
                } else if over_z {
                    nominal.mse + penalty
                } else {
                    nominal.mse
                },
                penalized_slopes,
                penalized_composites,
                fragile: fragile[i].clone(),
            }
        })
        .collect())
}

/// The simulations [`judge`] reports through `done()` for a servo:
/// one per case column and one per tree's rounding check.
pub fn judge_steps(servo: &ServoParams, trees: usize) -> usize {
    let learning = servo.trajectory.kind == TrajectoryKind::Learning;
    1 + if learning { SLOPE_POINTS } else { 0 } + 2 + trees
}

/// One case of the check.
#[derive(Clone, Copy, Debug)]
enum Case {
    Nominal,
    Slope(f64),
    Composite(&'static str),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn judge_one(expr: &str) -> Verdict {
        let servo = crate::runs::config::preset("NA02").unwrap().servo;
        let tree = codegen::parse(expr).unwrap();
        judge(&servo, &[tree], &|| {}).unwrap().remove(0)
    }

    /// The PID at t_s = 0.57 s as a tree (`servogp pid --sexp --ts 0.57`)
    /// passes: its direction changes on the composites (D = 79 on (a))
    /// follow the reference's reversals and are not held against it.
    #[test]
    fn the_pid_as_a_tree_is_deployable() {
        let pid = "(+ C (+ (* 664.819944598338 (- (- R P) (U (- R P)))) (+ (* 2.332701559994169 \
                   (- R P)) (* 47368.42105263158 (+ (- (- R P) (* 2 (U (- R P)))) (U (U (- R P))))))))";
        let v = judge_one(pid);
        assert!(v.deployable(), "{v:?}");
        assert!(v.paper_j < 1e-13, "{v:?}");
    }

    #[test]
    fn a_well_damped_pd_law_is_deployable() {
        let v = judge_one("(- (* 400 (- R P)) (* 40 V))");
        assert!(v.deployable(), "{v:?}");
        assert_eq!(v.paper_j, v.nominal.mse);
    }

    #[test]
    fn laws_that_oscillate_fail_and_say_where() {
        // Z = 21: penalized on the learning trajectory itself.
        let v = judge_one("(* 105 (- R P))");
        assert!(!v.smooth() && !v.deployable(), "{v:?}");
        assert!(v.paper_j >= 1e6);
        // Unpenalized under the paper's fitness (Z = 17), but its control
        // reverses 60 times: penalized once direction changes count, at
        // its own slope too.
        let v = judge_one("(- (* 1600 (- R P)) (* 20 V))");
        assert_eq!(v.paper_j, v.nominal.mse, "{v:?}");
        assert!(v.nominal.zero_crossings <= 20, "{v:?}");
        assert!(v.nominal.direction_changes > 20, "{v:?}");
        assert!(!v.smooth() && !v.deployable(), "{v:?}");
        assert!(v.penalized_slopes.contains(&1.0), "{v:?}");
    }
}
