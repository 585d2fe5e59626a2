//! What a controller does in PID terms: a least-squares fit of its control
//! signal over its own closed-loop run (`servogp explain`).
//!
//! Evolved trees are rooted in `I` or `U` nearly always, so the algebraic
//! simplifier's linear part says little. Instead the controller is run on
//! the scenario inside a [`Recorder`] that keeps every cycle's inputs, and
//! the applied control u*_k of the cycles k = 0 … K−1 is fitted, by least
//! squares, on a fixed set of regressors built from those inputs
//! ([`Regressor`], in this order): the error e_k = R_k − P_k (P the reading
//! the controller sees), its running integral I_k = Σ_{j≤k} e_j·Δ*, its
//! difference D_k = (e_k − e_{k−1})/Δ*, a constant, the velocity reading
//! V_k, the previous applied control C_k, and three delayed signals, e_{k−2},
//! V_{k−1} and P_{k−1} (every value before k = 0 is 0, as for `U`). The
//! integral and difference are the PID's own (docs/model.md §7), so the
//! coefficients of e, I and D are equivalent gains k_p, k_i, k_d. e_{k−1}
//! is not a regressor: it is e_k − Δ*·D_k; the delays kept are the ones
//! evolved trees use most (`(U (U …))` of the error, `(U V)`, `(U P)`).
//!
//! Three fits: every regressor on every cycle, every regressor on the
//! cycles of the fitness windows only (where the paper's controllers settle
//! to a constant that counteracts friction), and the PID regressors (e, I,
//! D, constant) on every cycle, whose R² says how PID-like the controller is.
//! The applied control is fitted as it is, saturated cycles included
//! ([`Explanation::saturated_cycles`] counts them).
//!
//! Numerics: each column is scaled to unit norm, so one relative tolerance
//! ([`RANK_TOLERANCE`]) judges rank. Regressors are taken in order and one
//! whose column lies (numerically) in the span of those already taken is
//! dropped, named with the regressors it is aliased with; the kept ones are
//! solved by SVD (nalgebra). R² = 1 − SS_res/SS_tot, undefined (`None`)
//! when u does not vary.
//!
//! Conditioning: a kept column can still lie close to the span of the
//! others (e, e[k−2] and Δ*·D differ by little when e moves slowly), and
//! then the fit splits u between them in large coefficients that cancel
//! (k_p = −53275 against e[k−2] = +53277): R² and the fitted curve hold, but
//! no coefficient means anything alone. Each fit reports the condition
//! number κ of its kept unit-norm columns (σ_max/σ_min) and each kept
//! regressor's variance inflation factor VIF_j = [(XᵀX)⁻¹]_jj (the
//! uncentred one, on the same columns), and a fit with κ above
//! [`CONDITION_LIMIT`] is ill-conditioned, unless it is exact (a residual
//! below [`EXACT_RESIDUAL`] of u): a control that is a combination of the
//! regressors gets its coefficients back to within κ times the rounding,
//! whatever κ. [`Explanation::reading`] says which fit's coefficients to
//! read: the all-regressor fit if it is well conditioned, else the
//! PID-only fit if it is, else none.

use codegen::{Controller, Signals, Tree};
use nalgebra::{DMatrix, DVector};

use crate::eval::fitness_tree;
use crate::sim::{Outcome, Scenario, simulate_traced};

/// Singular values below this share of the largest (on unit-norm columns) count as zero.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Above this condition number (of the kept unit-norm columns) a fit's
/// coefficients are not read one by one. Belsley, Kuh and Welsch (1980)
/// call condition indices of 30 to 100 moderate to strong dependence; at
/// 100 a relative change of 1 % in u can move a coefficient by 100 %.
pub const CONDITION_LIMIT: f64 = 100.0;

/// A fit whose residual's norm is at most this share of u's is exact, and
/// its coefficients hold whatever its condition number.
pub const EXACT_RESIDUAL: f64 = 1e-9;

/// A dropped column's representation: kept regressors with a larger
/// coefficient (on unit-norm columns) are the ones it is aliased with.
const ALIAS_THRESHOLD: f64 = 1e-6;

