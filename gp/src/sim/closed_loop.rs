//! The closed loop (docs/model.md §3): controllers on one [`Scenario`], one loop or
//! many in lockstep, by one loop body.
//!
//! For k = 0 … K−1: sample the plant (p_k, v_k, a_k); condition the samples
//! (P_k, V_k, A_k); evaluate the controller on (R_k, C_k = u*_{k−1}, P_k,
//! V_k, A_k) with C_0 = 0; clamp to the control range; advance the plant N
//! sub-steps under F = K·u*_k. After the last cycle the plant is sampled once
//! more (p_K). The squared error of a windowed k uses the true position p_k.
//!
//! The loop runs up to L loops side by side ([`LaneControllers`], plants in
//! a [`LanePlant`]): [`simulate`] and [`simulate_traced`] are one lane on the
//! baseline kernel, [`simulate_lanes`] and [`simulate_group`] [`LANES`] lanes
//! on the best kernel of the CPU. The plant's sub-step is the same function
//! on every kernel, so every lane computes exactly the bits of [`simulate`].
//! The sensors, the scores and the controllers stay per lane.
//!
//! Choices the paper leaves open (docs/model.md lists them all):
//! - A non-finite raw control stops the run at once (`valid = false`,
//!   `j = mse = +∞`, the zero crossings and direction changes counted so
//!   far). In lockstep the stopped lane's plant keeps running with zero
//!   force and is ignored.
//! - The trace has K + 1 rows, k = 0..=K. The row of k = K shows p_K and its
//!   sensor reading, with `control` the control still held by the ZOH
//!   (u*_{K−1}). If the run stops at a non-finite raw control, the last row is
//!   that cycle with `control` the raw value (NaN or ±∞) and the trace ends there.
//! - In the trace CSV, numbers use the shortest text that reads back as the
//!   same value ([`CsvNumber`]: `2.5e-12` for tiny ones; `NaN`, `inf`, `-inf`
//!   for non-finite values).

use std::io::Write;

use codegen::{Controller, Signals};

use crate::sim::fitness::{Outcome, Score};
use crate::sim::plant::{Kernel, LanePlant, PlantState};
use crate::sim::scenario::Scenario;
use crate::sim::sensor::Sensor;

/// Loops simulated in lockstep per call (enough independent chains to fill the vector units).
pub const LANES: usize = 32;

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

/// The controllers of up to [`LANES`] lanes, stepped together once per
/// control cycle (so that one compiled function can serve several lanes).
pub trait LaneControllers {
    /// Number of lanes.
    fn lanes(&self) -> usize;
    /// Back to cycle 0 (zero delay state) on every lane.
    fn reset(&mut self);
    /// Control cycle `cycle` (0, 1, … after a reset): sets `outputs[lane]`
    /// from `inputs[lane]` for every lane not `done` (a done lane's output
    /// may be computed anyway; it is ignored, and its inputs are stale).
    fn step(&mut self, cycle: usize, inputs: &[Signals], done: &[bool], outputs: &mut [f64]);
}

impl<C: Controller> LaneControllers for [C] {
    fn lanes(&self) -> usize {
        self.len()
    }

    fn reset(&mut self) {
        self.iter_mut().for_each(|c| c.reset());
    }

    #[inline]
    fn step(&mut self, _cycle: usize, inputs: &[Signals], done: &[bool], outputs: &mut [f64]) {
        for (lane, controller) in self.iter_mut().enumerate() {
            if !done[lane] {
                outputs[lane] = controller.step(&inputs[lane]);
            }
        }
    }
}

/// One controller as a group of one lane (the scalar loop), unsized ones included.
struct OneLane<'a, C: ?Sized>(&'a mut C);

impl<C: Controller + ?Sized> LaneControllers for OneLane<'_, C> {
    fn lanes(&self) -> usize {
        1
    }

    fn reset(&mut self) {
        self.0.reset();
    }

    #[inline]
    fn step(&mut self, _cycle: usize, inputs: &[Signals], done: &[bool], outputs: &mut [f64]) {
        if !done[0] {
            outputs[0] = self.0.step(&inputs[0]);
        }
    }
}

