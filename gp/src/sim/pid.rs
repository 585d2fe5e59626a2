//! The PID baseline (docs/model.md §7): gains from a settling time (eq. 5) and a sweep
//! of the settling time that gives the reference line GP results are judged by.
//!
//! The PID sees the sensor reading: `e_k = R_k − P_k`, `I_k = I_{k−1} + e_k·Δ*`,
//! `D_k = (e_k − e_{k−1})/Δ*` with `I_{−1} = e_{−1} = 0`, and
//! `u_k = k_p·e_k + k_i·I_k + k_d·D_k` summed left to right; the simulator
//! clamps it like any control, and there is no anti-windup.
//!
//! Choices the paper leaves open (docs/model.md lists them all):
//! - `settling_time_grid(from, to, step)` computes every value from its own
//!   integer index, never by accumulation: `(n₀ + i)/100` for the default
//!   step 0.01 (the correctly rounded decimals, 0.57 itself), `(n₀ + i)·step`
//!   for other on-grid starts, else `from + i·step`. Values up to `to + 1e-9` are included. A
//!   non-finite or non-positive step, or `to < from`, gives an empty grid.
//! - [`best`] ignores nothing: invalid runs have J = +∞ and lose to every valid one.
//!
//! [`velocity_form_tree`] writes the same PID as a controller expression
//! (docs/model.md §7.1), so every command that reads a tree can take it.

use rayon::prelude::*;

use codegen::{Controller, Node, Signal, Signals, Tree};

use crate::sim::closed_loop::simulate;
use crate::sim::fitness::Outcome;
use crate::sim::params::{PlantParams, ServoParams};
use crate::sim::scenario::{Scenario, SimError};

/// The settling time of the paper's tuned PID (its Figure 4c), in seconds.
pub const PAPER_TS: f64 = 0.57;
/// The J the paper reports for its tuned PID, J_minPID, under its own model:
/// a labelled reference only (this model's PID differs, see docs/model.md §7).
pub const PAPER_J: f64 = 9.5e-6;
/// The paper's PID as every report sets it beside ours, under its key
/// `paper_pid`/`paper`: a labelled reference only.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct PaperPid {
    pub ts: f64,
    pub j: f64,
    pub note: &'static str,
}

/// [`PaperPid`] with the paper's figures.
pub const PAPER_PID: PaperPid = PaperPid {
    ts: PAPER_TS,
    j: PAPER_J,
    note: "J_minPID as the paper reports it, under its own model; a reference only",
};
/// The default sweep of `servogp pid --sweep`: t_s from 0.05 s to 3 s by 0.01 s.
pub const DEFAULT_SWEEP: (f64, f64, f64) = (0.05, 3.0, 0.01);

/// The PID an evolved controller is set beside: the paper's tuning,
/// t_s = [`PAPER_TS`], simulated on `scn` (one simulation; `servogp pid
/// --sweep` gives the sweep's minimum).
pub fn at_paper_ts(scn: &Scenario) -> SweepPoint {
    at_ts(scn, PAPER_TS)
}

/// The PID a run under `servo` is set beside, the one reference `evolve`,
/// `experiment`'s summary, `export` and the report all give: the paper's
/// tuning, t_s = [`PAPER_TS`], on each of the run's training scenarios
/// ([`Scenario::training`]), as one point whose outcome is their mean, as a
/// controller's fitness is.
pub fn beside_run(servo: &ServoParams) -> Result<SweepPoint, SimError> {
    Ok(at_paper_ts_training(&Scenario::training(servo)?))
}

/// [`at_paper_ts`] on each training scenario (see [`Scenario::training`]),
/// as one point whose outcome is their mean, like a controller's fitness.
pub fn at_paper_ts_training(scenarios: &[Scenario]) -> SweepPoint {
    at_ts_training(scenarios, PAPER_TS)
}

/// The PID of settling time `ts` simulated on `scn` (gains from its plant).
fn at_ts(scn: &Scenario, ts: f64) -> SweepPoint {
    let mut pid = Pid::new(
        PidGains::from_settling_time(ts, &scn.params().plant),
        scn.params().clock.control_period,
    );
    SweepPoint {
        ts,
        outcome: simulate(scn, &mut pid),
    }
}

/// `at_ts` on each training scenario, as one point whose outcome is their
/// mean ([`Outcome::mean`]), the J a controller's fitness is set beside.
pub fn at_ts_training(scenarios: &[Scenario], ts: f64) -> SweepPoint {
    let outcomes: Vec<Outcome> = scenarios.iter().map(|s| at_ts(s, ts).outcome).collect();
    SweepPoint {
        ts,
        outcome: Outcome::mean(&outcomes),
    }
}