/// A controller that records the inputs and the raw output of every cycle and passes them through.
#[derive(Debug)]
pub struct Recorder<C> {
    inner: C,
    /// The inputs of cycles 0, 1, … since the last reset.
    pub inputs: Vec<Signals>,
    /// The raw (unclamped) outputs of those cycles.
    pub raw: Vec<f64>,
}

impl<C: Controller> Recorder<C> {
    /// A recorder around `inner`, nothing recorded.
    pub fn new(inner: C) -> Recorder<C> {
        Recorder {
            inner,
            inputs: Vec::new(),
            raw: Vec::new(),
        }
    }
}

impl<C: Controller> Controller for Recorder<C> {
    fn reset(&mut self) {
        self.inner.reset();
        self.inputs.clear();
        self.raw.clear();
    }

    fn step(&mut self, inputs: &Signals) -> f64 {
        let raw = self.inner.step(inputs);
        self.inputs.push(*inputs);
        self.raw.push(raw);
        raw
    }
}

/// One regressor of the fits (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regressor {
    /// e_k = R_k − P_k.
    Error,
    /// I_k = I_{k−1} + e_k·Δ*.
    Integral,
    /// D_k = (e_k − e_{k−1})/Δ*.
    Derivative,
    /// 1.
    Constant,
    /// V_k.
    Velocity,
    /// C_k = u*_{k−1}.
    PreviousControl,
    /// e_{k−2}.
    ErrorTwoBack,
    /// V_{k−1}.
    VelocityOneBack,
    /// P_{k−1}.
    PositionOneBack,
}

impl Regressor {
    /// Every regressor, in the order the fits take them.
    pub const ALL: [Regressor; 9] = [
        Regressor::Error,
        Regressor::Integral,
        Regressor::Derivative,
        Regressor::Constant,
        Regressor::Velocity,
        Regressor::PreviousControl,
        Regressor::ErrorTwoBack,
        Regressor::VelocityOneBack,
        Regressor::PositionOneBack,
    ];
    /// The PID law's regressors.
    pub const PID: [Regressor; 4] = [
        Regressor::Error,
        Regressor::Integral,
        Regressor::Derivative,
        Regressor::Constant,
    ];

    /// The name in reports, CSV and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Regressor::Error => "e",
            Regressor::Integral => "integral",
            Regressor::Derivative => "derivative",
            Regressor::Constant => "constant",
            Regressor::Velocity => "V",
            Regressor::PreviousControl => "C",
            Regressor::ErrorTwoBack => "e[k-2]",
            Regressor::VelocityOneBack => "V[k-1]",
            Regressor::PositionOneBack => "P[k-1]",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The regressors' values per cycle: `columns[r.index()][k]`.
#[derive(Clone, Debug)]
pub struct Design {
    columns: Vec<Vec<f64>>,
}

impl Design {
    /// The regressors of the recorded inputs of cycles 0 … K−1, Δ* = `control_period`.
    pub fn new(inputs: &[Signals], control_period: f64) -> Design {
        let mut columns = vec![Vec::with_capacity(inputs.len()); Regressor::ALL.len()];
        let (mut integral, mut e1, mut e2, mut v1, mut p1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for s in inputs {
            let e = s.r - s.p;
            // Summed as the PID does, so its gains come back exactly.
            integral += e * control_period;
            let values = [
                e,
                integral,
                (e - e1) / control_period,
                1.0,
                s.v,
                s.c,
                e2,
                v1,
                p1,
            ];
            for (column, value) in columns.iter_mut().zip(values) {
                column.push(value);
            }
            (e2, e1, v1, p1) = (e1, e, s.v, s.p);
        }
        Design { columns }
    }

    /// The values of one regressor, one per cycle.
    pub fn column(&self, r: Regressor) -> &[f64] {
        &self.columns[r.index()]
    }

    fn cycles(&self) -> usize {
        self.columns[0].len()
    }
}

/// A regressor left out of a fit because its column adds nothing.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Dropped {
    pub regressor: &'static str,
    /// The kept regressors it is a combination of (empty: its column is zero).
    pub aliased_with: Vec<&'static str>,
}

/// One fitted coefficient.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Coefficient {
    pub regressor: &'static str,
    /// `None` if the regressor was dropped.
    #[serde(serialize_with = "option_finite_or_null")]
    pub value: Option<f64>,
    /// Its variance inflation factor in the fit (`None` if dropped).
    #[serde(serialize_with = "option_finite_or_null")]
    pub vif: Option<f64>,
}

