//! The closed loop: one controller on one trajectory (SPEC §3).
//!
//! A [`Scenario`] is everything about a run that does not depend on the
//! controller, computed once: the parameters, the number of cycles K, the
//! reference samples `R_k = p_ref(k·Δ*)` for k = 0..=K and the fitness window.
//! [`simulate`] then runs, for k = 0 … K−1: sample the plant (p_k, v_k, a_k);
//! condition the samples (P_k, V_k, A_k); evaluate the controller on
//! (R_k, C_k = u*_{k−1}, P_k, V_k, A_k) with C_0 = 0; clamp to the control
//! range; advance the plant N sub-steps under F = K·u*_k. After the last cycle
//! the plant is sampled once more (p_K). The squared error of a windowed k uses
//! the true position p_k.
//!
//! Choices SPEC leaves open:
//! - K = T/Δ* must be within 1e-9 (relative) of an integer, else the scenario
//!   is rejected; the times are `t_k = k as f64 · Δ*` (no accumulation). K is
//!   at most [`MAX_CYCLES`], so a mistyped period is an error, not an out-of-memory abort.
//! - A non-finite raw control stops the run at once (`valid = false`,
//!   `j = mse = +∞`, the zero crossings counted so far).
//! - The trace has K + 1 rows, k = 0..=K. The row of k = K shows p_K and its
//!   sensor reading, with `control` the control still held by the ZOH
//!   (u*_{K−1}). If the run stops at a non-finite raw control, the last row is
//!   that cycle with `control` the raw value (NaN or ±∞) and the trace ends there.
//! - In the trace CSV, numbers use Rust's shortest round-trip formatting
//!   (`NaN`, `inf`, `-inf` for non-finite values).

use std::io::Write;
use std::ops::RangeInclusive;

use codegen::{Controller, Signals};

pub use crate::sim::fitness::Outcome;
use crate::sim::fitness::{Score, WindowError, window_indices};
use crate::sim::params::{ParamError, ServoParams, validate_windows_within};
use crate::sim::plant::Plant;
use crate::sim::sensor::Sensor;
use crate::sim::trajectory::{Trajectory, TrajectoryError};

/// The longest run a scenario accepts, in control cycles (10⁸: 28 hours at 1 ms,
/// about 1 GB of precomputed samples).
pub const MAX_CYCLES: usize = 100_000_000;

/// Why a scenario could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A parameter is out of its domain.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The trajectory could not be loaded.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The trajectory is not a whole number of control periods long.
    #[error(
        "the trajectory lasts {duration} s, which is {ratio} control periods of {control_period} s: \
         it must be a whole number of periods (at least one)"
    )]
    Duration {
        duration: f64,
        control_period: f64,
        ratio: f64,
    },
    /// The run would be longer than [`MAX_CYCLES`] control cycles (its samples would not fit in memory).
    #[error(
        "the trajectory lasts {duration} s = {cycles} control periods of {control_period} s, \
         more than the limit of {MAX_CYCLES}"
    )]
    TooManyCycles {
        duration: f64,
        control_period: f64,
        cycles: f64,
    },
    /// The fitness windows do not fit the run.
    #[error("servo.trajectory.windows: {0}")]
    Window(#[from] WindowError),
}

/// Everything about a run that does not depend on the controller.
#[derive(Clone, Debug)]
pub struct Scenario {
    params: ServoParams,
    trajectory: Trajectory,
    cycles: usize,
    substep: f64,
    /// R_k for k = 0..=K.
    reference: Vec<f64>,
    /// Whether the true position at k counts in the fitness, k = 0..=K.
    in_window: Vec<bool>,
    windows: Vec<RangeInclusive<usize>>,
    window_len: usize,
}

impl Scenario {
    /// Validates the parameters and loads the trajectory they name.
    pub fn new(params: &ServoParams) -> Result<Scenario, SimError> {
        params.validate()?;
        let trajectory = Trajectory::from_params(&params.trajectory)?;
        Scenario::with_trajectory(params, trajectory)
    }

    /// A scenario on a given trajectory; `params.trajectory.kind`, `slope` and
    /// `csv` are ignored, `params.trajectory.windows` still applies (`None` =
    /// the trajectory's default windows).
    pub fn with_trajectory(params: &ServoParams, traj: Trajectory) -> Result<Scenario, SimError> {
        params.validate_loop()?;
        let control_period = params.clock.control_period;
        let duration = traj.duration();
        let ratio = duration / control_period;
        let cycles = ratio.round();
        if !(cycles >= 1.0 && (ratio - cycles).abs() <= 1e-9 * cycles) {
            return Err(SimError::Duration {
                duration,
                control_period,
                ratio,
            });
        }
        if cycles > MAX_CYCLES as f64 {
            return Err(SimError::TooManyCycles {
                duration,
                control_period,
                cycles,
            });
        }
        let cycles = cycles as usize;
        let windows = match &params.trajectory.windows {
            Some(w) => {
                validate_windows_within(w, duration)?;
                w.clone()
            }
            None => traj.default_windows(),
        };
        let windows = window_indices(&windows, control_period, cycles)?;
        let mut in_window = vec![false; cycles + 1];
        for range in &windows {
            in_window[range.clone()].fill(true);
        }
        let window_len = windows.iter().map(|r| r.end() - r.start() + 1).sum();
        let reference = (0..=cycles)
            .map(|k| traj.reference(k as f64 * control_period))
            .collect();
        Ok(Scenario {
            params: params.clone(),
            trajectory: traj,
            cycles,
            substep: control_period / f64::from(params.clock.substeps),
            reference,
            in_window,
            windows,
            window_len,
        })
    }

