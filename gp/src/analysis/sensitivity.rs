//! How J moves when one servo parameter is scaled (the paper's Figure 11),
//! for an evolved controller and for the PID.
//!
//! Each of K, I, F_s, F_c, F_v, v_s and the learning trajectory's slope is
//! multiplied by factors on a log grid while everything else stays nominal.
//! Both controllers stay as they are: the PID keeps the gains of the nominal
//! plant, as a tuned controller would when the plant it was tuned for
//! drifts. A factor that makes the settings invalid (F_c above F_s, F_s
//! beyond the force the control can apply, …) is recorded with the reason
//! and not simulated. Points are simulated in parallel and collected in
//! grid order, so the result does not depend on the number of threads.
//!
//! The rounding check scales each parameter by 1 ± 1e-12: a controller
//! whose J or zero crossings (or direction changes, when the penalty counts
//! them) move under a last-bit change sits on the penalty's cliff, and
//! another libm or CPU could score it differently.

use rayon::prelude::*;

use codegen::Tree;

use crate::eval::Backend;
use crate::eval::evaluator::simulate_with;
use crate::sim::closed_loop::simulate;
use crate::sim::fitness::Outcome;
use crate::sim::params::{Oscillation, ServoParams, TrajectoryKind};
use crate::sim::pid::{Pid, PidGains};
use crate::sim::scenario::Scenario;

/// A servo parameter the analysis scales.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Parameter {
    Gain,
    Inertia,
    StaticFriction,
    CoulombFriction,
    ViscousFriction,
    StribeckVelocity,
    Slope,
}

impl Parameter {
    /// Every parameter, in the paper's order.
    pub const ALL: [Parameter; 7] = [
        Parameter::Gain,
        Parameter::Inertia,
        Parameter::StaticFriction,
        Parameter::CoulombFriction,
        Parameter::ViscousFriction,
        Parameter::StribeckVelocity,
        Parameter::Slope,
    ];

    /// The symbol of the model (K, I, F_s, F_c, F_v, v_s, slope).
    pub fn symbol(self) -> &'static str {
        match self {
            Parameter::Gain => "K",
            Parameter::Inertia => "I",
            Parameter::StaticFriction => "F_s",
            Parameter::CoulombFriction => "F_c",
            Parameter::ViscousFriction => "F_v",
            Parameter::StribeckVelocity => "v_s",
            Parameter::Slope => "slope",
        }
    }

    /// The setting it scales.
    pub fn key(self) -> &'static str {
        match self {
            Parameter::Gain => "servo.plant.gain",
            Parameter::Inertia => "servo.plant.inertia",
            Parameter::StaticFriction => "servo.plant.static_friction",
            Parameter::CoulombFriction => "servo.plant.coulomb_friction",
            Parameter::ViscousFriction => "servo.plant.viscous_friction",
            Parameter::StribeckVelocity => "servo.plant.stribeck_velocity",
            Parameter::Slope => "servo.trajectory.slope",
        }
    }

    fn value_mut(self, params: &mut ServoParams) -> &mut f64 {
        let p = &mut params.plant;
        match self {
            Parameter::Gain => &mut p.gain,
            Parameter::Inertia => &mut p.inertia,
            Parameter::StaticFriction => &mut p.static_friction,
            Parameter::CoulombFriction => &mut p.coulomb_friction,
            Parameter::ViscousFriction => &mut p.viscous_friction,
            Parameter::StribeckVelocity => &mut p.stribeck_velocity,
            Parameter::Slope => &mut params.trajectory.slope,
        }
    }

    /// `params` with this parameter multiplied by `factor`.
    pub fn scaled(self, params: &ServoParams, factor: f64) -> ServoParams {
        let mut out = params.clone();
        *self.value_mut(&mut out) *= factor;
        out
    }

    /// The parameters that change the simulation of `params` (the slope
    /// belongs to the learning trajectory only).
    pub fn applicable(params: &ServoParams) -> Vec<Parameter> {
        Parameter::ALL
            .into_iter()
            .filter(|p| {
                *p != Parameter::Slope || params.trajectory.kind == TrajectoryKind::Learning
            })
            .collect()
    }
}

