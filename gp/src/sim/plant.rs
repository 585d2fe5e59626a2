//! The servo-effector: a mass with Stribeck friction and a Karnopp stick band (SPEC §2).
//!
//! The model is split into three functions so that a later batched/vectorized
//! plant can reuse them or be compared against them bit for bit:
//! [`exp`] (the one exponential used by the plant and the sensors, the
//! project's own deterministic [`crate::sim::mathfn::exp`]), [`stribeck`] (the friction curve) and [`Plant::substep`] (one
//! trapezoidal integration step). Friction is evaluated at the velocity at the
//! start of the sub-step, which breaks the algebraic loop of the trapezoidal
//! rule; `sgn(0) = 0`.
//!
//! Floating-point order follows SPEC literally: `x = v / v_s` is squared as
//! `x * x`, the trapezoid is `(a_prev + a) * Δ / 2` and `(v + v') * Δ / 2`
//! (dividing by two is exact, so this equals multiplying by `Δ/2`).

use crate::sim::params::PlantParams;

/// The exponential used by the plant and the sensor filter: the project's own
/// [`crate::sim::mathfn::exp`], so every simulation path computes the same bits on every platform.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    crate::sim::mathfn::exp(x)
}

/// Sign with `sgn(0) = 0` (and 0 for NaN, which cannot occur for clamped controls).
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The Stribeck friction curve of de Wit et al.:
/// `F*(v) = (F_c + (F_s − F_c)·exp(−(v/v_s)²) + F_v·|v|) · sgn(v)`.
#[inline]
pub fn stribeck(v: f64, p: &PlantParams) -> f64 {
    let x = v / p.stribeck_velocity;
    (p.coulomb_friction
        + (p.static_friction - p.coulomb_friction) * exp(-(x * x))
        + p.viscous_friction * v.abs())
        * sgn(v)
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

/// A plant with its parameters and integration step; the state starts at rest at 0.
#[derive(Clone, Debug)]
pub struct Plant {
    params: PlantParams,
    /// Δ = Δ*/N, the integration step in seconds.
    step: f64,
    /// The current state (p, v, a_prev).
    pub state: PlantState,
}

impl Plant {
    /// A plant at rest at p = 0, integrated with step `step` (Δ, seconds).
    pub fn new(params: &PlantParams, step: f64) -> Plant {
        Plant {
            params: params.clone(),
            step,
            state: PlantState::default(),
        }
    }

    /// The plant parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The integration step Δ in seconds.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The force `F = K·u*` produced by an applied control.
    #[inline]
    pub fn force(&self, control: f64) -> f64 {
        self.params.gain * control
    }

    /// One sub-step of length Δ under the force `force` (SPEC §2).
    #[inline]
    pub fn substep(&mut self, force: f64) {
        self.state = substep(self.state, force, &self.params, self.step);
    }

    /// `n` sub-steps under a force held constant (one control period with `n = N`).
    #[inline]
    pub fn advance(&mut self, force: f64, n: u32) {
        let mut s = self.state;
        for _ in 0..n {
            s = substep(s, force, &self.params, self.step);
        }
        self.state = s;
    }
}

/// One sub-step as a pure function of the state (SPEC §2, literally).
#[inline]
pub fn substep(s: PlantState, force: f64, p: &PlantParams, step: f64) -> PlantState {
    let in_band = s.v.abs() < p.stick_band;
    let (a, v_next) = if in_band && force.abs() <= p.static_friction {
        // Stuck: static friction balances the force exactly.
        (0.0, 0.0)
    } else {
        let friction = if in_band {
            // Breaking away from the band: the full static friction opposes the force.
            p.static_friction * sgn(force)
        } else {
            stribeck(s.v, p)
        };
        let a = (force - friction) / p.inertia;
        (a, s.v + (s.a + a) * step / 2.0)
    };
    PlantState {
        p: s.p + (s.v + v_next) * step / 2.0,
        v: v_next,
        a,
    }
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
}
