//! Reference trajectories p_ref(t) (docs/model.md §5): the learning triangle, the two
//! composite test trajectories and user CSV points.
//!
//! Choices the paper leaves open (docs/model.md lists them all):
//! - `reference(t)` clamps `t` to `[0, T]`: before 0 it gives p_ref(0), after T
//!   it holds p_ref(T). The simulator samples only `t ∈ [0, T]`.
//! - Composite (b) is written around its vertices, `0.05·t²` on [0, 2],
//!   `0.4 − 0.05·(t − 4)²` on [2, 6], `0.05·(8 − t)²` on [6, 8], 0 on [8, 10]:
//!   the exact integral of the piecewise-linear velocity, with the peak 0.4 at
//!   t = 4 and the return to 0 at t = 8 exact in floating point.
//! - Composite (a) evaluates its sine as `0.2 + 0.2·sin(π·(t − 3)/4)`.
//! - CSV: rows `t,p` (commas, surrounding whitespace ignored); the first
//!   non-blank line may be a header (it is one if it does not parse as two
//!   numbers); blank lines and lines starting with `#` are skipped. At least two
//!   points; `t` starts at exactly 0 and strictly increases; every value is
//!   finite. Between points p is interpolated linearly; the duration is the last t.

use std::f64::consts::PI;
use std::path::Path;

use crate::sim::params::{
    COMPOSITE_A_DURATION, COMPOSITE_B_DURATION, LEARNING_DURATION, LEARNING_WINDOWS,
    TrajectoryKind, TrajectoryParams,
};

/// A reference trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    shape: Shape,
    duration: f64,
}

#[derive(Clone, Debug, PartialEq)]
enum Shape {
    Learning {
        slope: f64,
    },
    CompositeA,
    CompositeB,
    /// Points (t_i, p_i) with t_0 = 0 and t strictly increasing.
    Points {
        t: Vec<f64>,
        p: Vec<f64>,
    },
}

/// Why a trajectory could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The CSV file could not be read.
    #[error("cannot read trajectory file {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// `kind = "csv"` without a file name.
    #[error("servo.trajectory.csv must name a file when servo.trajectory.kind = \"csv\"")]
    MissingCsvPath,
    /// A line is not two comma-separated numbers.
    #[error("{origin}:{line}: {message}")]
    Syntax {
        origin: String,
        line: usize,
        message: String,
    },
    /// A time or position is NaN or infinite.
    #[error("{origin}:{line}: {what} must be finite, got {value}")]
    NonFinite {
        origin: String,
        line: usize,
        what: &'static str,
        value: f64,
    },
    /// The first point's time is not 0.
    #[error("{origin}:{line}: the first point must be at t = 0, got t = {t}")]
    DoesNotStartAtZero { origin: String, line: usize, t: f64 },
    /// A time is not greater than the one before.
    #[error("{origin}:{line}: t must strictly increase, got t = {t} after t = {previous}")]
    NotIncreasing {
        origin: String,
        line: usize,
        t: f64,
        previous: f64,
    },
    /// Fewer than two points: no duration.
    #[error("{origin}: a trajectory needs at least two points (t, p), found {found}")]
    TooFewPoints { origin: String, found: usize },
}

impl Trajectory {
    /// The trajectory the parameters describe; reads the CSV file for `kind = "csv"`.
    pub fn from_params(p: &TrajectoryParams) -> Result<Trajectory, TrajectoryError> {
        match p.kind {
            TrajectoryKind::Learning => Ok(Trajectory::learning(p.slope)),
            TrajectoryKind::CompositeA => Ok(Trajectory::composite_a()),
            TrajectoryKind::CompositeB => Ok(Trajectory::composite_b()),
            TrajectoryKind::Csv => {
                let path = p.csv.as_deref().ok_or(TrajectoryError::MissingCsvPath)?;
                Trajectory::from_csv_file(path)
            }
        }
    }

    /// The learning trajectory of eq. 3: `v·t` on [0, 5], `v·(10 − t)` on (5, 10].
    pub fn learning(slope: f64) -> Trajectory {
        Trajectory {
            shape: Shape::Learning { slope },
            duration: LEARNING_DURATION,
        }
    }

