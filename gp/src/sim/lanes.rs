//! Many closed loops in lockstep: L controllers on one [`Scenario`], their
//! plants advanced side by side by [`LanePlant`] (the one sub-step of
//! [`crate::sim::plant`]), so every lane computes exactly the bits the scalar
//! [`crate::sim::closed_loop::simulate`] computes. The sensors, the scores
//! and the controllers stay per lane and reuse the scalar code.
//!
//! A lane whose controller produces a non-finite control stops (J = +∞, as in
//! the scalar loop); its plant keeps running with zero force and is ignored.

use codegen::{Controller, Signals};

use crate::sim::closed_loop::Scenario;
use crate::sim::fitness::{Outcome, Score};
use crate::sim::plant::{Kernel, LanePlant};
use crate::sim::sensor::Sensor;

/// Loops simulated in lockstep per call (enough independent chains to fill the vector units).
pub const LANES: usize = 32;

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

/// Simulates every controller on `scn` (resetting each first), [`LANES`] at a
/// time in lockstep; the outcomes are bit-identical to [`crate::sim::closed_loop::simulate`].
pub fn simulate_lanes<C: Controller>(scn: &Scenario, controllers: &mut [C]) -> Vec<Outcome> {
    simulate_lanes_with(scn, controllers, Kernel::detect())
}

/// [`simulate_lanes`] with a chosen kernel (for measurements and tests).
pub fn simulate_lanes_with<C: Controller>(
    scn: &Scenario,
    controllers: &mut [C],
    kernel: Kernel,
) -> Vec<Outcome> {
    let in_window = window_mask(scn);
    let mut outcomes = Vec::with_capacity(controllers.len());
    for chunk in controllers.chunks_mut(LANES) {
        outcomes.extend(run_chunk::<LANES, _>(scn, &in_window, chunk, kernel));
    }
    outcomes
}

/// Simulates one group of at most [`LANES`] lanes in lockstep (resetting
/// it first); outcome `i` is lane `i`'s, bit-identical to
/// [`crate::sim::closed_loop::simulate`] of that lane's controller.
///
/// # Panics
/// If the group has more than [`LANES`] lanes.
pub fn simulate_group<G: LaneControllers + ?Sized>(scn: &Scenario, group: &mut G) -> Vec<Outcome> {
    assert!(
        group.lanes() <= LANES,
        "a lane group holds at most {LANES} lanes"
    );
    run_chunk::<LANES, G>(scn, &window_mask(scn), group, Kernel::detect())
}

/// Whether sample k counts in the fitness, k = 0..=K.
fn window_mask(scn: &Scenario) -> Vec<bool> {
    let mut mask = vec![false; scn.cycles() + 1];
    for range in scn.window_ranges() {
        mask[range.clone()].fill(true);
    }
    mask
}

/// The closed loop of [`crate::sim`] for up to L controllers at once.
fn run_chunk<const L: usize, G: LaneControllers + ?Sized>(
    scn: &Scenario,
    in_window: &[bool],
    controllers: &mut G,
    kernel: Kernel,
) -> Vec<Outcome> {
    let lanes = controllers.lanes();
    debug_assert!(lanes <= L);
    let params = scn.params();
    let control_period = params.clock.control_period;
    let substeps = params.clock.substeps;
    let (control_min, control_max) = (params.plant.control_min, params.plant.control_max);
    let gain = params.plant.gain;
    let reference = scn.reference();

    let mut plant = LanePlant::<L>::with_kernel(&params.plant, scn.substep(), kernel);
    let mut sensors: Vec<Sensor> = (0..lanes)
        .map(|_| Sensor::new(&params.sensor, control_period))
        .collect();
    let mut scores = vec![Score::new(); lanes];
    let mut applied = vec![0.0; lanes];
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
            let (p, v, a) = (
                plant.state.p[lane],
                plant.state.v[lane],
                plant.state.a[lane],
            );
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
            if !raw.is_finite() {
                stopped[lane] = true;
                force[lane] = 0.0;
                active -= 1;
                continue;
            }
            let control = raw.clamp(control_min, control_max);
            scores[lane].add_control(control);
            force[lane] = gain * control;
            applied[lane] = control;
        }
        if active == 0 {
            break;
        }
        plant.advance(&force, substeps);
    }

    let k = scn.cycles();
    (0..lanes)
        .map(|lane| {
            if stopped[lane] {
                return Outcome::invalid(scores[lane].zero_crossings());
            }
            if in_window[k] {
                scores[lane].add_error(reference[k], plant.state.p[lane]);
            }
            scores[lane].finish(scn.window_len(), &params.fitness)
        })
        .collect()
}
