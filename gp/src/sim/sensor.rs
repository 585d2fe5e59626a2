//! Sensor models: what the controller sees of the plant's position, velocity
//! and acceleration (docs/model.md §4).
//!
//! The ideal sensor passes the samples through. The real sensors quantize the
//! position as `P_k = floor(n·p_k)/n`, in exactly this order (eq. 8), and
//! estimate velocity and acceleration from `P` alone, with every value before
//! k = 0 taken as 0: scenario a by backward differences over Δ*, scenario b by
//! the filtered derivative `V_k = (P_k − P_{k−1})/T_f + p_f·V_{k−1}` (and the
//! same for A from V) with `p_f = exp(−Δ*/T_f)`, implemented exactly as docs/model.md
//! writes it (the project's own [`crate::sim::mathfn::exp`] computes `p_f`, as for the plant).

use crate::sim::params::{SensorKind, SensorParams};

/// One conditioned reading: (P_k, V_k, A_k).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reading {
    /// Position reading P_k.
    pub p: f64,
    /// Velocity reading V_k.
    pub v: f64,
    /// Acceleration reading A_k.
    pub a: f64,
}

/// A sensor with its memory of the previous reading (zero before k = 0).
#[derive(Clone, Debug)]
pub struct Sensor {
    kind: SensorKind,
    counts_per_unit: f64,
    control_period: f64,
    filter_time_constant: f64,
    /// p_f = exp(−Δ*/T_f), the filter pole (scenario b).
    pole: f64,
    previous: Reading,
}

impl Sensor {
    /// A sensor for control period `control_period` (Δ*, seconds), with zero history.
    pub fn new(params: &SensorParams, control_period: f64) -> Sensor {
        Sensor {
            kind: params.kind,
            counts_per_unit: params.counts_per_unit,
            control_period,
            filter_time_constant: params.filter_time_constant,
            pole: crate::sim::mathfn::exp(-control_period / params.filter_time_constant),
            previous: Reading::default(),
        }
    }

    /// The filter pole p_f = exp(−Δ*/T_f).
    pub fn pole(&self) -> f64 {
        self.pole
    }

    /// Forgets the history: the values before the next reading are 0 again.
    pub fn reset(&mut self) {
        self.previous = Reading::default();
    }

    /// The encoder reading `floor(n·p)/n`.
    #[inline]
    pub fn quantize(&self, position: f64) -> f64 {
        (self.counts_per_unit * position).floor() / self.counts_per_unit
    }

    /// Conditions the samples (p_k, v_k, a_k) of one cycle into (P_k, V_k, A_k).
    #[inline]
    pub fn read(&mut self, p: f64, v: f64, a: f64) -> Reading {
        let reading = match self.kind {
            SensorKind::Ideal => Reading { p, v, a },
            SensorKind::RealA => {
                let pos = self.quantize(p);
                let vel = (pos - self.previous.p) / self.control_period;
                let acc = (vel - self.previous.v) / self.control_period;
                Reading {
                    p: pos,
                    v: vel,
                    a: acc,
                }
            }
            SensorKind::RealB => {
                let pos = self.quantize(p);
                let tf = self.filter_time_constant;
                let vel = (pos - self.previous.p) / tf + self.pole * self.previous.v;
                let acc = (vel - self.previous.v) / tf + self.pole * self.previous.a;
                Reading {
                    p: pos,
                    v: vel,
                    a: acc,
                }
            }
        };
        self.previous = reading;
        reading
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensor(kind: SensorKind) -> Sensor {
        Sensor::new(
            &SensorParams {
                kind,
                ..SensorParams::default()
            },
            1e-3,
        )
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    const POSITIONS: [f64; 4] = [0.0, 0.00012345, 0.00025, -0.00003];

    #[test]
    fn ideal_passes_through() {
        let mut s = sensor(SensorKind::Ideal);
        for (i, &p) in POSITIONS.iter().enumerate() {
            let r = s.read(p, i as f64 * 0.5, -(i as f64));
            assert_eq!(
                r,
                Reading {
                    p,
                    v: i as f64 * 0.5,
                    a: -(i as f64)
                }
            );
        }
    }

    #[test]
    fn quantization_floors_negative_positions_downward() {
        let s = sensor(SensorKind::RealA);
        assert_eq!(s.quantize(0.0), 0.0);
        assert!(close(s.quantize(0.00012345), 0.0001));
        assert!(close(s.quantize(-0.00001), -0.0001));
        assert!(close(s.quantize(-0.00015), -0.0002));
        assert!(close(s.quantize(-0.99995), -1.0));
        assert!(close(s.quantize(0.99995), 0.9999));
        // Exactly on a count stays there.
        assert_eq!(s.quantize(-2.0), -2.0);
        assert_eq!(s.quantize(0.5), 0.5);
    }

    #[test]
    fn real_a_differences_by_hand() {
        // P = 0, 0.0001, 0.0002, −0.0001
        // V = 0, 0.1, 0.1, −0.3          (ΔP/0.001)
        // A = 0, 100, 0, −400            (ΔV/0.001)
        let expected = [
            (0.0, 0.0, 0.0),
            (0.0001, 0.1, 100.0),
            (0.0002, 0.1, 0.0),
            (-0.0001, -0.3, -400.0),
        ];
        let mut s = sensor(SensorKind::RealA);
        for (&p, &(ep, ev, ea)) in POSITIONS.iter().zip(&expected) {
            // True velocity and acceleration are ignored by real sensors.
            let r = s.read(p, 123.0, -456.0);
            assert!(close(r.p, ep), "{r:?}");
            assert!(close(r.v, ev), "{r:?}");
            assert!((r.a - ea).abs() < 1e-9, "{r:?}");
        }
    }

    #[test]
    fn real_b_filtered_derivative_by_hand() {
        // p_f = e^{-0.5} = 0.6065306597126334, T_f = 0.002
        // V1 = 0.0001/0.002 = 0.05
        // V2 = 0.0001/0.002 + p_f·0.05 = 0.08032653298563167
        // V3 = −0.0003/0.002 + p_f·V2 = −0.15 + 0.04872058549... = −0.10127941450...
        // A1 = 0.05/0.002 = 25
        // A2 = (V2 − V1)/0.002 + p_f·25 = 15.163266492815835 + 15.163266492815835
        // A3 = (V3 − V2)/0.002 + p_f·A2 = −90.8030139707... + 18.3939720585... = −72.4090419121...
        let mut s = sensor(SensorKind::RealB);
        assert!(close(s.pole(), 0.6065306597126334));
        let expected = [
            (0.0, 0.0, 0.0),
            (0.0001, 0.05, 25.0),
            (0.0002, 0.08032653298563167, 30.32653298563167),
            (-0.0001, -0.1012794949557962, -72.4090419121418),
        ];
        for (&p, &(ep, ev, ea)) in POSITIONS.iter().zip(&expected) {
            let r = s.read(p, 7.0, 8.0);
            assert!(close(r.p, ep), "{r:?}");
            assert!((r.v - ev).abs() < 1e-12, "{r:?} vs {ev}");
            assert!((r.a - ea).abs() < 1e-9, "{r:?} vs {ea}");
        }
        s.reset();
        assert_eq!(s.read(0.0, 1.0, 1.0), Reading::default());
    }
}
