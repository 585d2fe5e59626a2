//! Many closed loops in lockstep: the plant of L controllers advanced side by side.
//!
//! One plant sub-step is a serial dependency chain, so a single loop keeps a
//! core mostly idle; running L independent loops together lets the compiler
//! turn the sub-step into vector code (PERF.md). This module simulates up to
//! [`LANES`] controllers at once on the same [`Scenario`]: the plant state is
//! kept as arrays of lanes and advanced by a branch-free copy of
//! [`crate::sim::plant::substep`] (same operations in the same order, selects in
//! place of branches, the same [`crate::sim::mathfn::exp`]), so every lane computes
//! exactly the bits the scalar [`crate::sim::closed_loop::simulate`] computes. The sensors,
//! the scores and the controllers stay per lane and reuse the scalar code.
//!
//! The vector kernel is compiled three times, for AVX-512, for AVX2+FMA and
//! for the baseline target, and chosen at run time. Enabling FMA never changes
//! a result: Rust does not contract `a*b + c` into a fused multiply-add.
//!
//! A lane whose controller produces a non-finite control stops (J = +∞, as in
//! the scalar loop); its plant keeps running with zero force and is ignored.

use codegen::{Controller, Signals};

use crate::sim::closed_loop::Scenario;
use crate::sim::fitness::{Outcome, Score};
use crate::sim::mathfn;
use crate::sim::params::PlantParams;
use crate::sim::sensor::Sensor;

/// Loops simulated in lockstep per call (enough independent chains to fill the vector units).
pub const LANES: usize = 32;

/// The plant constants of the sub-step, hoisted out of the loop.
#[derive(Clone, Copy, Debug)]
struct PlantConsts {
    stick_band: f64,
    static_friction: f64,
    coulomb_friction: f64,
    /// F_s − F_c, computed exactly as the scalar code does.
    stribeck_drop: f64,
    viscous_friction: f64,
    stribeck_velocity: f64,
    inertia: f64,
    step: f64,
}

impl PlantConsts {
    fn new(p: &PlantParams, step: f64) -> PlantConsts {
        PlantConsts {
            stick_band: p.stick_band,
            static_friction: p.static_friction,
            coulomb_friction: p.coulomb_friction,
            stribeck_drop: p.static_friction - p.coulomb_friction,
            viscous_friction: p.viscous_friction,
            stribeck_velocity: p.stribeck_velocity,
            inertia: p.inertia,
            step,
        }
    }
}

/// The plant states of L loops, one array per state variable.
#[derive(Clone, Copy, Debug)]
pub struct LaneState<const L: usize> {
    /// Positions p.
    pub p: [f64; L],
    /// Velocities v.
    pub v: [f64; L],
    /// Accelerations of the last sub-step, a_prev.
    pub a: [f64; L],
}

impl<const L: usize> Default for LaneState<L> {
    fn default() -> Self {
        LaneState {
            p: [0.0; L],
            v: [0.0; L],
            a: [0.0; L],
        }
    }
}

/// `sgn` with `sgn(0) = sgn(NaN) = 0`, as selects.
#[inline(always)]
fn sgn(x: f64) -> f64 {
    let pos = if x > 0.0 { 1.0 } else { 0.0 };
    if x < 0.0 { -1.0 } else { pos }
}