    /// The parameters of the run.
    pub fn params(&self) -> &ServoParams {
        &self.params
    }

    /// The trajectory.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// K, the number of control cycles.
    pub fn cycles(&self) -> usize {
        self.cycles
    }

    /// |W|, the number of samples in the fitness windows.
    pub fn window_len(&self) -> usize {
        self.window_len
    }

    /// The fitness window as sorted, disjoint inclusive ranges of k within 0..=K.
    pub fn window_ranges(&self) -> &[RangeInclusive<usize>] {
        &self.windows
    }

    /// The reference samples R_k, k = 0..=K.
    pub fn reference(&self) -> &[f64] {
        &self.reference
    }

    /// Δ = Δ*/N, the plant integration step in seconds.
    pub fn substep(&self) -> f64 {
        self.substep
    }
}

/// One row of a trace: cycle k as the loop saw it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TraceRow {
    /// t_k = k·Δ*, seconds.
    pub t: f64,
    /// R_k.
    pub reference: f64,
    /// The true position p_k.
    pub position: f64,
    /// The sensor reading P_k.
    pub measured: f64,
    /// R_k − p_k.
    pub error: f64,
    /// The applied control u*_k (see the module docs for the last row).
    pub control: f64,
}

/// Runs `ctrl` on the scenario (calling `ctrl.reset()` first) and scores it.
pub fn simulate<C: Controller + ?Sized>(scn: &Scenario, ctrl: &mut C) -> Outcome {
    run(scn, ctrl, |_| {})
}

/// Like [`simulate`], also returning the trace (K + 1 rows; see the module docs).
pub fn simulate_traced<C: Controller + ?Sized>(
    scn: &Scenario,
    ctrl: &mut C,
) -> (Outcome, Vec<TraceRow>) {
    let mut rows = Vec::with_capacity(scn.cycles + 1);
    let outcome = run(scn, ctrl, |row| rows.push(row));
    (outcome, rows)
}

/// The loop of SPEC §3, with an observer for the trace (a no-op closure
/// compiles away in [`simulate`]).
#[inline]
fn run<C: Controller + ?Sized>(
    scn: &Scenario,
    ctrl: &mut C,
    mut observe: impl FnMut(TraceRow),
) -> Outcome {
    let params = &scn.params;
    let control_period = params.clock.control_period;
    let substeps = params.clock.substeps;
    let (control_min, control_max) = (params.plant.control_min, params.plant.control_max);
    let mut plant = Plant::new(&params.plant, scn.substep);
    let mut sensor = Sensor::new(&params.sensor, control_period);
    let mut score = Score::new();
    let mut applied = 0.0; // C_0 = 0
    ctrl.reset();

    for k in 0..scn.cycles {
        let state = plant.state;
        let reading = sensor.read(state.p, state.v, state.a);
        let reference = scn.reference[k];
        if scn.in_window[k] {
            score.add_error(reference, state.p);
        }
        let raw = ctrl.step(&Signals {
            r: reference,
            c: applied,
            p: reading.p,
            v: reading.v,
            a: reading.a,
        });
        if !raw.is_finite() {
            observe(TraceRow {
                t: k as f64 * control_period,
                reference,
                position: state.p,
                measured: reading.p,
                error: reference - state.p,
                control: raw,
            });
            return Outcome::invalid(score.zero_crossings());
        }
        let control = raw.clamp(control_min, control_max);
        score.add_control(control);
        observe(TraceRow {
            t: k as f64 * control_period,
            reference,
            position: state.p,
            measured: reading.p,
            error: reference - state.p,
            control,
        });
        plant.advance(params.plant.gain * control, substeps);
        applied = control;
    }

    let k = scn.cycles;
    let state = plant.state;
    let reference = scn.reference[k];
    if scn.in_window[k] {
        score.add_error(reference, state.p);
    }
    observe(TraceRow {
        t: k as f64 * control_period,
        reference,
        position: state.p,
        measured: sensor.read(state.p, state.v, state.a).p,
        error: reference - state.p,
        control: applied,
    });
    score.finish(scn.window_len, &params.fitness)
}

/// Writes a trace as CSV with the header `t,reference,position,measured,error,control`.
pub fn write_trace_csv(rows: &[TraceRow], w: &mut impl Write) -> std::io::Result<()> {
    writeln!(w, "t,reference,position,measured,error,control")?;
    for r in rows {
        writeln!(
            w,
            "{},{},{},{},{},{}",
            r.t, r.reference, r.position, r.measured, r.error, r.control
        )?;
    }
    Ok(())
}