/// Why a grid was refused. The messages name no flag: the command that
/// parsed the range and the count knows which flags they were
/// ([`GridError::for_flags`]).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GridError {
    /// The range is empty, reversed, not positive or not finite.
    #[error("need 0 < FROM < TO, both finite, got {from}:{to}")]
    Range { from: f64, to: f64 },
    /// Fewer than 2 or more than 10001 points.
    #[error("need 2 to 10001 points, got {0}")]
    Points(usize),
}

impl GridError {
    /// The message prefixed by the flag at fault: `range` for the range,
    /// `points` for the count (e.g. `--zoom` and `--points`).
    pub fn for_flags(&self, range: &str, points: &str) -> String {
        let flag = match self {
            GridError::Range { .. } => range,
            GridError::Points(_) => points,
        };
        format!("{flag}: {self}")
    }
}

/// `points` factors from `from` to `to`, evenly spaced in log scale; when
/// 1 lies inside, the point nearest it is exactly 1 (so the nominal servo is on
/// the grid bit for bit), unless another point is closer than a tenth of a step.
pub fn log_grid(from: f64, to: f64, points: usize) -> Result<Vec<f64>, GridError> {
    if !(from.is_finite() && to.is_finite() && from > 0.0 && from < to) {
        return Err(GridError::Range { from, to });
    }
    if !(2..=10_001).contains(&points) {
        return Err(GridError::Points(points));
    }
    let (a, b) = (from.log10(), to.log10());
    let step = (b - a) / (points - 1) as f64;
    let mut grid: Vec<f64> = (0..points)
        .map(|i| match i {
            0 => from,
            i if i == points - 1 => to,
            i => 10f64.powf(a + i as f64 * step),
        })
        .collect();
    if from < 1.0 && 1.0 < to {
        let nearest = (-a / step).round() as usize;
        if nearest > 0 && nearest < points - 1 {
            grid[nearest] = 1.0;
        }
    }
    Ok(grid)
}

/// The outcome of one simulation, or why the settings could not be simulated.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum Simulated {
    Ran(Outcome),
    Refused { setting_error: String },
}

impl Simulated {
    /// Whether it was simulated, stayed valid and was not penalized.
    pub fn unpenalized(&self) -> bool {
        self.outcome().is_some_and(|o| o.valid && !o.penalized)
    }

    /// J, or NaN when not simulated.
    pub fn j(&self) -> f64 {
        match self {
            Simulated::Ran(o) => o.j,
            Simulated::Refused { .. } => f64::NAN,
        }
    }

    /// Why the settings were refused, when they were.
    pub fn setting_error(&self) -> Option<&str> {
        match self {
            Simulated::Refused { setting_error } => Some(setting_error),
            Simulated::Ran(_) => None,
        }
    }

    /// The outcome, when simulated.
    pub fn outcome(&self) -> Option<&Outcome> {
        match self {
            Simulated::Ran(o) => Some(o),
            Simulated::Refused { .. } => None,
        }
    }
}

/// One point of a sensitivity curve.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Point {
    pub parameter: Parameter,
    pub factor: f64,
    /// The evolved controller.
    pub controller: Simulated,
    /// The PID, with the gains of the nominal plant.
    pub pid: Simulated,
}

/// What the analysis simulates: the nominal servo and the two controllers.
#[derive(Debug)]
pub struct Subjects<'a> {
    pub nominal: &'a ServoParams,
    /// The evolved controller as simulated (its fitness form).
    pub controller: &'a Tree,
    pub backend: Backend,
    /// The PID's gains, kept for every factor.
    pub pid: PidGains,
}

impl Subjects<'_> {
    /// Simulates both controllers with `parameter` scaled by `factor`.
    pub fn point(&self, parameter: Parameter, factor: f64) -> Point {
        let params = parameter.scaled(self.nominal, factor);
        let (controller, pid) = match Scenario::new(&params) {
            Ok(scn) => {
                let mut pid = Pid::new(self.pid, params.clock.control_period);
                (
                    Simulated::Ran(simulate_with(&scn, self.controller, self.backend)),
                    Simulated::Ran(simulate(&scn, &mut pid)),
                )
            }
            Err(e) => {
                let refused = Simulated::Refused {
                    setting_error: e.to_string(),
                };
                (refused.clone(), refused)
            }
        };
        Point {
            parameter,
            factor,
            controller,
            pid,
        }
    }

    /// Every (parameter, factor) point, in that order, on all rayon threads;
    /// `done()` is called after each point.
    pub fn sweep(
        &self,
        parameters: &[Parameter],
        grid: &[f64],
        done: &(dyn Fn() + Sync),
    ) -> Vec<Point> {
        let jobs: Vec<(Parameter, f64)> = parameters
            .iter()
            .flat_map(|&p| grid.iter().map(move |&f| (p, f)))
            .collect();
        jobs.par_iter()
            .map(|&(parameter, factor)| {
                let point = self.point(parameter, factor);
                done();
                point
            })
            .collect()
    }
}