/// `n` sub-steps of every lane under per-lane forces held constant; the body
/// is [`crate::sim::plant::substep`] written with selects.
///
/// Two exact shortcuts avoid the slow vector divisions:
/// - `UNIT_INERTIA`: with I = 1, `a/I` is `a` bit for bit, so it is not divided.
/// - `FMA_QUOTIENT`: `x = v/v_s` is computed as `q = v·(1/v_s)` refined by one
///   fused-multiply-add Newton step (Markstein), which is the correctly
///   rounded quotient whenever v is a normal number not near the underflow
///   threshold; below that (|v| < 1e−280) x² is so small that e^(−x²) is
///   exactly 1 either way, and x is used nowhere else. The tests compare it
///   with the true quotient on millions of arguments.
#[inline(always)]
fn advance_generic<const L: usize, const UNIT_INERTIA: bool, const FMA_QUOTIENT: bool>(
    s: &mut LaneState<L>,
    force: &[f64; L],
    c: &PlantConsts,
    n: u32,
) {
    let (mut p, mut v, mut a) = (s.p, s.v, s.a);
    let inverse_velocity = 1.0 / c.stribeck_velocity;
    for _ in 0..n {
        for i in 0..L {
            let (vi, f) = (v[i], force[i]);
            let in_band = vi.abs() < c.stick_band;
            let stuck = in_band & (f.abs() <= c.static_friction);
            let x = if FMA_QUOTIENT {
                fma_quotient(vi, c.stribeck_velocity, inverse_velocity)
            } else {
                vi / c.stribeck_velocity
            };
            let stribeck = (c.coulomb_friction
                + c.stribeck_drop * mathfn::exp(-(x * x))
                + c.viscous_friction * vi.abs())
                * sgn(vi);
            let friction = if in_band {
                c.static_friction * sgn(f)
            } else {
                stribeck
            };
            let acc = if UNIT_INERTIA {
                f - friction
            } else {
                (f - friction) / c.inertia
            };
            let v_slide = vi + (a[i] + acc) * c.step / 2.0;
            let v_next = if stuck { 0.0 } else { v_slide };
            a[i] = if stuck { 0.0 } else { acc };
            p[i] += (vi + v_next) * c.step / 2.0;
            v[i] = v_next;
        }
    }
    *s = LaneState { p, v, a };
}

/// `a/b` from `inverse = 1/b` (correctly rounded): `q = a·inverse`, the exact
/// remainder `r = a − b·q` by FMA, then `q + r·inverse` rounded once.
#[inline(always)]
pub fn fma_quotient(a: f64, b: f64, inverse: f64) -> f64 {
    let q = a * inverse;
    let r = (-q).mul_add(b, a);
    r.mul_add(inverse, q)
}

/// [`advance_generic`] compiled for AVX-512 (which includes FMA).
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn advance_avx512<const L: usize, const UNIT_INERTIA: bool>(
    s: &mut LaneState<L>,
    force: &[f64; L],
    c: &PlantConsts,
    n: u32,
) {
    advance_generic::<L, UNIT_INERTIA, true>(s, force, c, n)
}

/// [`advance_generic`] compiled for AVX2 and FMA (used only where written as `mul_add`).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn advance_avx2<const L: usize, const UNIT_INERTIA: bool>(
    s: &mut LaneState<L>,
    force: &[f64; L],
    c: &PlantConsts,
    n: u32,
) {
    advance_generic::<L, UNIT_INERTIA, true>(s, force, c, n)
}

/// The instruction set the lane kernel runs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// AVX-512F vectors (8 lanes per register).
    Avx512,
    /// AVX2 vectors (4 lanes per register).
    Avx2,
    /// Whatever the baseline target offers (SSE2 on x86-64).
    Baseline,
}

impl Kernel {
    /// The best kernel this CPU supports.
    pub fn detect() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Kernel::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Kernel::Avx2;
            }
        }
        Kernel::Baseline
    }

    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Avx512 => "avx512f",
            Kernel::Avx2 => "avx2+fma",
            Kernel::Baseline => "baseline",
        }
    }
}

/// A lockstep plant of L loops with a fixed kernel.
#[derive(Clone, Debug)]
pub struct LanePlant<const L: usize> {
    consts: PlantConsts,
    kernel: Kernel,
    /// The states of the L loops.
    pub state: LaneState<L>,
}

impl<const L: usize> LanePlant<L> {
    /// L plants at rest with step `step`, using the best kernel of this CPU.
    pub fn new(params: &PlantParams, step: f64) -> LanePlant<L> {
        LanePlant::with_kernel(params, step, Kernel::detect())
    }

    /// Like [`LanePlant::new`] with a given kernel; a kernel the CPU lacks falls back to the baseline.
    pub fn with_kernel(params: &PlantParams, step: f64, kernel: Kernel) -> LanePlant<L> {
        let supported = Kernel::detect();
        let kernel = match (kernel, supported) {
            (Kernel::Avx512, Kernel::Avx512) => Kernel::Avx512,
            (Kernel::Avx2, Kernel::Avx512 | Kernel::Avx2) => Kernel::Avx2,
            _ => Kernel::Baseline,
        };
        LanePlant {
            consts: PlantConsts::new(params, step),
            kernel,
            state: LaneState::default(),
        }
    }