/// Runs `ctrl` on the scenario (calling `ctrl.reset()` first) and scores it.
pub fn simulate<C: Controller + ?Sized>(scn: &Scenario, ctrl: &mut C) -> Outcome {
    let [outcome] = run::<1, _>(scn, &mut OneLane(ctrl), Kernel::Baseline, |_, _| {});
    outcome
}

/// Like [`simulate`], also returning the trace (K + 1 rows; see the module docs).
pub fn simulate_traced<C: Controller + ?Sized>(
    scn: &Scenario,
    ctrl: &mut C,
) -> (Outcome, Vec<TraceRow>) {
    let mut rows = Vec::with_capacity(scn.cycles() + 1);
    let [outcome] = run::<1, _>(scn, &mut OneLane(ctrl), Kernel::Baseline, |_, row| {
        rows.push(row)
    });
    (outcome, rows)
}

/// Simulates every controller on `scn` (resetting each first), [`LANES`] at a
/// time in lockstep; the outcomes are bit-identical to [`simulate`].
pub fn simulate_lanes<C: Controller>(scn: &Scenario, controllers: &mut [C]) -> Vec<Outcome> {
    simulate_lanes_with(scn, controllers, Kernel::detect())
}

/// [`simulate_lanes`] with a chosen kernel (for measurements and tests).
pub fn simulate_lanes_with<C: Controller>(
    scn: &Scenario,
    controllers: &mut [C],
    kernel: Kernel,
) -> Vec<Outcome> {
    let mut outcomes = Vec::with_capacity(controllers.len());
    for chunk in controllers.chunks_mut(LANES) {
        let lanes = chunk.len();
        outcomes.extend_from_slice(&run::<LANES, _>(scn, chunk, kernel, |_, _| {})[..lanes]);
    }
    outcomes
}

/// Simulates one group of at most [`LANES`] lanes in lockstep (resetting
/// it first); outcome `i` is lane `i`'s, bit-identical to [`simulate`] of
/// that lane's controller.
///
/// # Panics
/// If the group has more than [`LANES`] lanes.
pub fn simulate_group<G: LaneControllers + ?Sized>(scn: &Scenario, group: &mut G) -> Vec<Outcome> {
    let lanes = group.lanes();
    assert!(lanes <= LANES, "a lane group holds at most {LANES} lanes");
    run::<LANES, G>(scn, group, Kernel::detect(), |_, _| {})[..lanes].to_vec()
}