/// The PID gains a fit's coefficients amount to (`None` where the regressor was dropped).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EquivalentGains {
    #[serde(serialize_with = "option_finite_or_null")]
    pub kp: Option<f64>,
    #[serde(serialize_with = "option_finite_or_null")]
    pub ki: Option<f64>,
    #[serde(serialize_with = "option_finite_or_null")]
    pub kd: Option<f64>,
}

/// One least-squares fit of u*.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Fit {
    /// Cycles fitted.
    pub rows: usize,
    /// The share of u*'s variance over those cycles the fit explains (`None`: u* is constant there).
    #[serde(serialize_with = "option_finite_or_null")]
    pub r_squared: Option<f64>,
    /// √(mean squared residual).
    pub rms_residual: f64,
    /// Every regressor of the fit, in order.
    pub coefficients: Vec<Coefficient>,
    pub dropped: Vec<Dropped>,
    pub gains: EquivalentGains,
    /// κ = σ_max/σ_min of the kept unit-norm columns (1 for one column).
    #[serde(serialize_with = "crate::json_float::finite_or_null")]
    pub condition_number: f64,
    /// The residual is at most [`EXACT_RESIDUAL`] of u (both as norms).
    pub exact: bool,
    /// κ > [`CONDITION_LIMIT`] and not exact: the coefficients are not to be read one by one.
    pub ill_conditioned: bool,
    /// The fitted control per cycle of the run, NaN on cycles not fitted.
    #[serde(skip)]
    pub fitted: Vec<f64>,
}

impl Fit {
    /// The coefficient of `r`, if it took part and was kept.
    pub fn coefficient(&self, r: Regressor) -> Option<f64> {
        self.of(r).and_then(|c| c.value)
    }

    /// The variance inflation of `r`'s coefficient, if it took part and was kept.
    pub fn vif(&self, r: Regressor) -> Option<f64> {
        self.of(r).and_then(|c| c.vif)
    }

    fn of(&self, r: Regressor) -> Option<&Coefficient> {
        self.coefficients.iter().find(|c| c.regressor == r.name())
    }

    /// The two kept coefficients of the largest variance inflation, the
    /// pair an ill-conditioned fit trades against each other, largest first.
    pub fn most_inflated(&self) -> Vec<&Coefficient> {
        let mut kept: Vec<&Coefficient> = self
            .coefficients
            .iter()
            .filter(|c| c.value.is_some() && c.vif.is_some())
            .collect();
        kept.sort_by(|a, b| b.vif.unwrap_or(0.0).total_cmp(&a.vif.unwrap_or(0.0)));
        kept.truncate(2);
        kept
    }
}

/// Which fit's coefficients mean something one by one ([`Explanation::reading`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reading {
    /// The all-regressor fit is well conditioned.
    All,
    /// The all-regressor fit is ill-conditioned, the PID-only fit is not.
    PidOnly,
    /// Both are ill-conditioned: only R² and the fitted curves hold.
    None,
}

/// The control inside one fitness window (overlapping windows merged).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WindowControl {
    /// The window (from, to], seconds, as its cycles give it.
    pub from: f64,
    pub to: f64,
    /// Control cycles in it (k < K).
    pub cycles: usize,
    pub mean: f64,
    pub std: f64,
}

/// Everything `servogp explain` reports about one controller on one scenario.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Explanation {
    /// The run's outcome (J, zero crossings), the simulation the fits use.
    pub outcome: Outcome,
    /// Control cycles K (the rows of the design).
    pub cycles: usize,
    /// Cycles whose raw control was clamped to the control range.
    pub saturated_cycles: usize,
    /// Every regressor, every cycle.
    pub all: Fit,
    /// Every regressor, the cycles of the fitness windows.
    pub windows: Fit,
    /// e, integral, derivative and constant, every cycle.
    pub pid_only: Fit,
    /// The control's mean and spread per fitness window.
    pub window_control: Vec<WindowControl>,
    /// t_k per cycle.
    #[serde(skip)]
    pub t: Vec<f64>,
    /// The applied control u*_k per cycle.
    #[serde(skip)]
    pub control: Vec<f64>,
    /// Whether cycle k is in a fitness window.
    #[serde(skip)]
    pub in_window: Vec<bool>,
}