    /// Composite (a), 16 s: steps at 1 s and 12 s, a sine from 3 s to 11 s.
    pub fn composite_a() -> Trajectory {
        Trajectory {
            shape: Shape::CompositeA,
            duration: COMPOSITE_A_DURATION,
        }
    }

    /// Composite (b), 10 s: piecewise parabolic, peak 0.4 at 4 s, back to 0 at 8 s.
    pub fn composite_b() -> Trajectory {
        Trajectory {
            shape: Shape::CompositeB,
            duration: COMPOSITE_B_DURATION,
        }
    }

    /// Reads a CSV file of `t,p` rows; errors name the file and line.
    fn from_csv_file(path: &Path) -> Result<Trajectory, TrajectoryError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| TrajectoryError::Io {
            path: origin.clone(),
            source,
        })?;
        Trajectory::from_csv_str(&text, &origin)
    }

    /// Parses CSV text of `t,p` rows; `origin` names the source in error messages.
    pub fn from_csv_str(text: &str, origin: &str) -> Result<Trajectory, TrajectoryError> {
        let mut ts: Vec<f64> = Vec::new();
        let mut ps: Vec<f64> = Vec::new();
        let mut seen_content = false;
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let content = raw.trim();
            if content.is_empty() || content.starts_with('#') {
                continue;
            }
            let first_content = !seen_content;
            seen_content = true;
            let fields: Vec<&str> = content.split(',').map(str::trim).collect();
            let parsed = match fields.as_slice() {
                [t, p] => t.parse::<f64>().ok().zip(p.parse::<f64>().ok()),
                _ => None,
            };
            let (t, p) = match parsed {
                Some(tp) => tp,
                None if first_content => continue, // a header
                None => {
                    let message = if fields.len() == 2 {
                        format!("expected two numbers `t,p`, got `{content}`")
                    } else {
                        format!(
                            "expected two comma-separated fields `t,p`, got {} in `{content}`",
                            fields.len()
                        )
                    };
                    return Err(TrajectoryError::Syntax {
                        origin: origin.to_string(),
                        line,
                        message,
                    });
                }
            };
            for (what, value) in [("t", t), ("p", p)] {
                if !value.is_finite() {
                    return Err(TrajectoryError::NonFinite {
                        origin: origin.to_string(),
                        line,
                        what,
                        value,
                    });
                }
            }
            match ts.last() {
                None if t != 0.0 => {
                    return Err(TrajectoryError::DoesNotStartAtZero {
                        origin: origin.to_string(),
                        line,
                        t,
                    });
                }
                Some(&previous) if t <= previous => {
                    return Err(TrajectoryError::NotIncreasing {
                        origin: origin.to_string(),
                        line,
                        t,
                        previous,
                    });
                }
                _ => {}
            }
            ts.push(t);
            ps.push(p);
        }
        if ts.len() < 2 {
            return Err(TrajectoryError::TooFewPoints {
                origin: origin.to_string(),
                found: ts.len(),
            });
        }
        let duration = *ts.last().expect("at least two points");
        Ok(Trajectory {
            shape: Shape::Points { t: ts, p: ps },
            duration,
        })
    }

    /// The length T of the trajectory in seconds.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The fitness windows (a, b] in seconds used when the config names none:
    /// (2, 5] and (7, 10] for the learning trajectory, (0, T] for the others.
    pub fn default_windows(&self) -> Vec<[f64; 2]> {
        match self.shape {
            Shape::Learning { .. } => LEARNING_WINDOWS.to_vec(),
            _ => vec![[0.0, self.duration]],
        }
    }

    /// The reference position p_ref(t); `t` is clamped to [0, T].
    pub fn reference(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.duration);
        match &self.shape {
            Shape::Learning { slope } => {
                if t <= 5.0 {
                    slope * t
                } else {
                    slope * (10.0 - t)
                }
            }
            Shape::CompositeA => {
                if t < 1.0 {
                    0.0
                } else if t < 3.0 {
                    0.2
                } else if t < 11.0 {
                    0.2 + 0.2 * (PI * (t - 3.0) / 4.0).sin()
                } else if t < 12.0 {
                    0.2
                } else {
                    0.0
                }
            }
            Shape::CompositeB => {
                if t <= 2.0 {
                    0.05 * t * t
                } else if t <= 6.0 {
                    let d = t - 4.0;
                    0.4 - 0.05 * d * d
                } else if t <= 8.0 {
                    let d = 8.0 - t;
                    0.05 * d * d
                } else {
                    0.0
                }
            }
            Shape::Points { t: ts, p: ps } => {
                // The segment [t_{i-1}, t_i] with t_{i-1} < t ≤ t_i (t = 0 gives the first point).
                let i = ts.partition_point(|&ti| ti < t);
                if i == 0 {
                    return ps[0];
                }
                let (t0, t1, p0, p1) = (ts[i - 1], ts[i], ps[i - 1], ps[i]);
                if t == t1 {
                    return p1;
                }
                p0 + (p1 - p0) * ((t - t0) / (t1 - t0))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learning_shape() {
        let tr = Trajectory::learning(0.1);
        assert_eq!(tr.duration(), 10.0);
        assert_eq!(tr.reference(0.0), 0.0);
        assert!((tr.reference(2.5) - 0.25).abs() < 1e-15);
        assert!((tr.reference(5.0) - 0.5).abs() < 1e-15);
        assert!((tr.reference(7.5) - 0.25).abs() < 1e-15);
        assert_eq!(tr.reference(10.0), 0.0);
        let steep = Trajectory::learning(0.3);
        assert!((steep.reference(5.0) - 1.5).abs() < 1e-15);
        assert_eq!(tr.default_windows(), vec![[2.0, 5.0], [7.0, 10.0]]);
    }

    #[test]
    fn composite_a_shape() {
        let tr = Trajectory::composite_a();
        assert_eq!(tr.duration(), 16.0);
        assert_eq!(tr.reference(0.999), 0.0);
        assert_eq!(tr.reference(1.0), 0.2);
        assert_eq!(tr.reference(2.999), 0.2);
        assert!((tr.reference(3.0) - 0.2).abs() < 1e-15);
        assert!((tr.reference(5.0) - 0.4).abs() < 1e-15); // sin(π/2)
        assert!((tr.reference(9.0) - 0.0).abs() < 1e-15); // sin(3π/2)
        assert!((tr.reference(10.999) - 0.2).abs() < 1e-3);
        assert_eq!(tr.reference(11.5), 0.2);
        assert_eq!(tr.reference(12.0), 0.0);
        assert_eq!(tr.reference(16.0), 0.0);
        assert_eq!(tr.default_windows(), vec![[0.0, 16.0]]);
    }

    #[test]
    fn composite_b_shape() {
        let tr = Trajectory::composite_b();
        assert_eq!(tr.duration(), 10.0);
        assert_eq!(tr.reference(0.0), 0.0);
        assert!((tr.reference(1.0) - 0.05).abs() < 1e-15);
        assert!((tr.reference(2.0) - 0.2).abs() < 1e-15);
        assert_eq!(tr.reference(4.0), 0.4);
        assert!((tr.reference(6.0) - 0.2).abs() < 1e-15);
        assert_eq!(tr.reference(8.0), 0.0);
        assert_eq!(tr.reference(9.0), 0.0);
        // Continuous, with the velocity of docs/model.md §5: 0.2 at 2 s, −0.2 at 6 s, 0 at 4 s and 8 s.
        let slope = |t: f64| (tr.reference(t + 1e-6) - tr.reference(t - 1e-6)) / 2e-6;
        assert!((slope(2.0) - 0.2).abs() < 1e-6);
        assert!(slope(4.0).abs() < 1e-6);
        assert!((slope(6.0) + 0.2).abs() < 1e-6);
        assert!(slope(8.0).abs() < 1e-6);
        assert!((slope(1.0) - 0.1).abs() < 1e-6);
        for k in 0..1000 {
            let t = k as f64 * 0.01;
            assert!((tr.reference(t) - tr.reference(t + 1e-9)).abs() < 1e-9);
        }
    }

    #[test]
    fn csv_with_header_interpolates() {
        let tr = Trajectory::from_csv_str("t, p\n0, 0\n1, 0.5\n\n# hold\n3,0.5\n4,-0.5\n", "x.csv")
            .unwrap();
        assert_eq!(tr.duration(), 4.0);
        assert_eq!(tr.reference(0.0), 0.0);
        assert_eq!(tr.reference(0.5), 0.25);
        assert_eq!(tr.reference(1.0), 0.5);
        assert_eq!(tr.reference(2.0), 0.5);
        assert_eq!(tr.reference(3.5), 0.0);
        assert_eq!(tr.reference(4.0), -0.5);
        assert_eq!(tr.reference(9.0), -0.5);
        assert_eq!(tr.default_windows(), vec![[0.0, 4.0]]);
    }

    #[test]
    fn csv_without_header() {
        let tr = Trajectory::from_csv_str("0,1\n2,3\n", "y").unwrap();
        assert_eq!(tr.reference(1.0), 2.0);
    }

    fn csv_err(text: &str) -> String {
        Trajectory::from_csv_str(text, "traj.csv")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn csv_errors_name_file_and_line() {
        assert_eq!(
            csv_err("t,p\n0,0\n1,x\n"),
            "traj.csv:3: expected two numbers `t,p`, got `1,x`"
        );
        assert_eq!(
            csv_err("0,0\n1,2,3\n"),
            "traj.csv:2: expected two comma-separated fields `t,p`, got 3 in `1,2,3`"
        );
        assert_eq!(
            csv_err("0.5,0\n1,0\n"),
            "traj.csv:1: the first point must be at t = 0, got t = 0.5"
        );
        assert_eq!(
            csv_err("0,0\n1,0\n1,1\n"),
            "traj.csv:3: t must strictly increase, got t = 1 after t = 1"
        );
        assert_eq!(
            csv_err("0,0\n2,0\n1,1\n"),
            "traj.csv:3: t must strictly increase, got t = 1 after t = 2"
        );
        assert_eq!(
            csv_err("0,0\n1,NaN\n"),
            "traj.csv:2: p must be finite, got NaN"
        );
        assert_eq!(
            csv_err("0,0\ninf,1\n"),
            "traj.csv:2: t must be finite, got inf"
        );
        assert_eq!(
            csv_err("t,p\n0,0\n"),
            "traj.csv: a trajectory needs at least two points (t, p), found 1"
        );
        assert_eq!(
            csv_err(""),
            "traj.csv: a trajectory needs at least two points (t, p), found 0"
        );
        // A second unparsable line is not a header.
        assert!(csv_err("t,p\ntime,pos\n").starts_with("traj.csv:2:"));
    }

    #[test]
    fn csv_file_from_params() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ramp.csv");
        std::fs::write(&path, "t,p\n0,0\n2,1\n").unwrap();
        let params = TrajectoryParams {
            kind: TrajectoryKind::Csv,
            csv: Some(path.clone()),
            ..TrajectoryParams::default()
        };
        let tr = Trajectory::from_params(&params).unwrap();
        assert_eq!(tr.reference(1.0), 0.5);

        let missing = TrajectoryParams {
            csv: Some(dir.path().join("nope.csv")),
            ..params.clone()
        };
        let err = Trajectory::from_params(&missing).unwrap_err().to_string();
        assert!(err.contains("nope.csv"), "{err}");

        std::fs::write(&path, "0,0\n0,1\n").unwrap();
        let err = Trajectory::from_params(&params).unwrap_err().to_string();
        assert!(err.starts_with(&format!("{}:2:", path.display())), "{err}");

        let no_path = TrajectoryParams {
            csv: None,
            ..params
        };
        assert!(matches!(
            Trajectory::from_params(&no_path),
            Err(TrajectoryError::MissingCsvPath)
        ));
    }
}