/// The best point of the default sweep ([`DEFAULT_SWEEP`]) on `scn`, the
/// PID an analysis sets beside a controller unless told otherwise; `done()`
/// after each simulation.
pub fn default_sweep_best(scn: &Scenario, done: &(dyn Fn() + Sync)) -> SweepPoint {
    default_sweep_best_training(std::slice::from_ref(scn), done)
}

/// [`default_sweep_best`] where each point is the mean outcome over the
/// training scenarios, as a run's fitness is (the same point as
/// [`default_sweep_best`] for one scenario); `done()` after each point.
pub fn default_sweep_best_training(scenarios: &[Scenario], done: &(dyn Fn() + Sync)) -> SweepPoint {
    let (from, to, step) = DEFAULT_SWEEP;
    let points = sweep_observed_training(scenarios, &settling_time_grid(from, to, step), done);
    *best(&points).expect("the default grid is not empty")
}

/// Points of the default sweep (for a progress bar's length).
pub fn default_sweep_len() -> usize {
    let (from, to, step) = DEFAULT_SWEEP;
    settling_time_grid(from, to, step).len()
}

/// PID gains.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PidGains {
    /// Proportional gain k_p.
    pub kp: f64,
    /// Integral gain k_i (per second).
    pub ki: f64,
    /// Derivative gain k_d (seconds).
    pub kd: f64,
}

impl PidGains {
    /// Eq. 5 with k = K/I: `k_p = 216/(k·t_s²)`, `k_i = 432/(k·t_s³)`, `k_d = 27/(k·t_s)`.
    pub fn from_settling_time(ts: f64, plant: &PlantParams) -> PidGains {
        let k = plant.gain / plant.inertia;
        PidGains {
            kp: 216.0 / (k * (ts * ts)),
            ki: 432.0 / (k * (ts * ts * ts)),
            kd: 27.0 / (k * ts),
        }
    }
}

/// The PID in velocity form as one controller tree (docs/model.md §7.1):
/// `u_k = u_{k−1} + k_p(e_k − e_{k−1}) + k_i·Δ*·e_k + (k_d/Δ*)(e_k − 2e_{k−1} + e_{k−2})`
/// with `e = (- R P)`, `C` for u_{k−1} and `(U x)` for a unit delay:
///
/// `(+ C (+ (* k_p (- e (U e))) (+ (* k_iΔ* e) (* k_d/Δ* (+ (- e (* 2 (U e))) (U (U e)))))))`
///
/// The delays start at 0 like e_{−1} = e_{−2} = 0 and C_0 = 0, so it is
/// [`Pid`] algebraically as long as the control is not clamped (C is the
/// clamped control); the sums are grouped differently, so its J agrees with
/// the PID's up to rounding, not bit for bit.
pub fn velocity_form_tree(gains: PidGains, control_period: f64) -> Tree {
    let leaf = |s: Signal| Tree::leaf(Node::Input(s));
    let constant = |c: f64| Tree::leaf(Node::Const(c));
    let apply = |op: Node, children: &[&Tree]| Tree::apply(op, children);
    let e = apply(Node::Sub, &[&leaf(Signal::R), &leaf(Signal::P)]);
    let e1 = apply(Node::Delay, &[&e]);
    let e2 = apply(Node::Delay, &[&e1]);
    let proportional = apply(
        Node::Mul,
        &[&constant(gains.kp), &apply(Node::Sub, &[&e, &e1])],
    );
    let integral = apply(Node::Mul, &[&constant(gains.ki * control_period), &e]);
    let second_difference = apply(
        Node::Add,
        &[
            &apply(Node::Sub, &[&e, &apply(Node::Mul, &[&constant(2.0), &e1])]),
            &e2,
        ],
    );
    let derivative = apply(
        Node::Mul,
        &[&constant(gains.kd / control_period), &second_difference],
    );
    let increment = apply(
        Node::Add,
        &[&proportional, &apply(Node::Add, &[&integral, &derivative])],
    );
    apply(Node::Add, &[&leaf(Signal::C), &increment])
}

/// A discrete PID controller with its integral and previous error.
#[derive(Clone, Debug)]
pub struct Pid {
    gains: PidGains,
    control_period: f64,
    integral: f64,
    previous_error: f64,
}

impl Pid {
    /// A PID for control period `control_period` (Δ*, seconds), state zeroed.
    pub fn new(gains: PidGains, control_period: f64) -> Pid {
        Pid {
            gains,
            control_period,
            integral: 0.0,
            previous_error: 0.0,
        }
    }

    /// The gains.
    pub fn gains(&self) -> PidGains {
        self.gains
    }
}