/// The factors of the whole range, the paper's Figure 11a.
pub const DEFAULT_RANGE: (f64, f64) = (0.1, 10.0);
/// The factors of the zoom, the paper's Figure 11b.
pub const DEFAULT_ZOOM: (f64, f64) = (0.5, 2.0);
/// Points per grid.
pub const DEFAULT_POINTS: usize = 41;

/// A whole sensitivity analysis: both sweeps and the rounding check.
#[derive(Clone, Debug)]
pub struct Study {
    pub parameters: Vec<Parameter>,
    pub whole: Vec<Point>,
    pub zoom: Vec<Point>,
    pub rounding: Rounding,
}

impl Subjects<'_> {
    /// Simulations [`Subjects::study`] makes (for a progress bar).
    pub fn study_len(parameters: &[Parameter], whole_grid: &[f64], zoom_grid: &[f64]) -> usize {
        parameters.len() * (whole_grid.len() + zoom_grid.len() + 3)
    }

    /// Sweeps `parameters` over both grids and checks rounding; `done()` after each point.
    pub fn study(
        &self,
        parameters: Vec<Parameter>,
        whole_grid: &[f64],
        zoom_grid: &[f64],
        done: &(dyn Fn() + Sync),
    ) -> Study {
        let whole = self.sweep(&parameters, whole_grid, done);
        let zoom = self.sweep(&parameters, zoom_grid, done);
        let rounding = Rounding::check(self, &parameters, done);
        Study {
            parameters,
            whole,
            zoom,
            rounding,
        }
    }
}

/// The factor of the rounding check: one part in 10¹².
pub const ROUNDING: f64 = 1e-12;

/// The largest relative change of J a rounding-sized perturbation may
/// cause before the controller counts as depending on the last bit.
pub const ROUNDING_TOLERANCE: f64 = 1e-6;

/// How one controller's J moves when each parameter is scaled by 1 ± [`ROUNDING`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RoundingCheck {
    pub parameter: Parameter,
    /// J at 1 − 1e-12, nominal, 1 + 1e-12.
    pub j: [f64; 3],
    /// Zero crossings at the same three factors.
    pub zero_crossings: [u32; 3],
    /// Direction changes at the same three factors.
    pub direction_changes: [u32; 3],
    /// The count the penalty limits (the nominal configuration's).
    #[serde(skip)]
    pub oscillation: Oscillation,
    /// Largest |J(1 ± 1e-12) − J(1)| / |J(1)| (∞ when J(1) = 0 and J moved).
    pub relative_change: f64,
    /// Whether the zero-crossing penalty applies at one factor and not another.
    pub penalty_flips: bool,
}

impl RoundingCheck {
    /// Whether this parameter's last bit moves J beyond the tolerance, the
    /// zero crossings, the direction changes when the penalty counts them,
    /// or the penalty.
    pub fn fragile(&self) -> bool {
        let moves = |counts: &[u32; 3]| counts.iter().any(|&n| n != counts[1]);
        self.relative_change > ROUNDING_TOLERANCE
            || self.penalty_flips
            || moves(&self.zero_crossings)
            || (self.oscillation == Oscillation::DirectionChanges && moves(&self.direction_changes))
    }