impl Explanation {
    /// The fit whose coefficients to read (see the module docs).
    pub fn reading(&self) -> Reading {
        if !self.all.ill_conditioned {
            Reading::All
        } else if !self.pid_only.ill_conditioned {
            Reading::PidOnly
        } else {
            Reading::None
        }
    }
}

/// Why a controller cannot be explained.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExplainError {
    /// The run stopped at a non-finite control.
    #[error(
        "the controller is invalid: its control is {value} at t = {t} s (cycle {cycle}), \
         which stops the run (J = +inf); there is no control signal to explain"
    )]
    InvalidController { cycle: usize, t: f64, value: f64 },
    /// Fewer cycles than regressors.
    #[error("{what}: {rows} cycles are too few to fit {regressors} regressors")]
    TooFewRows {
        what: &'static str,
        rows: usize,
        regressors: usize,
    },
    /// A regressor or the control is not finite (the plant diverged).
    #[error("{what}: a signal is not finite, so no least-squares fit is possible")]
    NonFinite { what: &'static str },
}

/// Runs the fitness form of `tree` ([`fitness_tree`], whose J is the GP
/// fitness) on `scenario`, interpreted, and explains its control.
pub fn explain_tree(scenario: &Scenario, tree: &Tree) -> Result<Explanation, ExplainError> {
    explain(scenario, codegen::Interpreter::new(&fitness_tree(tree)))
}

/// Runs `controller` on `scenario` and fits its applied control (see the module docs).
pub fn explain<C: Controller>(
    scenario: &Scenario,
    controller: C,
) -> Result<Explanation, ExplainError> {
    let mut recorder = Recorder::new(controller);
    let (outcome, trace) = simulate_traced(scenario, &mut recorder);
    if !outcome.valid {
        let cycle = recorder.raw.len().saturating_sub(1);
        let last = trace.last().map_or(0.0, |row| row.t);
        return Err(ExplainError::InvalidController {
            cycle,
            t: last,
            value: recorder.raw.last().copied().unwrap_or(f64::NAN),
        });
    }
    let cycles = recorder.inputs.len();
    // Trace row k < K holds cycle k's applied control (row K only repeats it).
    let control: Vec<f64> = trace[..cycles].iter().map(|row| row.control).collect();
    let t: Vec<f64> = trace[..cycles].iter().map(|row| row.t).collect();
    let in_window = scenario.in_window()[..cycles].to_vec();
    let saturated_cycles = recorder
        .raw
        .iter()
        .zip(&control)
        .filter(|(raw, applied)| raw != applied)
        .count();
    let control_period = scenario.params().clock.control_period;
    let design = Design::new(&recorder.inputs, control_period);
    let every = vec![true; cycles];
    let all = fit(
        &design,
        &control,
        &every,
        &Regressor::ALL,
        "the fit on every cycle",
    )?;
    let windows = fit(
        &design,
        &control,
        &in_window,
        &Regressor::ALL,
        "the fit in the fitness windows",
    )?;
    let pid_only = fit(
        &design,
        &control,
        &every,
        &Regressor::PID,
        "the PID-only fit",
    )?;
    // Per merged window range (overlapping windows count once, as in J); a
    // range k = s … e is the window ((s − 1)·Δ*, e·Δ*].
    let window_control = scenario
        .window_ranges()
        .iter()
        .filter(|range| *range.start() < cycles)
        .map(|range| {
            let values = &control[*range.start()..(*range.end() + 1).min(cycles)];
            let (mean, std) = mean_and_std(values);
            WindowControl {
                from: (*range.start() as f64 - 1.0) * control_period,
                to: *range.end() as f64 * control_period,
                cycles: values.len(),
                mean,
                std,
            }
        })
        .collect();
    Ok(Explanation {
        outcome,
        cycles,
        saturated_cycles,
        all,
        windows,
        pid_only,
        window_control,
        t,
        control,
        in_window,
    })
}

