//! The servo-effector: a mass with Stribeck friction and a Karnopp stick band
//! (docs/model.md §2), and the one sub-step that integrates it on every path.
//!
//! Friction is evaluated at the velocity at the start of the sub-step, which
//! breaks the algebraic loop of the trapezoidal rule; `sgn(0) = 0`.
//! Floating-point order follows docs/model.md literally: `x = v / v_s` is squared as
//! `x * x`, the trapezoid is `(a_prev + a) * Δ / 2` and `(v + v') * Δ / 2`
//! (dividing by two is exact, so this equals multiplying by `Δ/2`).
//!
//! The sub-step is written once, for L loops side by side ([`LaneState`]):
//! one sub-step is a serial dependency chain, so a single loop keeps a core
//! mostly idle, while L independent loops let the compiler turn it into
//! vector code. It is branch-free (selects in place of branches, the
//! friction curve computed on every path and then chosen), with the
//! project's own [`mathfn::exp`]. [`LanePlant`] runs it for many loops;
//! [`Plant`], the scalar path, is one lane of it, so every path computes the
//! same bits by construction.
//!
//! The lane kernel is compiled three times, for AVX-512, for AVX2+FMA and
//! for the baseline target, and chosen at run time ([`Kernel`]). Enabling
//! FMA never changes a result: Rust does not contract `a*b + c` into a fused
//! multiply-add.

use crate::sim::mathfn;
use crate::sim::params::PlantParams;

/// Sign with `sgn(0) = 0` and `sgn(NaN) = 0`, as selects (so that it vectorizes).
#[inline(always)]
pub fn sgn(x: f64) -> f64 {
    let pos = if x > 0.0 { 1.0 } else { 0.0 };
    if x < 0.0 { -1.0 } else { pos }
}

/// The friction constants of the sub-step, hoisted out of the loop.
#[derive(Clone, Copy, Debug)]
struct Friction {
    stick_band: f64,
    static_friction: f64,
    coulomb_friction: f64,
    /// F_s − F_c, computed once as the formula of docs/model.md §2 computes it.
    stribeck_drop: f64,
    viscous_friction: f64,
    stribeck_velocity: f64,
}

impl Friction {
    fn new(p: &PlantParams) -> Friction {
        Friction {
            stick_band: p.stick_band,
            static_friction: p.static_friction,
            coulomb_friction: p.coulomb_friction,
            stribeck_drop: p.static_friction - p.coulomb_friction,
            viscous_friction: p.viscous_friction,
            stribeck_velocity: p.stribeck_velocity,
        }
    }

    /// The Stribeck curve at velocity `v`, given `x = v/v_s`.
    #[inline(always)]
    fn stribeck(&self, v: f64, x: f64) -> f64 {
        (self.coulomb_friction
            + self.stribeck_drop * mathfn::exp(-(x * x))
            + self.viscous_friction * v.abs())
            * sgn(v)
    }
}

/// The Stribeck friction curve of de Wit et al.:
/// `F*(v) = (F_c + (F_s − F_c)·exp(−(v/v_s)²) + F_v·|v|) · sgn(v)`.
pub fn stribeck(v: f64, p: &PlantParams) -> f64 {
    Friction::new(p).stribeck(v, v / p.stribeck_velocity)
}

/// The plant constants of the sub-step.
#[derive(Clone, Copy, Debug)]
struct PlantConsts {
    friction: Friction,
    inertia: f64,
    /// Δ = Δ*/N, the integration step in seconds.
    step: f64,
}

