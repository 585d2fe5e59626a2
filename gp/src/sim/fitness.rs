//! The fitness of one run (docs/model.md §6, §12.3): the mean squared tracking
//! error of the true position over the fitness windows, plus the oscillation penalty.
//!
//! `J = (1/|W|)·Σ_{k∈W} (R_k − p_k)²`, summed in increasing k, then divided
//! once. A window (a, b] in seconds covers the cycles `a/Δ* < k ≤ b/Δ*`, with
//! `a/Δ*` and `b/Δ*` rounded to the nearest integer; k may reach K (the sample
//! taken after the last cycle). W is the union of the windows: overlapping
//! windows count each cycle once.
//!
//! Zero crossings: `Z = #{k ∈ 0..K−1 : u*_k·u*_{k+1} < 0}`, so a zero control
//! between two signs is not a crossing.
//!
//! Direction changes: with `Δu_k = u*_k − u*_{k−1}` (`u*_{−1} = C_0 = 0`),
//! `D` counts the control cycles k < K of W at which Δu_k is strictly
//! opposite in sign to the last non-zero Δu of the same window, a window
//! being a maximal run of consecutive cycles of W (the merged windows). A
//! zero Δu (a held control, ±0 alike) is skipped, so a plateau between a rise
//! and a fall (saturated bang-bang chatter) does not hide the change; each
//! window starts with no direction, so the transients between windows never
//! count. Δu_k at a window's first cycle is taken from the control just
//! before it. Signs are compared, not products, so tiny steps count.
//!
//! The run is penalized iff the penalty is enabled and a count the
//! configuration chooses exceeds its limit (`Z > zero_crossing_limit`, or
//! with direction changes also `D > direction_change_limit`); then
//! `J = mse + penalty`. Both counts are
//! always reported.
//!
//! Serialization: an invalid run (non-finite raw control) has `j = mse = +∞`.
//! JSON cannot hold infinities, so non-finite `j` and `mse` are written as
//! `null` (and `null` reads back as +∞); `valid: false` says why.

use std::ops::RangeInclusive;

use serde::{Deserialize, Serialize};

use crate::json_float::{finite_or_null, null_as_infinity};

use crate::sim::params::{FitnessParams, Oscillation};

/// The result of simulating one controller on one scenario.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Fitness J: `mse`, plus the penalty if `penalized`; +∞ if not `valid`. Lower is better.
    #[serde(
        serialize_with = "finite_or_null",
        deserialize_with = "null_as_infinity"
    )]
    pub j: f64,
    /// Mean squared tracking error over the fitness windows (+∞ if not `valid`).
    #[serde(
        serialize_with = "finite_or_null",
        deserialize_with = "null_as_infinity"
    )]
    pub mse: f64,
    /// Sign changes of the applied control (counted up to where an invalid run stopped).
    pub zero_crossings: u32,
    /// Sign changes of Δu within the fitness windows (up to where an invalid run stopped).
    #[serde(default)]
    pub direction_changes: u32,
    /// Whether the oscillation penalty was added.
    pub penalized: bool,
    /// False when the controller produced a non-finite raw control and the run stopped.
    pub valid: bool,
}

impl Outcome {
    /// The outcome of a run that stopped at a non-finite control, with the
    /// zero crossings and direction changes counted until then.
    pub fn invalid(zero_crossings: u32, direction_changes: u32) -> Outcome {
        Outcome {
            j: f64::INFINITY,
            mse: f64::INFINITY,
            zero_crossings,
            direction_changes,
            penalized: false,
            valid: false,
        }
    }

    /// The outcome over several training trajectories (docs/model.md §12.4),
    /// from the outcome on each, in order: J and the MSE are the means of
    /// theirs (summed in order, divided once), so a trajectory's penalty
    /// counts with weight 1/n; the zero crossings and the direction changes
    /// are summed; penalized if
    /// any was; valid if all were (an invalid one makes J = +∞). One
    /// outcome is returned as it is.
    pub fn mean(outcomes: &[Outcome]) -> Outcome {
        match outcomes {
            [] => panic!("a mean of no outcomes"),
            [one] => *one,
            many => {
                let n = many.len() as f64;
                let sum = |f: fn(&Outcome) -> f64| many.iter().map(f).sum::<f64>();
                Outcome {
                    j: sum(|o| o.j) / n,
                    mse: sum(|o| o.mse) / n,
                    zero_crossings: many.iter().map(|o| o.zero_crossings).sum(),
                    direction_changes: many.iter().map(|o| o.direction_changes).sum(),
                    penalized: many.iter().any(|o| o.penalized),
                    valid: many.iter().all(|o| o.valid),
                }
            }
        }
    }