/// Least squares of `target` on the `regressors` of `design` over the cycles `selected`.
pub fn fit(
    design: &Design,
    target: &[f64],
    selected: &[bool],
    regressors: &[Regressor],
    what: &'static str,
) -> Result<Fit, ExplainError> {
    let rows: Vec<usize> = (0..design.cycles()).filter(|&k| selected[k]).collect();
    if rows.len() <= regressors.len() {
        return Err(ExplainError::TooFewRows {
            what,
            rows: rows.len(),
            regressors: regressors.len(),
        });
    }
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|&k| target[k]));
    let finite = |v: &[f64]| rows.iter().all(|&k| v[k].is_finite());
    if !finite(target) || !regressors.iter().all(|&r| finite(design.column(r))) {
        return Err(ExplainError::NonFinite { what });
    }

    // Unit-norm columns, so that one relative tolerance judges every rank.
    let mut kept: Vec<(Regressor, f64, DVector<f64>)> = Vec::new();
    let mut dropped = Vec::new();
    for &r in regressors {
        let column = DVector::from_iterator(rows.len(), rows.iter().map(|&k| design.column(r)[k]));
        let norm = column.norm();
        if norm == 0.0 {
            dropped.push(Dropped {
                regressor: r.name(),
                aliased_with: Vec::new(),
            });
            continue;
        }
        let unit = column / norm;
        let basis = matrix_of(kept.iter().map(|(_, _, c)| c).chain([&unit]));
        let singular = basis.singular_values();
        if singular.min() <= RANK_TOLERANCE * singular.max() {
            let earlier = matrix_of(kept.iter().map(|(_, _, c)| c));
            let combination = solve(&earlier, &unit);
            dropped.push(Dropped {
                regressor: r.name(),
                aliased_with: kept
                    .iter()
                    .zip(combination.iter())
                    .filter(|(_, w)| w.abs() > ALIAS_THRESHOLD)
                    .map(|((k, _, _), _)| k.name())
                    .collect(),
            });
            continue;
        }
        kept.push((r, norm, unit));
    }

    let x = matrix_of(kept.iter().map(|(_, _, c)| c));
    let beta = solve(&x, &y);
    let residual = &y - &x * &beta;
    let ss_res = residual.norm_squared();
    let mean = y.mean();
    let ss_tot = y.iter().map(|u| (u - mean) * (u - mean)).sum::<f64>();
    let value_of = |r: Regressor| {
        kept.iter()
            .zip(beta.iter())
            .find(|((k, _, _), _)| *k == r)
            .map(|((_, norm, _), b)| b / norm)
    };
    let (condition_number, vifs) = conditioning(&x);
    let exact = ss_res.sqrt() <= EXACT_RESIDUAL * y.norm();
    let vif_of = |r: Regressor| {
        kept.iter()
            .zip(&vifs)
            .find(|((k, _, _), _)| *k == r)
            .map(|(_, v)| *v)
    };
    let coefficients: Vec<Coefficient> = regressors
        .iter()
        .map(|&r| Coefficient {
            regressor: r.name(),
            value: value_of(r),
            vif: vif_of(r),
        })
        .collect();
    let mut fitted = vec![f64::NAN; design.cycles()];
    for &k in &rows {
        fitted[k] = coefficients
            .iter()
            .zip(regressors)
            .filter_map(|(c, &r)| c.value.map(|b| b * design.column(r)[k]))
            .sum();
    }
    Ok(Fit {
        rows: rows.len(),
        r_squared: (ss_tot > 0.0).then(|| 1.0 - ss_res / ss_tot),
        rms_residual: (ss_res / rows.len() as f64).sqrt(),
        gains: EquivalentGains {
            kp: value_of(Regressor::Error),
            ki: value_of(Regressor::Integral),
            kd: value_of(Regressor::Derivative),
        },
        coefficients,
        dropped,
        condition_number,
        exact,
        // A NaN κ (no finite singular value) counts as ill-conditioned.
        ill_conditioned: !exact
            && !matches!(
                condition_number.partial_cmp(&CONDITION_LIMIT),
                Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
            ),
        fitted,
    })
}