impl Controller for Pid {
    fn reset(&mut self) {
        self.integral = 0.0;
        self.previous_error = 0.0;
    }

    #[inline]
    fn step(&mut self, inputs: &Signals) -> f64 {
        let e = inputs.r - inputs.p;
        self.integral += e * self.control_period;
        let derivative = (e - self.previous_error) / self.control_period;
        self.previous_error = e;
        self.gains.kp * e + self.gains.ki * self.integral + self.gains.kd * derivative
    }
}

/// One point of a settling-time sweep.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SweepPoint {
    /// The settling time t_s in seconds.
    pub ts: f64,
    /// The PID's outcome with the gains of `ts`.
    pub outcome: Outcome,
}

/// Settling times `from + i·step` up to `to` (inclusive within 1e-9).
///
/// When the step is the reciprocal of a whole number (0.01 = 1/100) and
/// `from` lies on the grid, point i is computed as `(n₀ + i) / 100`, the
/// correctly rounded decimal, so the grid holds 0.57 itself and not
/// 57 · 0.01 = 0.5700000000000001.
pub fn settling_time_grid(from: f64, to: f64, step: f64) -> Vec<f64> {
    if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from) {
        return Vec::new();
    }
    let count = ((to - from) / step + 1e-9).floor() as usize + 1;
    let per_unit = (1.0 / step).round();
    let reciprocal = per_unit >= 1.0 && ((1.0 / step) - per_unit).abs() <= 1e-9 * per_unit;
    let first_index = (from / step).round();
    let on_grid = (from / step - first_index).abs() <= 1e-9 * first_index.abs().max(1.0);
    (0..count)
        .map(|i| match (on_grid, reciprocal) {
            (true, true) => (first_index + i as f64) / per_unit,
            (true, false) => (first_index + i as f64) * step,
            _ => from + i as f64 * step,
        })
        .filter(|&ts| ts <= to + 1e-9)
        .collect()
}

/// Simulates the PID of every settling time in `ts` (in parallel); results in input order.
pub fn sweep(scn: &Scenario, ts: &[f64]) -> Vec<SweepPoint> {
    sweep_observed(scn, ts, &|| {})
}

/// [`sweep`], calling `done()` after each simulation (for a progress bar).
pub fn sweep_observed(scn: &Scenario, ts: &[f64], done: &(dyn Fn() + Sync)) -> Vec<SweepPoint> {
    sweep_observed_training(std::slice::from_ref(scn), ts, done)
}

/// [`sweep_observed`] where each point is the mean outcome over the
/// training scenarios ([`at_ts_training`]; the same points for one scenario).
fn sweep_observed_training(
    scenarios: &[Scenario],
    ts: &[f64],
    done: &(dyn Fn() + Sync),
) -> Vec<SweepPoint> {
    ts.par_iter()
        .map(|&ts| {
            let point = at_ts_training(scenarios, ts);
            done();
            point
        })
        .collect()
}

