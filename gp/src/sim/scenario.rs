//! The scenario: everything about a simulation that does not depend on the
//! controller, computed once and shared by every loop on it (docs/model.md §3, §5, §6).
//!
//! A [`Scenario`] holds the parameters, the number of cycles K, the reference
//! samples `R_k = p_ref(k·Δ*)` for k = 0..=K and the fitness window (as
//! ranges and as a mask over k).
//!
//! Choices the paper leaves open (docs/model.md lists them all):
//! - K = T/Δ* must be within 1e-9 (relative) of an integer, else the scenario
//!   is rejected; the times are `t_k = k as f64 · Δ*` (no accumulation). K is
//!   at most [`MAX_CYCLES`], so a mistyped period is an error, not an out-of-memory abort.

use std::ops::RangeInclusive;

use crate::sim::fitness::{WindowError, window_indices};
use crate::sim::params::{ParamError, ServoParams, validate_windows_within};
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
    /// An extra training trajectory could not be set up.
    #[error("servo.extra_trajectories[{index}]: {source}")]
    Extra {
        index: usize,
        #[source]
        source: Box<SimError>,
    },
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
    /// The fitness windows (a, b] in seconds, as configured or the trajectory's default.
    window_seconds: Vec<[f64; 2]>,
    window_len: usize,
}

impl Scenario {
    /// Validates the parameters and loads the trajectory they name.
    pub fn new(params: &ServoParams) -> Result<Scenario, SimError> {
        params.validate()?;
        let trajectory = Trajectory::from_params(&params.trajectory)?;
        Scenario::with_trajectory(params, trajectory)
    }

    /// The training scenarios of `params` (docs/model.md §12.4): its
    /// trajectory, then each of its extra trajectories, under the same servo.
    pub fn training(params: &ServoParams) -> Result<Vec<Scenario>, SimError> {
        params.validate()?;
        params
            .training()
            .iter()
            .enumerate()
            .map(|(i, servo)| {
                Scenario::new(servo).map_err(|e| match i {
                    0 => e,
                    _ => SimError::Extra {
                        index: i - 1,
                        source: Box::new(e),
                    },
                })
            })
            .collect()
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
        let window_seconds = match &params.trajectory.windows {
            Some(w) => {
                validate_windows_within(w, duration)?;
                w.clone()
            }
            None => traj.default_windows(),
        };
        let windows = window_indices(&window_seconds, control_period, cycles)?;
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
            window_seconds,
            window_len,
        })
    }

    /// The fitness windows (a, b] in seconds that J covers: the configured
    /// ones, or the trajectory's default.
    pub fn window_seconds(&self) -> &[[f64; 2]] {
        &self.window_seconds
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

    /// Whether the true position at k counts in the fitness, for k = 0..=K.
    pub fn in_window(&self) -> &[bool] {
        &self.in_window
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::params::{TrajectoryKind, TrajectoryParams};

    #[test]
    fn training_is_the_trajectory_then_the_extra_ones() {
        let plain = Scenario::training(&ServoParams::default()).unwrap();
        assert_eq!(plain.len(), 1);
        let mut servo = ServoParams {
            extra_trajectories: vec![
                TrajectoryParams {
                    kind: TrajectoryKind::CompositeB,
                    ..Default::default()
                },
                TrajectoryParams {
                    slope: 0.2,
                    windows: Some(vec![[1.0, 4.0]]),
                    ..Default::default()
                },
            ],
            ..ServoParams::default()
        };
        let training = Scenario::training(&servo).unwrap();
        assert_eq!(training.len(), 3);
        assert_eq!(training[0].reference(), plain[0].reference());
        assert_eq!(training[1].trajectory().duration(), 10.0);
        assert_eq!(
            training[1].params().trajectory.kind,
            TrajectoryKind::CompositeB
        );
        assert_eq!(training[2].window_seconds(), &[[1.0, 4.0]]);
        assert_eq!(training[2].reference()[1000], 0.2 * 1.0);
        // Each names the extra trajectory at fault.
        servo.extra_trajectories[1].slope = f64::NAN;
        let e = Scenario::training(&servo).unwrap_err().to_string();
        assert!(
            e.contains("servo.extra_trajectories[1].slope must be finite"),
            "{e}"
        );
        servo.extra_trajectories[1].slope = 0.2;
        servo.extra_trajectories[0].kind = TrajectoryKind::Csv;
        let e = Scenario::training(&servo).unwrap_err().to_string();
        assert!(
            e.contains("servo.extra_trajectories[0].csv must name a file"),
            "{e}"
        );
    }
}