/// The loop of docs/model.md §3 for the `controllers.lanes() ≤ L` lanes of a group;
/// `observe(lane, row)` sees every trace row (a no-op closure compiles away).
/// Outcome `i < controllers.lanes()` is lane `i`'s; the others are unused.
#[inline]
fn run<const L: usize, G: LaneControllers + ?Sized>(
    scn: &Scenario,
    controllers: &mut G,
    kernel: Kernel,
    mut observe: impl FnMut(usize, TraceRow),
) -> [Outcome; L] {
    let lanes = controllers.lanes();
    debug_assert!(lanes <= L);
    let params = scn.params();
    let control_period = params.clock.control_period;
    let substeps = params.clock.substeps;
    let (control_min, control_max) = (params.plant.control_min, params.plant.control_max);
    let gain = params.plant.gain;
    let reference = scn.reference();
    let in_window = scn.in_window();

    let mut plant = LanePlant::<L>::with_kernel(&params.plant, scn.substep(), kernel);
    let mut sensors: Vec<Sensor> = (0..lanes)
        .map(|_| Sensor::new(&params.sensor, control_period))
        .collect();
    let mut scores = vec![Score::new(params.fitness.direction_change_band); lanes];
    let mut applied = vec![0.0; lanes]; // C_0 = 0
    // A stopped lane's scores are frozen at its stop, which fixes its outcome.
    let mut stopped = vec![false; lanes];
    let mut active = lanes;
    let mut force = [0.0; L];
    let mut inputs = vec![Signals::default(); lanes];
    let mut raw = vec![0.0; lanes];
    controllers.reset();

    for (k, &r_k) in reference.iter().enumerate().take(scn.cycles()) {
        let windowed = in_window[k];
        for lane in 0..lanes {
            if stopped[lane] {
                continue;
            }
            let PlantState { p, v, a } = plant.state.lane(lane);
            let reading = sensors[lane].read(p, v, a);
            if windowed {
                scores[lane].add_error(r_k, p);
            }
            inputs[lane] = Signals {
                r: r_k,
                c: applied[lane],
                p: reading.p,
                v: reading.v,
                a: reading.a,
            };
        }
        controllers.step(k, &inputs, &stopped, &mut raw);
        for lane in 0..lanes {
            if stopped[lane] {
                continue;
            }
            let raw = raw[lane];
            let position = plant.state.p[lane];
            let row = |control| TraceRow {
                t: k as f64 * control_period,
                reference: r_k,
                position,
                measured: inputs[lane].p,
                error: r_k - position,
                control,
            };
            if !raw.is_finite() {
                observe(lane, row(raw));
                stopped[lane] = true;
                force[lane] = 0.0;
                active -= 1;
                continue;
            }
            let control = raw.clamp(control_min, control_max);
            scores[lane].add_control(control, windowed);
            observe(lane, row(control));
            force[lane] = gain * control;
            applied[lane] = control;
        }
        if active == 0 {
            break;
        }
        plant.advance(&force, substeps);
    }

    let k = scn.cycles();
    let mut outcomes = [Outcome::invalid(0, 0); L];
    for lane in 0..lanes {
        if stopped[lane] {
            outcomes[lane] = scores[lane].invalid();
            continue;
        }
        let PlantState { p, v, a } = plant.state.lane(lane);
        if in_window[k] {
            scores[lane].add_error(reference[k], p);
        }
        observe(
            lane,
            TraceRow {
                t: k as f64 * control_period,
                reference: reference[k],
                position: p,
                measured: sensors[lane].read(p, v, a).p,
                error: reference[k] - p,
                control: applied[lane],
            },
        );
        outcomes[lane] = scores[lane].finish(scn.window_len(), &params.fitness);
    }
    outcomes
}

/// Where the controls of two traces differ most.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ControlDifference {
    /// The cycle k.
    pub cycle: usize,
    /// t_k, seconds.
    pub t: f64,
    /// The control of the first trace, u*_k.
    pub a: f64,
    /// The control of the second trace.
    pub b: f64,
    /// |b − a|.
    pub difference: f64,
}

/// The largest |Δu| between the applied controls of two traces of one
/// scenario, over the cycles both reached with a finite control (the first
/// such cycle on a tie); `None` if there is none.
pub fn largest_control_difference(a: &[TraceRow], b: &[TraceRow]) -> Option<ControlDifference> {
    let mut largest: Option<ControlDifference> = None;
    for (cycle, (x, y)) in a.iter().zip(b).enumerate() {
        if !(x.control.is_finite() && y.control.is_finite()) {
            continue;
        }
        let difference = (y.control - x.control).abs();
        if largest.is_none_or(|l| difference > l.difference) {
            largest = Some(ControlDifference {
                cycle,
                t: x.t,
                a: x.control,
                b: y.control,
                difference,
            });
        }
    }
    largest
}

/// Writes a trace as CSV with the header `t,reference,position,measured,error,control`.
pub fn write_trace_csv(rows: &[TraceRow], w: &mut impl Write) -> std::io::Result<()> {
    writeln!(w, "t,reference,position,measured,error,control")?;
    for r in rows {
        let [t, reference, position, measured, error, control] =
            [r.t, r.reference, r.position, r.measured, r.error, r.control].map(CsvNumber);
        writeln!(w, "{t},{reference},{position},{measured},{error},{control}")?;
    }
    Ok(())
}

/// A number as CSV text: the shortest text that reads back as the same
/// `f64`, in exponent form (`2.5e-12`) when it is below 1e-5 or from 1e16
/// in magnitude, where plain digits would run to hundreds of zeros; `inf`,
/// `-inf` and `NaN` for non-finite values.
#[derive(Clone, Copy, Debug)]
pub struct CsvNumber(pub f64);

impl std::fmt::Display for CsvNumber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        let magnitude = x.abs();
        if x != 0.0 && x.is_finite() && !(1e-5..1e16).contains(&magnitude) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}