/// The point with the smallest J; the earliest wins ties. `None` for an empty sweep.
pub fn best(points: &[SweepPoint]) -> Option<&SweepPoint> {
    let mut best: Option<&SweepPoint> = None;
    for p in points {
        if best.is_none_or(|b| p.outcome.j < b.outcome.j) {
            best = Some(p);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_follow_eq_5() {
        let plant = PlantParams {
            gain: 2.0,
            inertia: 1.0,
            ..PlantParams::default()
        };
        // k = 2, t_s = 0.5: k_p = 216/(2·0.25), k_i = 432/(2·0.125), k_d = 27/(2·0.5).
        let g = PidGains::from_settling_time(0.5, &plant);
        assert_eq!(
            g,
            PidGains {
                kp: 432.0,
                ki: 1728.0,
                kd: 27.0
            }
        );
        let g = PidGains::from_settling_time(1.0, &PlantParams::default());
        assert_eq!((g.kp, g.ki, g.kd), (216.0, 432.0, 27.0));
        // Inertia divides k: doubling I doubles every gain.
        let heavy = PlantParams {
            inertia: 2.0,
            ..PlantParams::default()
        };
        let g = PidGains::from_settling_time(1.0, &heavy);
        assert_eq!((g.kp, g.ki, g.kd), (432.0, 864.0, 54.0));
        let g = PidGains::from_settling_time(0.57, &PlantParams::default());
        assert!((g.kp - 216.0 / 0.3249).abs() < 1e-9);
        assert!((g.ki - 432.0 / 0.185193).abs() < 1e-9);
        assert!((g.kd - 27.0 / 0.57).abs() < 1e-12);
    }

    #[test]
    fn pid_steps_by_hand() {
        let mut pid = Pid::new(
            PidGains {
                kp: 2.0,
                ki: 10.0,
                kd: 0.5,
            },
            0.1,
        );
        let sig = |r: f64, p: f64| Signals {
            r,
            p,
            c: 99.0,
            v: 99.0,
            a: 99.0,
        };
        // e0 = 1: I = 0.1, D = 10 → 2 + 1 + 5 = 8
        assert!((pid.step(&sig(1.0, 0.0)) - 8.0).abs() < 1e-12);
        // e1 = 0.5: I = 0.15, D = −5 → 1 + 1.5 − 2.5 = 0
        assert!(pid.step(&sig(1.0, 0.5)).abs() < 1e-12);
        // e2 = −1: I = 0.05, D = −15 → −2 + 0.5 − 7.5 = −9
        assert!((pid.step(&sig(0.0, 1.0)) + 9.0).abs() < 1e-12);
        pid.reset();
        assert!((pid.step(&sig(1.0, 0.0)) - 8.0).abs() < 1e-12);
    }

    #[test]
    fn velocity_form_is_the_tree_of_model_7_1_and_steps_like_the_pid() {
        let gains = PidGains::from_settling_time(PAPER_TS, &PlantParams::default());
        let tree = velocity_form_tree(gains, 0.001);
        // The expression of docs/model.md §7.1, with k_i·Δ* as f64 computes
        // it (2332.7015599941687 × 0.001, not the decimal shift …41687).
        let e = "(- R P)";
        let expected = format!(
            "(+ C (+ (* 664.819944598338 (- {e} (U {e}))) (+ (* 2.332701559994169 {e}) \
             (* 47368.42105263158 (+ (- {e} (* 2 (U {e}))) (U (U {e})))))))"
        );
        assert_eq!(tree.to_string(), expected);
        // Unclamped, it steps like the PID up to rounding.
        let small = PidGains {
            kp: 2.0,
            ki: 10.0,
            kd: 0.5,
        };
        let mut pid = Pid::new(small, 0.1);
        let mut interp = codegen::Interpreter::new(&velocity_form_tree(small, 0.1));
        let mut previous = 0.0;
        for (r, p) in [(1.0, 0.0), (1.0, 0.5), (0.0, 1.0), (0.3, -0.2)] {
            let sig = Signals {
                r,
                p,
                c: previous,
                v: 99.0,
                a: 99.0,
            };
            let (want, got) = (pid.step(&sig), interp.step(&sig));
            assert!((want - got).abs() < 1e-12, "{want} {got}");
            previous = got;
        }
    }

    #[test]
    fn grid_is_inclusive_and_drift_free() {
        let g = settling_time_grid(0.05, 3.0, 0.01);
        assert_eq!(g.len(), 296);
        assert_eq!(g[0], 0.05);
        assert_eq!(g[1], 0.06);
        assert_eq!(g[295], 3.0);
        for (i, &ts) in g.iter().enumerate() {
            assert_eq!(ts, (5 + i) as f64 / 100.0);
        }
        assert!(g.contains(&0.57), "the grid holds the decimal 0.57");
        assert_eq!(settling_time_grid(1.0, 1.0, 0.1), vec![1.0]);
        assert_eq!(settling_time_grid(0.0, 0.3, 0.1).len(), 4);
        // Off the step grid: counted from `from`.
        let g = settling_time_grid(0.055, 0.1, 0.01);
        assert_eq!(g.len(), 5);
        for (i, &ts) in g.iter().enumerate() {
            assert_eq!(ts, 0.055 + i as f64 * 0.01);
        }
        assert!(settling_time_grid(1.0, 0.5, 0.1).is_empty());
        assert!(settling_time_grid(0.0, 1.0, 0.0).is_empty());
        assert!(settling_time_grid(0.0, 1.0, f64::NAN).is_empty());
    }

    fn point(ts: f64, j: f64) -> SweepPoint {
        SweepPoint {
            ts,
            outcome: Outcome {
                j,
                mse: j,
                zero_crossings: 0,
                direction_changes: 0,
                penalized: false,
                valid: j.is_finite(),
            },
        }
    }

    #[test]
    fn best_takes_minimum_earliest_on_ties() {
        let pts = [
            point(0.1, f64::INFINITY),
            point(0.2, 3.0),
            point(0.3, 1.0),
            point(0.4, 1.0),
            point(0.5, 2.0),
        ];
        assert_eq!(best(&pts).unwrap().ts, 0.3);
        assert!(best(&[]).is_none());
        assert_eq!(best(&pts[..1]).unwrap().ts, 0.1);
    }
}