    /// J and the MSE as bit patterns, and the two oscillation counts: what
    /// two simulation paths must agree on, bit for bit.
    pub fn bits(&self) -> (u64, u64, u32, u32) {
        (
            self.j.to_bits(),
            self.mse.to_bits(),
            self.zero_crossings,
            self.direction_changes,
        )
    }
}

/// Fitness windows that do not fit the run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WindowError {
    /// A window ends after the last sample k = K.
    #[error("fitness window ({a}, {b}] s ends at cycle {last}, after the last sample K = {cycles}")]
    PastEnd {
        a: f64,
        b: f64,
        last: usize,
        cycles: usize,
    },
    /// A window is not finite, starts before 0 or has a ≥ b.
    #[error("fitness window ({a}, {b}] s must be finite with 0 ≤ a < b")]
    Malformed { a: f64, b: f64 },
    /// After rounding to whole cycles the windows cover no sample.
    #[error(
        "the fitness windows cover no control cycle (windows shorter than Δ* = {control_period} s?)"
    )]
    Empty { control_period: f64 },
}

/// The cycle indices covered by the windows, as sorted, disjoint, non-empty
/// inclusive ranges within `0..=cycles`.
pub fn window_indices(
    windows: &[[f64; 2]],
    control_period: f64,
    cycles: usize,
) -> Result<Vec<RangeInclusive<usize>>, WindowError> {
    let mut ranges: Vec<(usize, usize)> = Vec::with_capacity(windows.len());
    for &[a, b] in windows {
        if !(a.is_finite() && b.is_finite() && a >= 0.0 && a < b) {
            return Err(WindowError::Malformed { a, b });
        }
        let first = (a / control_period).round() as usize + 1;
        let last = (b / control_period).round() as usize;
        if last > cycles {
            return Err(WindowError::PastEnd { a, b, last, cycles });
        }
        if first <= last {
            ranges.push((first, last));
        }
    }
    ranges.sort_unstable();
    let mut merged: Vec<(usize, usize)> = Vec::with_capacity(ranges.len());
    for (first, last) in ranges {
        match merged.last_mut() {
            Some(prev) if first <= prev.1 + 1 => prev.1 = prev.1.max(last),
            _ => merged.push((first, last)),
        }
    }
    if merged.is_empty() {
        return Err(WindowError::Empty { control_period });
    }
    Ok(merged.into_iter().map(|(f, l)| f..=l).collect())
}

/// Accumulates the squared errors and the oscillation counts of one run.
#[derive(Clone, Debug, Default)]
pub struct Score {
    squared_error_sum: f64,
    zero_crossings: u32,
    direction_changes: u32,
    previous_control: f64,
    /// The direction of the control in the current window: −1, +1, or 0
    /// for none yet (outside the windows, and at each window's start).
    direction: i8,
    /// With a direction, the control's extreme in it since the last change
    /// (its maximum rising, its minimum falling); without, the lowest
    /// control since the window started (`high` the highest).
    extreme: f64,
    high: f64,
    /// The hysteresis band of the direction changes (`direction_change_band`).
    band: f64,
}

impl Score {
    /// A fresh score (the control before k = 0 counts as 0, which never
    /// crosses) whose direction changes have the hysteresis `band` ≥ 0.
    pub fn new(band: f64) -> Score {
        Score {
            band,
            ..Score::default()
        }
    }

    /// Adds one windowed sample's squared tracking error `(reference − position)²`.
    #[inline]
    pub fn add_error(&mut self, reference: f64, position: f64) {
        let e = reference - position;
        self.squared_error_sum += e * e;
    }