impl PlantConsts {
    fn new(p: &PlantParams, step: f64) -> PlantConsts {
        PlantConsts {
            friction: Friction::new(p),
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

impl<const L: usize> LaneState<L> {
    /// The state of lane `i`.
    #[inline]
    pub fn lane(&self, i: usize) -> PlantState {
        PlantState {
            p: self.p[i],
            v: self.v[i],
            a: self.a[i],
        }
    }
}

impl From<PlantState> for LaneState<1> {
    fn from(s: PlantState) -> Self {
        LaneState {
            p: [s.p],
            v: [s.v],
            a: [s.a],
        }
    }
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

/// `n` sub-steps of every lane under per-lane forces held constant: the
/// sub-step of docs/model.md §2 (for the stuck case a = 0 and v' = 0, since static
/// friction balances the force exactly; breaking away from the band, the
/// full static friction opposes the force; outside the band, Stribeck).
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
fn substeps<const L: usize, const UNIT_INERTIA: bool, const FMA_QUOTIENT: bool>(
    s: &mut LaneState<L>,
    force: &[f64; L],
    c: &PlantConsts,
    n: u32,
) {
    let fr = &c.friction;
    let (mut p, mut v, mut a) = (s.p, s.v, s.a);
    let inverse_velocity = 1.0 / fr.stribeck_velocity;
    for _ in 0..n {
        for i in 0..L {
            let (vi, f) = (v[i], force[i]);
            let in_band = vi.abs() < fr.stick_band;
            let stuck = in_band & (f.abs() <= fr.static_friction);
            let x = if FMA_QUOTIENT {
                fma_quotient(vi, fr.stribeck_velocity, inverse_velocity)
            } else {
                vi / fr.stribeck_velocity
            };
            let stribeck = fr.stribeck(vi, x);
            let friction = if in_band {
                fr.static_friction * sgn(f)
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
fn fma_quotient(a: f64, b: f64, inverse: f64) -> f64 {
    let q = a * inverse;
    let r = (-q).mul_add(b, a);
    r.mul_add(inverse, q)
}

/// [`substeps`] compiled for AVX-512 (which includes FMA).
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn substeps_avx512<const L: usize, const UNIT_INERTIA: bool>(
    s: &mut LaneState<L>,
    force: &[f64; L],
    c: &PlantConsts,
    n: u32,
) {
    substeps::<L, UNIT_INERTIA, true>(s, force, c, n)
}

/// [`substeps`] compiled for AVX2 and FMA (used only where written as `mul_add`).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn substeps_avx2<const L: usize, const UNIT_INERTIA: bool>(
    s: &mut LaneState<L>,
    force: &[f64; L],
    c: &PlantConsts,
    n: u32,
) {
    substeps::<L, UNIT_INERTIA, true>(s, force, c, n)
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
        advance_with(self.kernel, &mut self.state, force, &self.consts, n);
    }
}

/// `n` sub-steps of `s` with `kernel`, which the caller has checked the CPU supports.
#[inline]
fn advance_with<const L: usize>(
    kernel: Kernel,
    s: &mut LaneState<L>,
    force: &[f64; L],
    c: &PlantConsts,
    n: u32,
) {
    let unit = c.inertia == 1.0;
    match (kernel, unit) {
        // SAFETY: `LanePlant::with_kernel` only selects a kernel the CPU
        // supports, and `Plant` uses the baseline.
        #[cfg(target_arch = "x86_64")]
        (Kernel::Avx512, true) => unsafe { substeps_avx512::<L, true>(s, force, c, n) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        (Kernel::Avx512, false) => unsafe { substeps_avx512::<L, false>(s, force, c, n) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        (Kernel::Avx2, true) => unsafe { substeps_avx2::<L, true>(s, force, c, n) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        (Kernel::Avx2, false) => unsafe { substeps_avx2::<L, false>(s, force, c, n) },
        (_, true) => substeps::<L, true, false>(s, force, c, n),
        (_, false) => substeps::<L, false, false>(s, force, c, n),
    }
}

/// The plant's state between sub-steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// Position p (units).
    pub p: f64,
    /// Velocity v (units/s).
    pub v: f64,
    /// Acceleration of the last sub-step, a_prev (units/s²).
    pub a: f64,
}

/// One loop's plant: the lane kernel of [`LanePlant`] for one lane on the baseline (the
/// scalar path); the state starts at rest at 0.
#[derive(Clone, Debug)]
pub struct Plant {
    consts: PlantConsts,
    /// The current state (p, v, a_prev).
    pub state: PlantState,
}

impl Plant {
    /// A plant at rest at p = 0, integrated with step `step` (Δ, seconds).
    pub fn new(params: &PlantParams, step: f64) -> Plant {
        Plant {
            consts: PlantConsts::new(params, step),
            state: PlantState::default(),
        }
    }

    /// One sub-step of length Δ under the force `force` (docs/model.md §2).
    #[inline]
    pub fn substep(&mut self, force: f64) {
        self.advance(force, 1);
    }

    /// `n` sub-steps under a force held constant (one control period with `n = N`).
    #[inline]
    pub fn advance(&mut self, force: f64, n: u32) {
        let mut lane = LaneState::from(self.state);
        advance_with(Kernel::Baseline, &mut lane, &[force], &self.consts, n);
        self.state = lane.lane(0);
    }
}

/// One sub-step as a pure function of the state: [`Plant::substep`] for tests
/// that follow single states.
pub fn substep(s: PlantState, force: f64, p: &PlantParams, step: f64) -> PlantState {
    let mut plant = Plant::new(p, step);
    plant.state = s;
    plant.substep(force);
    plant.state
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-4;

    fn plant() -> Plant {
        Plant::new(&PlantParams::default(), DT)
    }

    #[test]
    fn stribeck_curve_values() {
        let p = PlantParams::default();
        assert_eq!(stribeck(0.0, &p), 0.0);
        // At v = v_s: 0.5 + 2.5·e^{-1} + 0.1.
        let expected = 0.5 + 2.5 * (-1.0f64).exp() + 0.1;
        assert!((stribeck(0.1, &p) - expected).abs() < 1e-15);
        assert!((stribeck(-0.1, &p) + expected).abs() < 1e-15);
        // Just above zero the curve starts at F_s.
        assert!((stribeck(1e-9, &p) - 3.0).abs() < 1e-8);
        // Far away: F_c + F_v·v.
        assert!((stribeck(2.0, &p) - 2.5).abs() < 1e-12);
    }

    #[test]
    fn stuck_servo_stays_stuck_up_to_static_friction() {
        for force in [3.0, -3.0, 2.999, -2.999, 0.0, 1.0, -1.0] {
            let mut pl = plant();
            pl.state.p = 0.25;
            pl.advance(force, 10_000);
            assert_eq!(pl.state.v, 0.0, "force {force}");
            assert_eq!(pl.state.a, 0.0, "force {force}");
            assert_eq!(pl.state.p, 0.25, "force {force}");
        }
    }

    #[test]
    fn force_exactly_at_static_friction_sticks_a_creeping_servo() {
        // From rest, sticking and breaking away agree at |F| = F_s (a = 0 either
        // way); inside the band with v ≠ 0 only sticking resets the velocity.
        for force in [3.0, -3.0] {
            let mut pl = plant();
            pl.state.v = 0.005;
            pl.substep(force);
            assert_eq!(pl.state.v, 0.0, "force {force}");
            assert_eq!(pl.state.a, 0.0, "force {force}");
        }
        let mut pl = plant();
        pl.state.v = 0.005;
        pl.substep(3.0 + 1e-12);
        assert!(pl.state.v > 0.004);
    }

    #[test]
    fn stuck_servo_breaks_away_above_static_friction() {
        for (force, sign) in [
            (3.000001, 1.0),
            (-3.000001, -1.0),
            (10.0, 1.0),
            (-10.0, -1.0),
        ] {
            let mut pl = plant();
            pl.substep(force);
            // a = (F − F_s·sgn F)/I, v' = a·Δ/2.
            let a = (force - 3.0 * sign) / 1.0;
            assert_eq!(pl.state.a, a, "force {force}");
            assert_eq!(pl.state.v, a * DT / 2.0, "force {force}");
            assert!(pl.state.v * sign > 0.0, "force {force}");
            assert!(pl.state.p * sign > 0.0, "force {force}");
            pl.advance(force, 20_000);
            assert!(pl.state.v * sign > 0.0 && pl.state.p * sign > 0.0);
        }
    }

    #[test]
    fn slow_motion_inside_band_under_small_force_sticks() {
        let mut pl = plant();
        pl.state = PlantState {
            p: 1.0,
            v: 0.005,
            a: -2.0,
        };
        pl.substep(1.0);
        assert_eq!(pl.state.v, 0.0);
        assert_eq!(pl.state.a, 0.0);
        // Trapezoid over the last bit of motion: p + (v + 0)·Δ/2.
        assert_eq!(pl.state.p, 1.0 + 0.005 * DT / 2.0);
        pl.substep(1.0);
        assert_eq!(pl.state.p, 1.0 + 0.005 * DT / 2.0);
    }

    /// Solves `F*(v) = force` for v in `[lo, hi]` by bisection (F* increasing there).
    fn balance_velocity(force: f64, mut lo: f64, mut hi: f64, p: &PlantParams) -> f64 {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if stribeck(mid, p) < force {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn constant_force_converges_to_stribeck_balance() {
        let params = PlantParams::default();
        // From rest: breaks away and settles where friction equals the force.
        for force in [5.0, -5.0, 8.0] {
            let sign = sgn(force);
            let target = sign * balance_velocity(force.abs(), 0.5, 20.0, &params);
            let mut pl = plant();
            pl.advance(force, 400_000); // 40 s, time constant I/F_v = 1 s
            assert!(
                (pl.state.v - target).abs() < 1e-9,
                "force {force}: v = {} vs {target}",
                pl.state.v
            );
            assert!(pl.state.a.abs() < 1e-9);
        }
        // Already sliding, with a force below F_s: settles on the stable branch.
        let target = balance_velocity(2.0, 0.5, 20.0, &params);
        let mut pl = plant();
        pl.state.v = 1.0;
        pl.advance(2.0, 400_000);
        assert!(
            (pl.state.v - target).abs() < 1e-9,
            "{} vs {target}",
            pl.state.v
        );
        assert!((target - 1.5).abs() < 1e-3);
    }

    #[test]
    fn sliding_servo_without_force_comes_to_rest() {
        let mut pl = plant();
        pl.state.v = 0.5;
        pl.advance(0.0, 100_000);
        assert_eq!(pl.state.v, 0.0);
        let p_rest = pl.state.p;
        assert!(p_rest > 0.0);
        pl.advance(0.0, 1000);
        assert_eq!(pl.state.p, p_rest);
    }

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
    fn sgn_is_zero_at_zero_and_nan() {
        // The selects give +0.0 for ±0 and NaN, as the branching `sgn` of docs/model.md §2 does.
        for (x, expected) in [
            (0.0, 0.0),
            (-0.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, 1.0),
            (-1e-300, -1.0),
            (f64::NAN, 0.0),
            (f64::INFINITY, 1.0),
        ] {
            assert_eq!(sgn(x).to_bits(), f64::to_bits(expected), "{x}");
        }
    }
}