/// κ = σ_max/σ_min of `x` (unit-norm columns) and each column's variance
/// inflation [(XᵀX)⁻¹]_jj = Σ_k V_jk²/σ_k² (+∞ where a σ is 0); κ = 1 and
/// no factors for no columns.
fn conditioning(x: &DMatrix<f64>) -> (f64, Vec<f64>) {
    if x.ncols() == 0 {
        return (1.0, Vec::new());
    }
    let svd = x.clone().svd(false, true);
    let sigma = &svd.singular_values;
    let condition = sigma.max() / sigma.min();
    // Both factors were asked for; `v_t` is there.
    let Some(v_t) = svd.v_t else {
        return (condition, vec![f64::INFINITY; x.ncols()]);
    };
    let vifs = (0..x.ncols())
        .map(|j| {
            (0..sigma.len())
                .map(|k| v_t[(k, j)] * v_t[(k, j)] / (sigma[k] * sigma[k]))
                .sum()
        })
        .collect();
    (condition, vifs)
}

/// The matrix whose columns are `columns` (all of one length; none gives a 0-column matrix).
fn matrix_of<'a>(columns: impl Iterator<Item = &'a DVector<f64>>) -> DMatrix<f64> {
    let columns: Vec<&DVector<f64>> = columns.collect();
    let rows = columns.first().map_or(0, |c| c.len());
    DMatrix::from_fn(rows, columns.len(), |i, j| columns[j][i])
}

/// The least-squares solution of `x·β ≈ y` by SVD, singular values below
/// [`RANK_TOLERANCE`] of the largest treated as zero (β = 0 for no columns).
fn solve(x: &DMatrix<f64>, y: &DVector<f64>) -> DVector<f64> {
    if x.ncols() == 0 {
        return DVector::zeros(0);
    }
    let svd = x.clone().svd(true, true);
    let eps = RANK_TOLERANCE * svd.singular_values.max();
    // Both factors were computed, the only way `solve` can fail.
    svd.solve(y, eps)
        .unwrap_or_else(|_| DVector::zeros(x.ncols()))
}