    /// Records the applied (finite) control of the next cycle, counting a
    /// sign change of u and, if the cycle is `windowed`, a change of its
    /// direction by more than the band (docs/model.md §12.3). With band 0
    /// this is a sign change of Δu, zero steps skipped.
    #[inline]
    pub fn add_control(&mut self, control: f64, windowed: bool) {
        if self.previous_control * control < 0.0 {
            self.zero_crossings += 1;
        }
        if !windowed {
            self.direction = 0;
            // The window to come starts from the control just before it.
            self.extreme = control;
            self.high = control;
        } else {
            let band = self.band;
            match self.direction {
                0 => {
                    // `extreme` and `high` are the window's lowest and highest so far.
                    if control - self.extreme > band {
                        self.direction = 1;
                        self.extreme = control;
                    } else if self.high - control > band {
                        self.direction = -1;
                        self.extreme = control;
                    } else {
                        self.extreme = self.extreme.min(control);
                        self.high = self.high.max(control);
                    }
                }
                1 if control > self.extreme => self.extreme = control,
                1 if self.extreme - control > band => {
                    self.direction_changes += 1;
                    self.direction = -1;
                    self.extreme = control;
                }
                -1 if control < self.extreme => self.extreme = control,
                -1 if control - self.extreme > band => {
                    self.direction_changes += 1;
                    self.direction = 1;
                    self.extreme = control;
                }
                _ => {}
            }
        }
        self.previous_control = control;
    }

    /// Zero crossings so far.
    pub fn zero_crossings(&self) -> u32 {
        self.zero_crossings
    }

    /// Direction changes so far.
    pub fn direction_changes(&self) -> u32 {
        self.direction_changes
    }

    /// The outcome of a run that stopped at a non-finite control here.
    pub fn invalid(&self) -> Outcome {
        Outcome::invalid(self.zero_crossings, self.direction_changes)
    }