    /// The kernel in use.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// `n` sub-steps of every lane under the per-lane forces.
    #[inline]
    pub fn advance(&mut self, force: &[f64; L], n: u32) {
        let (s, c) = (&mut self.state, &self.consts);
        let unit = c.inertia == 1.0;
        match (self.kernel, unit) {
            // SAFETY: `with_kernel` only selects a kernel the CPU supports.
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx512, true) => unsafe { advance_avx512::<L, true>(s, force, c, n) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx512, false) => unsafe { advance_avx512::<L, false>(s, force, c, n) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx2, true) => unsafe { advance_avx2::<L, true>(s, force, c, n) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx2, false) => unsafe { advance_avx2::<L, false>(s, force, c, n) },
            (_, true) => advance_generic::<L, true, false>(s, force, c, n),
            (_, false) => advance_generic::<L, false, false>(s, force, c, n),
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::plant::{PlantState, substep};

    fn kernels() -> Vec<Kernel> {
        let mut k = vec![Kernel::Baseline];
        match Kernel::detect() {
            Kernel::Avx512 => k.extend([Kernel::Avx2, Kernel::Avx512]),
            Kernel::Avx2 => k.push(Kernel::Avx2),
            Kernel::Baseline => {}
        }
        k
    }

    #[test]
    fn lane_substep_matches_scalar_bitwise() {
        let heavy = PlantParams {
            inertia: 2.5,
            stribeck_velocity: 0.07,
            ..PlantParams::default()
        };
        for params in [PlantParams::default(), heavy] {
            check_lanes_against_scalar(&params);
        }
    }

    fn check_lanes_against_scalar(params: &PlantParams) {
        let step = 1e-4;
        // States around the stick band, sliding, breaking away, and extreme forces.
        let velocities = [
            0.0, 0.005, -0.005, 0.0099999, 0.01, -0.01, 0.05, -0.3, 0.62, 2.0, -7.5, 1e-300,
        ];
        let forces = [
            0.0, 1.0, -1.0, 2.999, 3.0, -3.0, 3.0000001, 10.0, -10.0, 0.5, -0.25, 6.0,
        ];
        for kernel in kernels() {
            let mut lanes = LanePlant::<16>::with_kernel(params, step, kernel);
            let mut scalar = [PlantState::default(); 16];
            let mut force = [0.0; 16];
            for i in 0..16 {
                let s = PlantState {
                    p: 0.1 * i as f64,
                    v: velocities[i % velocities.len()],
                    a: -1.5 + 0.25 * i as f64,
                };
                scalar[i] = s;
                lanes.state.p[i] = s.p;
                lanes.state.v[i] = s.v;
                lanes.state.a[i] = s.a;
                force[i] = forces[(i * 7) % forces.len()];
            }
            for round in 0..500 {
                if round % 50 == 0 {
                    force.rotate_left(1);
                }
                lanes.advance(&force, 10);
                for i in 0..16 {
                    for _ in 0..10 {
                        scalar[i] = substep(scalar[i], force[i], params, step);
                    }
                    assert_eq!(
                        (
                            lanes.state.p[i].to_bits(),
                            lanes.state.v[i].to_bits(),
                            lanes.state.a[i].to_bits()
                        ),
                        (
                            scalar[i].p.to_bits(),
                            scalar[i].v.to_bits(),
                            scalar[i].a.to_bits()
                        ),
                        "kernel {kernel:?}, lane {i}, round {round}"
                    );
                }
            }
        }
    }

    #[test]
    fn fma_quotient_is_the_correctly_rounded_quotient() {
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for b in [0.1, 0.05, 0.3, 1.0 / 3.0, 7.0, 1e-3] {
            let inverse = 1.0 / b;
            for i in 0..2_000_000u32 {
                let bits = next();
                // Half the samples over the whole usable range, half where servo velocities live.
                let a = if i % 2 == 0 {
                    let mantissa = f64::from_bits(0x3ff0_0000_0000_0000 | (bits >> 12));
                    let exponent = (bits % 1160) as i32 - 930; // 2^-930 … 2^229
                    mantissa * 2f64.powi(exponent)
                } else {
                    (bits >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0
                };
                for a in [a, -a] {
                    assert_eq!(
                        fma_quotient(a, b, inverse).to_bits(),
                        (a / b).to_bits(),
                        "{a} / {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn lane_sgn_matches_scalar() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-300,
            -1e-300,
            f64::NAN,
            f64::INFINITY,
        ] {
            assert_eq!(sgn(x).to_bits(), crate::sim::plant::sgn(x).to_bits(), "{x}");
        }
    }
}
