//! The PID and an evolved controller side by side, the PID driving the
//! servo in given time intervals (the paper's Figure 12: PID while the
//! servo accelerates, the evolved controller where it creeps).
//!
//! Both controllers are stepped every cycle on the same signals, so each
//! keeps its own state (delays, integral) current, and each sees the
//! applied control as C. The switch picks, per cycle k, the PID's output
//! when t_k = k·Δ* lies in an interval [a, b) and the evolved one's
//! otherwise; the loop then clamps it like any control. With no interval
//! the run is the evolved controller's bit for bit, and with one interval
//! covering the trajectory it is the PID's.

use codegen::{Controller, Signals};

/// Time intervals [a, b) in seconds, in the order given.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Intervals(Vec<(f64, f64)>);

/// Why an interval list was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IntervalError {
    #[error("`{text}`: an interval is FROM:TO in seconds, e.g. 0:3,11:14")]
    Shape { text: String },
    #[error("`{text}`: `{value}` is not a number")]
    Number { text: String, value: String },
    #[error("`{text}`: need 0 <= FROM < TO, both finite")]
    Order { text: String },
}

impl Intervals {
    /// No interval: the evolved controller drives throughout.
    pub fn none() -> Intervals {
        Intervals(Vec::new())
    }

    /// Parses `FROM:TO,FROM:TO,…` (an empty text is no interval).
    pub fn parse(text: &str) -> Result<Intervals, IntervalError> {
        let mut out = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (from, to) = part.split_once(':').ok_or_else(|| IntervalError::Shape {
                text: part.to_string(),
            })?;
            let number = |value: &str| {
                value
                    .trim()
                    .parse::<f64>()
                    .map_err(|_| IntervalError::Number {
                        text: part.to_string(),
                        value: value.trim().to_string(),
                    })
            };
            let (from, to) = (number(from)?, number(to)?);
            if !(from.is_finite() && to.is_finite() && from >= 0.0 && from < to) {
                return Err(IntervalError::Order {
                    text: part.to_string(),
                });
            }
            out.push((from, to));
        }
        Ok(Intervals(out))
    }

    /// The intervals.
    pub fn as_slice(&self) -> &[(f64, f64)] {
        &self.0
    }

    /// Whether the PID drives at time `t`.
    pub fn contains(&self, t: f64) -> bool {
        self.0.iter().any(|&(a, b)| a <= t && t < b)
    }
}

/// The switch: an evolved controller and the PID, stepped together.
pub struct Switched<'a, G: Controller + ?Sized, P: Controller + ?Sized> {
    evolved: &'a mut G,
    pid: &'a mut P,
    intervals: &'a Intervals,
    control_period: f64,
    cycle: usize,
}

impl<'a, G: Controller + ?Sized, P: Controller + ?Sized> Switched<'a, G, P> {
    /// The switch for a loop of control period `control_period` (Δ*, s).
    pub fn new(
        evolved: &'a mut G,
        pid: &'a mut P,
        intervals: &'a Intervals,
        control_period: f64,
    ) -> Self {
        Switched {
            evolved,
            pid,
            intervals,
            control_period,
            cycle: 0,
        }
    }
}

impl<G: Controller + ?Sized, P: Controller + ?Sized> std::fmt::Debug for Switched<'_, G, P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Switched")
            .field("intervals", self.intervals)
            .field("cycle", &self.cycle)
            .finish_non_exhaustive()
    }
}

impl<G: Controller + ?Sized, P: Controller + ?Sized> Controller for Switched<'_, G, P> {
    fn reset(&mut self) {
        self.evolved.reset();
        self.pid.reset();
        self.cycle = 0;
    }

    fn step(&mut self, inputs: &Signals) -> f64 {
        let evolved = self.evolved.step(inputs);
        let pid = self.pid.step(inputs);
        // The same t_k as the loop's trace: k·Δ*, never accumulated.
        let t = self.cycle as f64 * self.control_period;
        self.cycle += 1;
        if self.intervals.contains(t) {
            pid
        } else {
            evolved
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_parse_and_refuse_with_the_offending_part() {
        let i = Intervals::parse("0:3, 11:14").unwrap();
        assert_eq!(i.as_slice(), &[(0.0, 3.0), (11.0, 14.0)]);
        assert!(i.contains(0.0) && i.contains(2.999) && !i.contains(3.0) && i.contains(11.0));
        assert_eq!(Intervals::parse("").unwrap(), Intervals::none());
        assert!(matches!(
            Intervals::parse("0:3,4"),
            Err(IntervalError::Shape { text }) if text == "4"
        ));
        assert!(matches!(
            Intervals::parse("0:x"),
            Err(IntervalError::Number { value, .. }) if value == "x"
        ));
        assert!(matches!(
            Intervals::parse("5:2"),
            Err(IntervalError::Order { .. })
        ));
        assert!(matches!(
            Intervals::parse("-1:2"),
            Err(IntervalError::Order { .. })
        ));
    }
}