    /// The outcome of a completed run whose windows hold `window_len` samples.
    pub fn finish(&self, window_len: usize, params: &FitnessParams) -> Outcome {
        let mse = self.squared_error_sum / window_len as f64;
        let over_limit = match params.oscillation {
            Oscillation::ZeroCrossings => self.zero_crossings > params.zero_crossing_limit,
            // Stricter, not other: a control that chatters about zero within
            // the band still crosses zero.
            Oscillation::DirectionChanges => {
                self.zero_crossings > params.zero_crossing_limit
                    || self.direction_changes > params.direction_change_limit
            }
        };
        let penalized = params.penalty_enabled && over_limit;
        Outcome {
            j: if penalized { mse + params.penalty } else { mse },
            mse,
            zero_crossings: self.zero_crossings,
            direction_changes: self.direction_changes,
            penalized,
            valid: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outcome_over_trajectories_is_their_mean() {
        let one = Outcome {
            j: 1.0,
            mse: 1.0,
            zero_crossings: 3,
            direction_changes: 7,
            penalized: false,
            valid: true,
        };
        assert_eq!(Outcome::mean(&[one]), one);
        assert_eq!(
            Outcome::mean(&[one, one]).bits(),
            (1f64.to_bits(), 1f64.to_bits(), 6, 14)
        );
        let penalized = Outcome {
            j: 1e6 + 0.5,
            mse: 0.5,
            zero_crossings: 40,
            direction_changes: 50,
            penalized: true,
            valid: true,
        };
        let m = Outcome::mean(&[one, penalized, one]);
        assert_eq!(m.j, (1.0 + (1e6 + 0.5) + 1.0) / 3.0);
        assert_eq!(m.mse, 2.5 / 3.0);
        assert_eq!((m.zero_crossings, m.direction_changes), (46, 64));
        assert!(m.penalized && m.valid);
        let m = Outcome::mean(&[one, Outcome::invalid(2, 1)]);
        assert!(m.j.is_infinite() && !m.valid && !m.penalized);
        assert_eq!((m.zero_crossings, m.direction_changes), (5, 8));
    }

    #[test]
    fn learning_windows_are_the_papers() {
        let w = window_indices(&[[2.0, 5.0], [7.0, 10.0]], 1e-3, 10_000).unwrap();
        assert_eq!(w, vec![2001..=5000, 7001..=10_000]);
        let len: usize = w.iter().map(|r| r.clone().count()).sum();
        assert_eq!(len, 6000);
    }

    #[test]
    fn custom_windows_round_merge_and_check() {
        // Decimal inputs that are not exact multiples of Δ* round to whole cycles.
        let w = window_indices(&[[0.3, 0.7]], 0.1, 10).unwrap();
        assert_eq!(w, vec![4..=7]);
        // Overlapping and touching windows merge; order does not matter.
        let w = window_indices(&[[5.0, 8.0], [0.0, 2.0], [1.0, 3.0], [8.0, 9.0]], 1.0, 10).unwrap();
        assert_eq!(w, vec![1..=3, 6..=9]);
        // The whole run (0, T] covers 1..=K.
        assert_eq!(
            window_indices(&[[0.0, 16.0]], 1e-3, 16_000).unwrap(),
            vec![1..=16_000]
        );
        assert!(matches!(
            window_indices(&[[0.0, 10.5]], 1.0, 10),
            Err(WindowError::PastEnd { last: 11, .. })
        ));
        assert!(matches!(
            window_indices(&[[0.0, 0.0001]], 1e-3, 10),
            Err(WindowError::Empty { .. })
        ));
        assert!(matches!(
            window_indices(&[[2.0, 1.0]], 1e-3, 10_000),
            Err(WindowError::Malformed { .. })
        ));
    }

    #[test]
    fn the_band_ignores_wiggles_smaller_than_itself() {
        // A rise with small ripples, a big fall, a rise: two real changes.
        let u = [0.0, 1.0, 0.9, 1.5, 1.45, 2.0, 0.5, 0.55, 0.4, -1.0, 0.8];
        let cycles: Vec<(f64, bool)> = u.iter().map(|&u| (u, true)).collect();
        assert_eq!(scored_with_band(&cycles, 0.0).direction_changes(), 8);
        assert_eq!(scored_with_band(&cycles, 0.2).direction_changes(), 2);
        // A change must exceed the band, measured from the extreme: 2 → 0.5
        // is not more than 1.5, 2 → 0.4 is; −1 → 0.8 is 1.8.
        assert_eq!(scored_with_band(&cycles, 1.5).direction_changes(), 2);
        assert_eq!(scored_with_band(&cycles, 1.85).direction_changes(), 1);
        assert_eq!(scored_with_band(&cycles, 3.0).direction_changes(), 0);
        // Unipolar bang-bang chatter counts whatever band is below its swing.
        let chatter: Vec<(f64, bool)> = (0..20).map(|k| ((k % 2) as f64 * 10.0, true)).collect();
        assert_eq!(scored_with_band(&chatter, 5.0).direction_changes(), 18);
        // No direction yet: wiggles inside the band around the start decide none.
        let start = [
            (1.0, false),
            (1.3, true),
            (0.8, true),
            (2.0, true),
            (0.5, true),
        ];
        assert_eq!(scored_with_band(&start, 0.6).direction_changes(), 1);
    }

    #[test]
    fn zero_crossings_ignore_zero() {
        let mut s = Score::new(0.0);
        for u in [0.0, 1.0, 0.0, -1.0, -2.0, 3.0, -0.0, 4.0, -4.0] {
            s.add_control(u, false);
        }
        // 1→0→−1 is not a crossing; −2→3, 4→−4 are.
        assert_eq!(s.zero_crossings(), 2);
    }

    /// Feeds `(control, windowed)` per cycle from k = 0.
    fn scored(cycles: &[(f64, bool)]) -> Score {
        scored_with_band(cycles, 0.0)
    }

    fn scored_with_band(cycles: &[(f64, bool)], band: f64) -> Score {
        let mut s = Score::new(band);
        for &(u, windowed) in cycles {
            s.add_control(u, windowed);
        }
        s
    }

    #[test]
    fn direction_changes_skip_holds_and_restart_at_each_window() {
        // Windows cover k = 2..=7 and 9..=12; u never goes below 0, so Z = 0.
        let s = scored(&[
            (0.0, false),
            (1.0, false), // rise outside: no direction yet
            (2.0, true),  // rise into the window (Δu from the control before it)
            (2.0, true),  // hold: skipped
            (1.0, true),  // fall after the rise: 1
            (1.0, true),  // holds
            (1.0, true),
            (3.0, true),  // rise after the fall, across the holds: 2
            (9.0, false), // outside: the direction is forgotten
            (5.0, true),  // fall: the window's first direction, no change
            (4.0, true),
            (-0.0, true), // fall, and −0 = 0 is a fall too
            (0.0, true),  // 0 after −0: a hold
            (6.0, true),  // rise after the fall: 3
        ]);
        assert_eq!((s.zero_crossings(), s.direction_changes()), (0, 3));
        // Bang-bang between 0 and u_max: every switch after the first is a change.
        let chatter: Vec<(f64, bool)> = (0..10).map(|k| (10.0 * (k % 2) as f64, true)).collect();
        assert_eq!(scored(&chatter).direction_changes(), 8);
        // Tiny opposite steps count (signs, not a product that could underflow).
        let tiny = scored(&[(0.0, true), (1e-300, true), (0.0, true)]);
        assert_eq!(tiny.direction_changes(), 1);
        // Unipolar 0, 1, 0, 1: the first 0 holds C_0 = 0, then rise, fall (1), rise (2).
        let s = scored(&[(0.0, true), (1.0, true), (0.0, true), (1.0, true)]);
        assert_eq!((s.zero_crossings(), s.direction_changes()), (0, 2));
        // A monotone ramp, holds included, never changes direction. A sign change while u
        // keeps falling is a crossing, not a change: the one change is the fall after the
        // rise from C_0 = 0.
        let ramp: Vec<(f64, bool)> = (0..100).map(|k| ((k / 3) as f64, true)).collect();
        assert_eq!(scored(&ramp).direction_changes(), 0);
        let s = scored(&[(2.0, true), (1.0, true), (-1.0, true), (-3.0, true)]);
        assert_eq!((s.zero_crossings(), s.direction_changes()), (1, 1));
    }

    #[test]
    fn the_chosen_count_decides_the_penalty() {
        let chatter: Vec<(f64, bool)> = (0..30).map(|k| (10.0 * (k % 2) as f64, true)).collect();
        let mut s = scored(&chatter);
        s.add_error(1.0, 0.5);
        assert_eq!((s.zero_crossings(), s.direction_changes()), (0, 28));
        let zero_crossings = FitnessParams::default();
        let o = s.finish(2, &zero_crossings);
        assert!(!o.penalized);
        assert_eq!((o.j, o.direction_changes), (0.125, 28));
        let mut direction_changes = FitnessParams {
            oscillation: Oscillation::DirectionChanges,
            direction_change_limit: 28,
            ..FitnessParams::default()
        };
        assert!(!s.finish(2, &direction_changes).penalized);
        direction_changes.direction_change_limit = 27;
        let o = s.finish(2, &direction_changes);
        assert!(o.penalized);
        assert_eq!(o.j, 0.125 + 1e6);
        direction_changes.penalty_enabled = false;
        assert!(!s.finish(2, &direction_changes).penalized);
    }

    #[test]
    fn penalty_threshold() {
        let params = FitnessParams::default();
        let mut s = Score::new(0.0);
        s.add_error(1.0, 0.5);
        let mut u = 1.0;
        for _ in 0..=20 {
            s.add_control(u, false);
            u = -u;
        }
        assert_eq!(s.zero_crossings(), 20);
        let o = s.finish(2, &params);
        assert!(!o.penalized);
        assert_eq!(o.j, 0.125);
        s.add_control(u, false);
        let o = s.finish(2, &params);
        assert!(o.penalized);
        assert_eq!(o.j, 0.125 + 1e6);
        assert_eq!(o.mse, 0.125);
    }

    #[test]
    fn outcome_json_writes_infinity_as_null() {
        let o = Outcome::invalid(3, 5);
        let text = serde_json::to_string(&o).unwrap();
        assert_eq!(
            text,
            r#"{"j":null,"mse":null,"zero_crossings":3,"direction_changes":5,"penalized":false,"valid":false}"#
        );
        let back: Outcome = serde_json::from_str(&text).unwrap();
        assert_eq!(back, o);
        let ok = Outcome {
            j: 1.5e-5,
            mse: 1.5e-5,
            zero_crossings: 0,
            direction_changes: 2,
            penalized: false,
            valid: true,
        };
        let back: Outcome = serde_json::from_str(&serde_json::to_string(&ok).unwrap()).unwrap();
        assert_eq!(back, ok);
    }
}