    fn of(
        parameter: Parameter,
        outcomes: [&Simulated; 3],
        oscillation: Oscillation,
    ) -> RoundingCheck {
        let j = outcomes.map(Simulated::j);
        let count = |of: fn(&Outcome) -> u32| outcomes.map(|s| s.outcome().map_or(u32::MAX, of));
        let zero_crossings = count(|o| o.zero_crossings);
        let direction_changes = count(|o| o.direction_changes);
        let penalized = outcomes.map(|s| s.outcome().is_some_and(|o| o.penalized));
        let nominal = j[1];
        let relative_change = [j[0], j[2]]
            .into_iter()
            .map(|x| {
                if x == nominal {
                    0.0
                } else if nominal == 0.0 || !nominal.is_finite() || !x.is_finite() {
                    f64::INFINITY
                } else {
                    ((x - nominal) / nominal).abs()
                }
            })
            .fold(0.0, f64::max);
        RoundingCheck {
            parameter,
            j,
            zero_crossings,
            direction_changes,
            oscillation,
            relative_change,
            penalty_flips: penalized.iter().any(|&p| p != penalized[1]),
        }
    }
}

/// The rounding check of both controllers, per parameter.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Rounding {
    pub controller: Vec<RoundingCheck>,
    pub pid: Vec<RoundingCheck>,
}

impl Rounding {
    /// Runs the check for `parameters` (in parallel; `done()` after each simulation pair).
    pub fn check(
        subjects: &Subjects<'_>,
        parameters: &[Parameter],
        done: &(dyn Fn() + Sync),
    ) -> Rounding {
        let factors = [1.0 - ROUNDING, 1.0, 1.0 + ROUNDING];
        let points = subjects.sweep(parameters, &factors, done);
        let mut controller = Vec::new();
        let mut pid = Vec::new();
        let oscillation = subjects.nominal.fitness.oscillation;
        for (parameter, three) in parameters.iter().zip(points.chunks(3)) {
            controller.push(RoundingCheck::of(
                *parameter,
                [
                    &three[0].controller,
                    &three[1].controller,
                    &three[2].controller,
                ],
                oscillation,
            ));
            pid.push(RoundingCheck::of(
                *parameter,
                [&three[0].pid, &three[1].pid, &three[2].pid],
                oscillation,
            ));
        }
        Rounding { controller, pid }
    }

    /// The controller's parameters whose last bit matters.
    pub fn fragile_parameters(&self) -> Vec<Parameter> {
        self.controller
            .iter()
            .filter(|c| c.fragile())
            .map(|c| c.parameter)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_changes_make_a_check_fragile_only_when_the_penalty_counts_them() {
        let mut check = RoundingCheck {
            parameter: Parameter::ALL[0],
            j: [1.0; 3],
            zero_crossings: [3; 3],
            direction_changes: [40, 41, 41],
            oscillation: Oscillation::ZeroCrossings,
            relative_change: 0.0,
            penalty_flips: false,
        };
        assert!(!check.fragile());
        check.oscillation = Oscillation::DirectionChanges;
        assert!(check.fragile());
        check.direction_changes = [41; 3];
        assert!(!check.fragile());
    }

    #[test]
    fn the_grid_holds_exactly_one_and_its_ends() {
        let g = log_grid(0.1, 10.0, 41).unwrap();
        assert_eq!(g.len(), 41);
        assert_eq!((g[0], g[20], g[40]), (0.1, 1.0, 10.0));
        assert!(g.windows(2).all(|w| w[0] < w[1]));
        let z = log_grid(0.5, 2.0, 41).unwrap();
        assert_eq!(z[20], 1.0);
        assert!(log_grid(2.0, 5.0, 3).unwrap().iter().all(|&f| f != 1.0));
        assert_eq!(
            log_grid(1.0, 0.5, 5),
            Err(GridError::Range { from: 1.0, to: 0.5 })
        );
        assert_eq!(log_grid(0.1, 10.0, 1), Err(GridError::Points(1)));
    }

    #[test]
    fn scaling_changes_one_setting_only() {
        let nominal = ServoParams::default();
        let scaled = Parameter::CoulombFriction.scaled(&nominal, 0.5);
        assert_eq!(
            scaled.plant.coulomb_friction,
            nominal.plant.coulomb_friction * 0.5
        );
        let mut back = scaled.clone();
        back.plant.coulomb_friction = nominal.plant.coulomb_friction;
        assert_eq!(back, nominal);
        assert_eq!(Parameter::Gain.scaled(&nominal, 1.0), nominal);
    }
}