/// The mean and the (population) standard deviation; NaN for no values.
fn mean_and_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|u| (u - mean) * (u - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Serializes `None` and non-finite values as `null`.
fn option_finite_or_null<S: serde::Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(v) => crate::json_float::finite_or_null(v, s),
        None => s.serialize_none(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::params::ServoParams;
    use crate::sim::pid::{Pid, PidGains};

    /// A design whose columns are given directly (cycles = their length).
    fn design_of(columns: &[(Regressor, Vec<f64>)]) -> Design {
        let n = columns[0].1.len();
        let mut all = vec![vec![0.0; n]; Regressor::ALL.len()];
        for (r, values) in columns {
            all[r.index()] = values.clone();
        }
        Design { columns: all }
    }

    /// A deterministic, irregular sequence.
    fn wiggle(n: usize, a: f64, b: f64) -> Vec<f64> {
        (0..n)
            .map(|i| (a * i as f64).sin() + b * (i as f64 * 0.37).cos())
            .collect()
    }

    #[test]
    fn least_squares_recovers_known_coefficients() {
        let n = 200;
        let (e, v) = (wiggle(n, 0.3, 0.5), wiggle(n, 1.7, -0.2));
        let u: Vec<f64> = (0..n).map(|k| 3.0 * e[k] - 0.25 * v[k] + 7.0).collect();
        let design = design_of(&[
            (Regressor::Error, e),
            (Regressor::Constant, vec![1.0; n]),
            (Regressor::Velocity, v),
        ]);
        let regressors = [Regressor::Error, Regressor::Constant, Regressor::Velocity];
        let f = fit(&design, &u, &vec![true; n], &regressors, "test").expect("fits");
        assert!((f.coefficient(Regressor::Error).unwrap() - 3.0).abs() < 1e-12);
        assert!((f.coefficient(Regressor::Velocity).unwrap() + 0.25).abs() < 1e-12);
        assert!((f.coefficient(Regressor::Constant).unwrap() - 7.0).abs() < 1e-12);
        assert!((f.r_squared.unwrap() - 1.0).abs() < 1e-12);
        assert!(f.dropped.is_empty());
        assert!(!f.ill_conditioned && f.condition_number < 10.0, "{f:?}");
        assert_eq!(f.gains.kp, f.coefficient(Regressor::Error));
        assert_eq!(f.gains.ki, None);
        assert!((f.fitted[17] - u[17]).abs() < 1e-12);
    }

    #[test]
    fn rank_deficient_design_drops_and_names_aliases() {
        let n = 100;
        let e = wiggle(n, 0.3, 0.5);
        // V = 2e + 1 exactly: in the span of e and the constant. P[k-1] ≡ 0.
        let v: Vec<f64> = e.iter().map(|x| 2.0 * x + 1.0).collect();
        let u: Vec<f64> = e.iter().map(|x| 5.0 * x - 1.0).collect();
        let design = design_of(&[
            (Regressor::Error, e),
            (Regressor::Constant, vec![1.0; n]),
            (Regressor::Velocity, v),
        ]);
        let regressors = [
            Regressor::Error,
            Regressor::Constant,
            Regressor::Velocity,
            Regressor::PositionOneBack,
        ];
        let f = fit(&design, &u, &vec![true; n], &regressors, "test").expect("fits");
        assert_eq!(
            f.dropped,
            vec![
                Dropped {
                    regressor: "V",
                    aliased_with: vec!["e", "constant"],
                },
                Dropped {
                    regressor: "P[k-1]",
                    aliased_with: vec![],
                },
            ]
        );
        assert_eq!(f.coefficient(Regressor::Velocity), None);
        assert!((f.coefficient(Regressor::Error).unwrap() - 5.0).abs() < 1e-12);
        assert!((f.coefficient(Regressor::Constant).unwrap() + 1.0).abs() < 1e-12);
    }

    #[test]
    fn nearly_collinear_columns_make_an_ill_conditioned_fit() {
        let n = 400;
        // e moves slowly: e[k-2] is e to within 1e-4 of its size, as in a
        // closed loop sampled at 1 ms.
        let e: Vec<f64> = (0..n).map(|k| (k as f64 * 1e-3).sin()).collect();
        let e2: Vec<f64> = (0..n).map(|k| if k < 2 { 0.0 } else { e[k - 2] }).collect();
        let v = wiggle(n, 1.7, -0.2);
        // u also holds a part no regressor spans, so the fit is not exact.
        let rest = wiggle(n, 2.9, 0.7);
        let u: Vec<f64> = (0..n).map(|k| 3.0 * e[k] + v[k] + 0.5 * rest[k]).collect();
        let exact: Vec<f64> = (0..n).map(|k| 3.0 * e[k] + v[k] + 0.5 * e2[k]).collect();
        let design = design_of(&[
            (Regressor::Error, e),
            (Regressor::Velocity, v),
            (Regressor::ErrorTwoBack, e2),
        ]);
        let both = [
            Regressor::Error,
            Regressor::Velocity,
            Regressor::ErrorTwoBack,
        ];
        let f = fit(&design, &u, &vec![true; n], &both, "test").expect("fits");
        assert!(f.dropped.is_empty(), "close, but not aliased: {f:?}");
        assert!(
            f.condition_number > CONDITION_LIMIT && f.ill_conditioned,
            "{f:?}"
        );
        let inflated: Vec<&str> = f.most_inflated().iter().map(|c| c.regressor).collect();
        assert_eq!(inflated.len(), 2);
        assert!(
            inflated.contains(&"e") && inflated.contains(&"e[k-2]"),
            "{inflated:?}"
        );
        let v_vif = f.coefficients[1].vif.unwrap();
        assert!(v_vif < 2.0 && f.coefficients[0].vif.unwrap() > 1e3, "{f:?}");
        // The same columns fitting u exactly: the coefficients come back, κ or not.
        let x = fit(&design, &exact, &vec![true; n], &both, "test").expect("fits");
        assert!(x.exact && !x.ill_conditioned && x.condition_number > CONDITION_LIMIT);
        assert!(
            (x.coefficient(Regressor::ErrorTwoBack).unwrap() - 0.5).abs() < 1e-6,
            "{x:?}"
        );
        // Without the near copy the same data fit well conditioned.
        let one = [Regressor::Error, Regressor::Velocity];
        let g = fit(&design, &u, &vec![true; n], &one, "test").expect("fits");
        assert!(!g.ill_conditioned, "{g:?}");
    }

    #[test]
    fn degenerate_inputs_are_errors_or_undefined() {
        let design = design_of(&[(Regressor::Error, vec![1.0, 2.0, 3.0])]);
        let few = fit(&design, &[1.0; 3], &[true; 3], &Regressor::ALL, "test");
        assert!(matches!(few, Err(ExplainError::TooFewRows { rows: 3, .. })));
        let regressors = [Regressor::Error, Regressor::Constant];
        let constant = fit(&design, &[4.0; 3], &[true; 3], &regressors, "test").expect("fits");
        assert_eq!(constant.r_squared, None, "a constant u has no variance");
        let nan = fit(
            &design,
            &[1.0, f64::NAN, 2.0],
            &[true; 3],
            &regressors,
            "test",
        );
        assert!(matches!(nan, Err(ExplainError::NonFinite { .. })));
    }

    #[test]
    fn the_pid_explains_as_its_own_gains() {
        let scenario = Scenario::new(&ServoParams::default()).expect("default scenario");
        let gains = PidGains::from_settling_time(0.57, &scenario.params().plant);
        let pid = Pid::new(gains, scenario.params().clock.control_period);
        let x = explain(&scenario, pid).expect("explains");
        assert_eq!(x.saturated_cycles, 0);
        assert!(
            !x.pid_only.ill_conditioned,
            "{:?}",
            x.pid_only.condition_number
        );
        for f in [&x.pid_only, &x.all] {
            let g = f.gains;
            assert!((g.kp.unwrap() / gains.kp - 1.0).abs() < 1e-6, "{g:?}");
            assert!((g.ki.unwrap() / gains.ki - 1.0).abs() < 1e-6, "{g:?}");
            assert!((g.kd.unwrap() / gains.kd - 1.0).abs() < 1e-6, "{g:?}");
            assert!(f.r_squared.unwrap() > 1.0 - 1e-12);
        }
        // The paper's picture: inside the windows u settles at ± the friction.
        let [up, down] = x.window_control[..] else {
            panic!("two windows: {:?}", x.window_control)
        };
        assert_eq!((up.from, up.to, up.cycles), (2.0, 5.0, 3000));
        assert_eq!((down.from, down.to, down.cycles), (7.0, 10.0, 2999));
        assert!((up.mean - 1.52).abs() < 1e-3 && (down.mean + 1.52).abs() < 1e-3);
    }

    #[test]
    fn overlapping_windows_count_once() {
        let mut params = ServoParams::default();
        params.trajectory.windows = Some(vec![[4.0, 6.0], [2.0, 5.0]]);
        let scenario = Scenario::new(&params).expect("scenario");
        let x = explain(
            &scenario,
            BreaksAfter {
                cycle: 0,
                limit: usize::MAX,
            },
        )
        .expect("explains");
        let [w] = x.window_control[..] else {
            panic!("one merged window: {:?}", x.window_control)
        };
        assert_eq!((w.from, w.to, w.cycles), (2.0, 6.0, 4000));
        assert_eq!(x.windows.rows, 4000);
    }

    /// A P law whose output turns NaN after `limit` cycles.
    struct BreaksAfter {
        cycle: usize,
        limit: usize,
    }

    impl Controller for BreaksAfter {
        fn reset(&mut self) {
            self.cycle = 0;
        }

        fn step(&mut self, s: &Signals) -> f64 {
            self.cycle += 1;
            if self.cycle > self.limit {
                f64::NAN
            } else {
                600.0 * (s.r - s.p)
            }
        }
    }

    #[test]
    fn a_non_finite_control_is_an_invalid_controller() {
        let scenario = Scenario::new(&ServoParams::default()).expect("default scenario");
        let err = explain(&scenario, BreaksAfter { cycle: 0, limit: 3 }).expect_err("invalid");
        assert!(
            matches!(err, ExplainError::InvalidController { cycle: 3, t: 0.003, value } if value.is_nan()),
            "{err:?}"
        );
    }
}
