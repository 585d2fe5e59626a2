//! Every parameter of the closed loop in one documented struct tree.
//!
//! [`ServoParams`] gathers the clocks (docs/model.md §1), the plant (§2), the sensors
//! (§4), the fitness (§6) and the trajectory (§5), each field with its unit and
//! default. It is read from TOML (every struct is `deny_unknown_fields` and
//! `default`, so a config file names only what it changes and a typo is an
//! error) and checked by [`ServoParams::validate`], whose messages name the
//! field by its path under `servo.` (the table the config presets embed it in).
//!
//! Choices the paper leaves open (docs/model.md lists them all):
//! - `coulomb_friction > static_friction` is accepted: the Stribeck curve then
//!   rises out of zero velocity instead of dipping, which is physically odd but
//!   well defined, and the sensitivity study scales F_c alone by up to 10×.
//! - `windows` are validated here against the duration of the built-in
//!   trajectories (learning 10 s, composite a 16 s, composite b 10 s); for a CSV
//!   trajectory the duration is known only after loading, so
//!   [`crate::sim::scenario::Scenario`] checks them again against the loaded trajectory.
//! - The learning trajectory's duration is fixed at 10 s whatever the slope.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// The whole parameter set of one simulated servo loop.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServoParams {
    /// Control period and plant sub-steps.
    pub clock: ClockParams,
    /// The servo-effector: gain, inertia, friction, control range.
    pub plant: PlantParams,
    /// How the controller sees position, velocity and acceleration.
    pub sensor: SensorParams,
    /// Fitness: the oscillation penalty.
    pub fitness: FitnessParams,
    /// The reference trajectory and its fitness windows.
    pub trajectory: TrajectoryParams,
    /// Further training trajectories beyond the paper (docs/model.md §12.4):
    /// the fitness is then the mean of the J on `trajectory` and on each of
    /// these, under the same servo. Default none (the paper's one trajectory);
    /// written only when set.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub extra_trajectories: Vec<TrajectoryParams>,
}

/// Clocks (docs/model.md §1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClockParams {
    /// Δ*, the control period in seconds: the controller runs once per period
    /// and its output is held by a zero-order hold. Default 1e-3 s.
    pub control_period: f64,
    /// N, plant integration sub-steps per control period (Δ = Δ*/N). Default 10.
    pub substeps: u32,
}

impl Default for ClockParams {
    fn default() -> Self {
        ClockParams {
            control_period: 1e-3,
            substeps: 10,
        }
    }
}

/// The servo-effector with Stribeck friction and a Karnopp stick band (docs/model.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// K, force per unit of control (force units per control unit). Default 1.
    pub gain: f64,
    /// I, inertia (force units per unit/s² of acceleration). Default 1.
    pub inertia: f64,
    /// F_s, static (breakaway) friction force. Default 3.
    pub static_friction: f64,
    /// F_c, Coulomb (kinetic) friction force. Default 0.5.
    pub coulomb_friction: f64,
    /// F_v, viscous friction coefficient (force per unit/s). Default 1.
    pub viscous_friction: f64,
    /// v_s, Stribeck velocity (unit/s). Default 0.1.
    pub stribeck_velocity: f64,
    /// α, half-width of the Karnopp stick band (unit/s): |v| < α counts as zero velocity. Default 0.01.
    pub stick_band: f64,
    /// Lower end of the applied control range. Default −10.
    pub control_min: f64,
    /// Upper end of the applied control range. Default 10.
    pub control_max: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        PlantParams {
            gain: 1.0,
            inertia: 1.0,
            static_friction: 3.0,
            coulomb_friction: 0.5,
            viscous_friction: 1.0,
            stribeck_velocity: 0.1,
            stick_band: 0.01,
            control_min: -10.0,
            control_max: 10.0,
        }
    }
}

/// Which sensor model conditions the plant's samples (docs/model.md §4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorKind {
    /// Exact position, velocity and acceleration (paper §3.2).
    #[default]
    Ideal,
    /// Quantized position; velocity and acceleration by differences (paper §3.3, scenario a).
    RealA,
    /// Quantized position; velocity and acceleration by a filtered derivative (scenario b).
    RealB,
}

/// Sensor parameters (docs/model.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// The sensor model. Default ideal.
    pub kind: SensorKind,
    /// n, encoder counts per unit of position (real sensors only). Default 10 000 (0.1 mm).
    pub counts_per_unit: f64,
    /// T_f, time constant of the filtered derivative in seconds (real-b only). Default 0.002 s.
    pub filter_time_constant: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        SensorParams {
            kind: SensorKind::Ideal,
            counts_per_unit: 10_000.0,
            filter_time_constant: 0.002,
        }
    }
}

/// Fitness parameters (docs/model.md §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitnessParams {
    /// Whether the oscillation penalty applies (off reproduces the bang-bang results of §3.1). Default true.
    pub penalty_enabled: bool,
    /// The largest number of sign changes of the applied control that is not penalized. Default 20.
    pub zero_crossing_limit: u32,
    /// Added to J when the limit is exceeded. Default 1e6.
    pub penalty: f64,
    /// Which count of oscillation the penalty limits (docs/model.md §6, §12.3).
    /// Default zero crossings, the paper's; written only when it is not.
    #[serde(skip_serializing_if = "Oscillation::is_default")]
    pub oscillation: Oscillation,
    /// The largest number of direction changes of the applied control (sign
    /// changes of Δu within the fitness windows) that is not penalized, when
    /// `oscillation` is direction changes. Default 20; written only when it is not.
    #[serde(skip_serializing_if = "is_default_direction_change_limit")]
    pub direction_change_limit: u32,
    /// The hysteresis of the direction-change count: the control must move
    /// back by more than this from its last extreme for a change to count,
    /// so wiggles smaller than the band are not chatter (0: every sign
    /// change of Δu counts). Default 0.1, 0.5 % of the default control
    /// range; written only when it is not.
    #[serde(skip_serializing_if = "is_default_direction_change_band")]
    pub direction_change_band: f64,
}

/// The default of [`FitnessParams::direction_change_band`]: the PID and a
/// linear PD controller on the learning trajectory count no direction
/// change with it, while unipolar bang-bang chatter still counts hundreds
/// (docs/model.md §12.3).
pub const DEFAULT_DIRECTION_CHANGE_BAND: f64 = 0.1;

fn is_default_direction_change_band(band: &f64) -> bool {
    band.to_bits() == DEFAULT_DIRECTION_CHANGE_BAND.to_bits()
}

/// The default of [`FitnessParams::direction_change_limit`].
pub const DEFAULT_DIRECTION_CHANGE_LIMIT: u32 = 20;

fn is_default_direction_change_limit(limit: &u32) -> bool {
    *limit == DEFAULT_DIRECTION_CHANGE_LIMIT
}

/// What the oscillation penalty counts (docs/model.md §6, §12.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Oscillation {
    /// Z, the sign changes of the applied control u* (the paper's).
    #[default]
    ZeroCrossings,
    /// D, the sign changes of Δu* within the fitness windows: also catches
    /// chatter that never changes the sign of u*.
    DirectionChanges,
}

impl Oscillation {
    /// The name used in configuration files and by `--set`.
    pub fn name(self) -> &'static str {
        match self {
            Oscillation::ZeroCrossings => "zero-crossings",
            Oscillation::DirectionChanges => "direction-changes",
        }
    }

    fn is_default(&self) -> bool {
        *self == Oscillation::default()
    }
}

impl Default for FitnessParams {
    fn default() -> Self {
        FitnessParams {
            penalty_enabled: true,
            zero_crossing_limit: 20,
            penalty: 1e6,
            oscillation: Oscillation::ZeroCrossings,
            direction_change_limit: DEFAULT_DIRECTION_CHANGE_LIMIT,
            direction_change_band: DEFAULT_DIRECTION_CHANGE_BAND,
        }
    }
}

impl FitnessParams {
    /// These settings with the options beyond the paper (what the penalty
    /// counts, the direction-change limit and band) at their defaults.
    pub fn paper(&self) -> FitnessParams {
        let defaults = FitnessParams::default();
        FitnessParams {
            oscillation: defaults.oscillation,
            direction_change_limit: defaults.direction_change_limit,
            direction_change_band: defaults.direction_change_band,
            ..self.clone()
        }
    }

    /// The settings beyond the paper that are at their default, which the
    /// serialization leaves out, as TOML lines with a comment each (what
    /// `servogp config --show` adds so that it shows every setting).
    pub fn unwritten_defaults_toml(&self) -> String {
        [
            (
                self.oscillation.is_default(),
                "oscillation = \"zero-crossings\"  # \"direction-changes\": the penalty also counts reversals of u (docs/model.md §12.3)",
            ),
            (
                is_default_direction_change_limit(&self.direction_change_limit),
                "direction_change_limit = 20  # with direction changes: the largest D not penalized",
            ),
            (
                is_default_direction_change_band(&self.direction_change_band),
                "direction_change_band = 0.1  # with direction changes: how far u must move back from an extreme to count",
            ),
        ]
        .iter()
        .filter(|(unwritten, _)| *unwritten)
        .map(|(_, line)| format!("{line}\n"))
        .collect()
    }

    /// The direction changes a persisted record (`run.json`, `summary.json`)
    /// holds: `Some(d)` only when the penalty counts direction changes, so
    /// that the records of configurations without the option keep their
    /// bytes; interactive outputs always show them.
    pub fn recorded_direction_changes(&self, direction_changes: u32) -> Option<u32> {
        (self.oscillation == Oscillation::DirectionChanges).then_some(direction_changes)
    }
}

/// The shape of the reference trajectory (docs/model.md §5).
/// Its names in configuration files are those of [`TrajectoryKind::name`]
/// (kebab case).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrajectoryKind {
    /// The triangle of eq. 3, 10 s: up at `slope` for 5 s, back down for 5 s.
    #[default]
    Learning,
    /// Composite (a), 16 s: steps and a sine.
    CompositeA,
    /// Composite (b), 10 s: piecewise parabolic.
    CompositeB,
    /// User points (t, p) from a CSV file, linearly interpolated.
    Csv,
}

/// The reference trajectory and the fitness windows (docs/model.md §5, §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryParams {
    /// Which trajectory. Default learning.
    pub kind: TrajectoryKind,
    /// v, the slope of the learning trajectory in unit/s (ignored by the others). Default 0.1.
    pub slope: f64,
    /// The CSV file of (t, p) rows, required when `kind = "csv"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<PathBuf>,
    /// Fitness windows (a, b] in seconds; `None` uses the trajectory's own
    /// (learning: (2, 5] and (7, 10]; the others: the whole run (0, T]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub windows: Option<Vec<[f64; 2]>>,
}

impl Default for TrajectoryParams {
    fn default() -> Self {
        TrajectoryParams {
            kind: TrajectoryKind::Learning,
            slope: 0.1,
            csv: None,
            windows: None,
        }
    }
}

impl SensorKind {
    /// The name used by `--sensor` and in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Ideal => "ideal",
            SensorKind::RealA => "real-a",
            SensorKind::RealB => "real-b",
        }
    }
}

impl TrajectoryKind {
    /// The trajectories built in (all but CSV), as `--trajectory` names them.
    pub const BUILT_IN: [TrajectoryKind; 3] = [
        TrajectoryKind::Learning,
        TrajectoryKind::CompositeA,
        TrajectoryKind::CompositeB,
    ];

    /// The built-in trajectory called `name`, if any.
    pub fn built_in(name: &str) -> Option<TrajectoryKind> {
        TrajectoryKind::BUILT_IN
            .into_iter()
            .find(|k| k.name() == name)
    }

    /// The name used by `--trajectory` and in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            TrajectoryKind::Learning => "learning",
            TrajectoryKind::CompositeA => "composite-a",
            TrajectoryKind::CompositeB => "composite-b",
            TrajectoryKind::Csv => "csv",
        }
    }

    /// Duration in seconds of a built-in trajectory; `None` for CSV (known only after loading).
    fn builtin_duration(self) -> Option<f64> {
        match self {
            TrajectoryKind::Learning => Some(LEARNING_DURATION),
            TrajectoryKind::CompositeA => Some(COMPOSITE_A_DURATION),
            TrajectoryKind::CompositeB => Some(COMPOSITE_B_DURATION),
            TrajectoryKind::Csv => None,
        }
    }
}

/// The learning trajectory's length in seconds (eq. 3), whatever its slope.
pub const LEARNING_DURATION: f64 = 10.0;
/// The fitness windows (a, b] of the learning trajectory, in seconds, when
/// the configuration names none (docs/model.md §5).
pub const LEARNING_WINDOWS: [[f64; 2]; 2] = [[2.0, 5.0], [7.0, 10.0]];
/// Composite (a)'s length in seconds.
pub const COMPOSITE_A_DURATION: f64 = 16.0;
/// Composite (b)'s length in seconds.
pub const COMPOSITE_B_DURATION: f64 = 10.0;

/// A parameter set that cannot be simulated.
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    /// A field holds a value outside its domain; `field` is its path, e.g. `servo.clock.substeps`.
    #[error("{field} {requirement}, got {got}")]
    Invalid {
        field: String,
        requirement: String,
        got: String,
    },
    /// The TOML text could not be read as a `ServoParams` (syntax, type or unknown key).
    #[error("invalid servo parameters: {0}")]
    Toml(#[from] toml::de::Error),
}

fn invalid(field: &str, requirement: &str, got: impl std::fmt::Display) -> ParamError {
    ParamError::Invalid {
        field: field.to_string(),
        requirement: requirement.to_string(),
        got: got.to_string(),
    }
}

fn require_positive_finite(field: &str, x: f64) -> Result<(), ParamError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, "must be finite and greater than 0", x))
    }
}

fn require_non_negative_finite(field: &str, x: f64) -> Result<(), ParamError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, "must be finite and at least 0", x))
    }
}

impl ServoParams {
    /// Checks every field; the error names the first offending field by its path.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_trajectory()?;
        for (i, extra) in self.extra_trajectories.iter().enumerate() {
            self.with_trajectory(extra)
                .validate_trajectory()
                .map_err(|e| match e {
                    ParamError::Invalid {
                        field,
                        requirement,
                        got,
                    } => ParamError::Invalid {
                        field: field.replacen(
                            "servo.trajectory.",
                            &format!("servo.extra_trajectories[{i}]."),
                            1,
                        ),
                        requirement,
                        got,
                    },
                    other => other,
                })?;
        }
        Ok(())
    }

    /// These parameters under the paper's fitness: the configured
    /// trajectory alone (no extra trajectories) and the fitness options
    /// beyond the paper at their defaults, every other setting kept; the
    /// servo on which a J means the same whatever options a run trained with.
    pub fn with_paper_fitness(&self) -> ServoParams {
        let mut out = self.with_trajectory(&self.trajectory);
        out.fitness = self.fitness.paper();
        out
    }

    /// These parameters with `trajectory` as the (only) trajectory: the
    /// servo of one of the training trajectories.
    pub fn with_trajectory(&self, trajectory: &TrajectoryParams) -> ServoParams {
        ServoParams {
            trajectory: trajectory.clone(),
            extra_trajectories: Vec::new(),
            ..self.clone()
        }
    }

    /// The servo of each training trajectory: `trajectory`, then each of
    /// `extra_trajectories`.
    pub fn training(&self) -> Vec<ServoParams> {
        std::iter::once(&self.trajectory)
            .chain(&self.extra_trajectories)
            .map(|t| self.with_trajectory(t))
            .collect()
    }

    /// [`ServoParams::validate`] for the loop and `trajectory` alone.
    fn validate_trajectory(&self) -> Result<(), ParamError> {
        self.validate_loop()?;
        let t = &self.trajectory;
        if !t.slope.is_finite() {
            return Err(invalid("servo.trajectory.slope", "must be finite", t.slope));
        }
        if t.kind == TrajectoryKind::Csv && t.csv.is_none() {
            return Err(invalid(
                "servo.trajectory.csv",
                "must name a file when servo.trajectory.kind = \"csv\"",
                "none",
            ));
        }
        if let (Some(duration), Some(windows)) = (t.kind.builtin_duration(), &t.windows) {
            validate_windows_within(windows, duration)?;
        }
        Ok(())
    }

    /// Settings that are valid but make the experiment pointless (a servo
    /// that can never move, a parameter the chosen model ignores), each as
    /// a sentence naming the setting and why; empty when there are none.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let p = &self.plant;
        let max_force = p.gain * p.control_max.abs().max(p.control_min.abs());
        if p.static_friction >= max_force {
            out.push(format!(
                "servo.plant.static_friction = {} is at or above the largest force the control can \
                 apply (servo.plant.gain × max |u| = {max_force}): the servo can never break away",
                p.static_friction
            ));
        }
        if p.control_min >= 0.0 || p.control_max <= 0.0 {
            out.push(format!(
                "the control range [{}, {}] (servo.plant.control_min, control_max) does not \
                 include both signs: the servo can push one way only",
                p.control_min, p.control_max
            ));
        }
        if p.coulomb_friction > p.static_friction {
            out.push(format!(
                "servo.plant.coulomb_friction = {} is above static_friction = {}: the friction \
                 rises out of standstill instead of dipping (no Stribeck effect, no stick-slip)",
                p.coulomb_friction, p.static_friction
            ));
        }
        let defaults = ServoParams::default();
        if self.sensor.kind == SensorKind::Ideal {
            if self.sensor.counts_per_unit != defaults.sensor.counts_per_unit {
                out.push(
                    "servo.sensor.counts_per_unit is set but the ideal sensor does not quantize"
                        .to_string(),
                );
            }
        } else if 1.0 / self.sensor.counts_per_unit >= 0.1 * (5.0 * self.trajectory.slope).abs()
            && self.trajectory.slope != 0.0
        {
            out.push(format!(
                "servo.sensor.counts_per_unit = {}: one count ({} units) is a tenth or more of \
                 the learning trajectory's travel, the controller sees little but quantization",
                self.sensor.counts_per_unit,
                1.0 / self.sensor.counts_per_unit
            ));
        }
        if self.sensor.kind != SensorKind::RealB
            && self.sensor.filter_time_constant != defaults.sensor.filter_time_constant
        {
            out.push(
                "servo.sensor.filter_time_constant is set but only the real-b sensor filters"
                    .to_string(),
            );
        }
        let t = &self.trajectory;
        if t.kind == TrajectoryKind::Learning && t.slope == 0.0 {
            out.push(
                "servo.trajectory.slope = 0: the reference stays at 0, so any controller that \
                 does nothing is ideal"
                    .to_string(),
            );
        }
        if t.kind != TrajectoryKind::Learning && t.slope != defaults.trajectory.slope {
            out.push(format!(
                "servo.trajectory.slope is set but only the learning trajectory has a slope (the \
                 trajectory is {})",
                t.kind.name()
            ));
        }
        if t.kind != TrajectoryKind::Csv && t.csv.is_some() {
            out.push(format!(
                "servo.trajectory.csv is set but servo.trajectory.kind is {}, so the file is not read",
                t.kind.name()
            ));
        }
        let f = &self.fitness;
        if f.oscillation == Oscillation::ZeroCrossings
            && f.direction_change_limit != DEFAULT_DIRECTION_CHANGE_LIMIT
        {
            out.push(format!(
                "servo.fitness.direction_change_limit is set but servo.fitness.oscillation is {}, \
                 so the penalty counts zero crossings",
                f.oscillation.name()
            ));
        }
        if f.penalty_enabled && f.penalty == 0.0 {
            out.push(
                "servo.fitness.penalty = 0 with penalty_enabled: the zero-crossing penalty adds nothing"
                    .to_string(),
            );
        }
        out
    }

    /// Checks everything except where the trajectory comes from (used when the
    /// caller supplies the trajectory itself): clocks, plant, sensor, fitness
    /// and the shape of the windows.
    pub(crate) fn validate_loop(&self) -> Result<(), ParamError> {
        let c = &self.clock;
        if c.substeps < 1 {
            return Err(invalid(
                "servo.clock.substeps",
                "must be at least 1",
                c.substeps,
            ));
        }
        require_positive_finite("servo.clock.control_period", c.control_period)?;
        let substep = c.control_period / f64::from(c.substeps);
        if !(substep.is_normal() && substep > 0.0) {
            return Err(invalid(
                "servo.clock.control_period / servo.clock.substeps",
                "must be a positive normal number",
                substep,
            ));
        }

        let p = &self.plant;
        require_positive_finite("servo.plant.gain", p.gain)?;
        require_positive_finite("servo.plant.inertia", p.inertia)?;
        require_non_negative_finite("servo.plant.static_friction", p.static_friction)?;
        require_non_negative_finite("servo.plant.coulomb_friction", p.coulomb_friction)?;
        require_non_negative_finite("servo.plant.viscous_friction", p.viscous_friction)?;
        require_positive_finite("servo.plant.stribeck_velocity", p.stribeck_velocity)?;
        require_positive_finite("servo.plant.stick_band", p.stick_band)?;
        if !p.control_min.is_finite() {
            return Err(invalid(
                "servo.plant.control_min",
                "must be finite",
                p.control_min,
            ));
        }
        if !p.control_max.is_finite() {
            return Err(invalid(
                "servo.plant.control_max",
                "must be finite",
                p.control_max,
            ));
        }
        if p.control_min >= p.control_max {
            return Err(invalid(
                "servo.plant.control_min",
                &format!(
                    "must be less than servo.plant.control_max ({})",
                    p.control_max
                ),
                p.control_min,
            ));
        }

        let s = &self.sensor;
        require_positive_finite("servo.sensor.counts_per_unit", s.counts_per_unit)?;
        require_positive_finite("servo.sensor.filter_time_constant", s.filter_time_constant)?;

        require_non_negative_finite("servo.fitness.penalty", self.fitness.penalty)?;
        require_non_negative_finite(
            "servo.fitness.direction_change_band",
            self.fitness.direction_change_band,
        )?;

        if let Some(windows) = &self.trajectory.windows {
            validate_window_shapes(windows)?;
        }
        Ok(())
    }
}

/// Every window must be finite with 0 ≤ a < b, and there must be at least one.
fn validate_window_shapes(windows: &[[f64; 2]]) -> Result<(), ParamError> {
    if windows.is_empty() {
        return Err(invalid(
            "servo.trajectory.windows",
            "must hold at least one window (omit the key for the trajectory's default)",
            "[]",
        ));
    }
    for (i, &[a, b]) in windows.iter().enumerate() {
        let field = format!("servo.trajectory.windows[{i}]");
        if !(a.is_finite() && b.is_finite()) {
            return Err(invalid(&field, "must be finite", format!("({a}, {b}]")));
        }
        if a < 0.0 {
            return Err(invalid(
                &field,
                "must start at or after 0 s",
                format!("({a}, {b}]"),
            ));
        }
        if a >= b {
            return Err(invalid(
                &field,
                "must have its start before its end",
                format!("({a}, {b}]"),
            ));
        }
    }
    Ok(())
}

/// Every window must end within the trajectory (a tolerance of 1e-9 relative
/// absorbs decimal input such as 16.000000000000004).
pub(crate) fn validate_windows_within(
    windows: &[[f64; 2]],
    duration: f64,
) -> Result<(), ParamError> {
    validate_window_shapes(windows)?;
    for (i, &[a, b]) in windows.iter().enumerate() {
        if b > duration * (1.0 + 1e-9) {
            return Err(invalid(
                &format!("servo.trajectory.windows[{i}]"),
                &format!("must end within the trajectory (0, {duration}] s"),
                format!("({a}, {b}]"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses TOML text (the fields of `ServoParams` at top level) and validates it.
    fn from_toml_str(text: &str) -> Result<ServoParams, ParamError> {
        let params: ServoParams = toml::from_str(text)?;
        params.validate()?;
        Ok(params)
    }

    #[test]
    fn defaults_are_the_papers() {
        let p = ServoParams::default();
        assert_eq!(p.clock.control_period, 1e-3);
        assert_eq!(p.clock.substeps, 10);
        assert_eq!(p.plant.static_friction, 3.0);
        assert_eq!(p.plant.coulomb_friction, 0.5);
        assert_eq!(p.plant.stribeck_velocity, 0.1);
        assert_eq!(p.plant.stick_band, 0.01);
        assert_eq!(p.sensor.counts_per_unit, 10_000.0);
        assert_eq!(p.fitness.zero_crossing_limit, 20);
        assert_eq!(p.fitness.oscillation, Oscillation::ZeroCrossings);
        assert_eq!(p.fitness.direction_change_limit, 20);
        assert_eq!(p.fitness.penalty, 1e6);
        assert_eq!(p.trajectory.slope, 0.1);
        p.validate().unwrap();
    }

    #[test]
    fn kind_names_are_the_file_spellings() {
        for kind in [SensorKind::Ideal, SensorKind::RealA, SensorKind::RealB] {
            let text = toml::Value::try_from(kind).unwrap();
            assert_eq!(text.as_str(), Some(kind.name()));
        }
        for kind in [
            TrajectoryKind::Learning,
            TrajectoryKind::CompositeA,
            TrajectoryKind::CompositeB,
            TrajectoryKind::Csv,
        ] {
            let text = toml::Value::try_from(kind).unwrap();
            assert_eq!(text.as_str(), Some(kind.name()));
        }
    }

    #[test]
    fn pointless_settings_warn_and_the_defaults_do_not() {
        for kind in [SensorKind::Ideal, SensorKind::RealA, SensorKind::RealB] {
            let mut p = ServoParams::default();
            p.sensor.kind = kind;
            assert_eq!(p.warnings(), Vec::<String>::new(), "{kind:?}");
        }
        let mut p = ServoParams::default();
        p.plant.static_friction = 30.0;
        let w = p.warnings();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("servo.plant.static_friction = 30") && w[0].contains("never break away"),
            "{w:?}"
        );
        let mut p = ServoParams::default();
        p.plant.control_min = 0.0;
        p.trajectory.kind = TrajectoryKind::CompositeA;
        p.trajectory.slope = 0.2;
        p.sensor.filter_time_constant = 0.01;
        let w = p.warnings().join("\n");
        for needle in ["one way only", "only the learning", "only the real-b"] {
            assert!(w.contains(needle), "{needle}: {w}");
        }
    }

    #[test]
    fn toml_round_trip_default_and_modified() {
        let default = ServoParams::default();
        let text = toml::to_string(&default).unwrap();
        assert_eq!(toml::from_str::<ServoParams>(&text).unwrap(), default);

        let mut p = ServoParams::default();
        p.clock.substeps = 7;
        p.plant.coulomb_friction = 0.123456789;
        p.sensor.kind = SensorKind::RealB;
        p.fitness.penalty_enabled = false;
        p.trajectory.kind = TrajectoryKind::Csv;
        p.trajectory.csv = Some(PathBuf::from("traj/x.csv"));
        p.trajectory.windows = Some(vec![[0.5, 1.25], [3.0, 4.0]]);
        let text = toml::to_string(&p).unwrap();
        assert!(text.contains("kind = \"real-b\""), "{text}");
        assert!(text.contains("kind = \"csv\""), "{text}");
        let back = from_toml_str(&text).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn oscillation_options_are_written_only_when_set() {
        let text = toml::to_string(&ServoParams::default()).unwrap();
        assert!(
            !text.contains("oscillation") && !text.contains("direction_change"),
            "{text}"
        );
        let mut p = ServoParams::default();
        p.fitness.oscillation = Oscillation::DirectionChanges;
        let text = toml::to_string(&p).unwrap();
        assert!(
            text.contains("oscillation = \"direction-changes\""),
            "{text}"
        );
        assert!(!text.contains("direction_change_limit"), "{text}");
        assert_eq!(from_toml_str(&text).unwrap(), p);
        p.fitness.direction_change_limit = 0;
        let text = toml::to_string(&p).unwrap();
        assert!(text.contains("direction_change_limit = 0"), "{text}");
        assert_eq!(from_toml_str(&text).unwrap(), p);
        assert_eq!(p.warnings(), Vec::<String>::new());
        // A limit the chosen count does not use is pointless.
        p.fitness.oscillation = Oscillation::ZeroCrossings;
        let w = p.warnings().join("\n");
        assert!(
            w.contains("servo.fitness.direction_change_limit is set"),
            "{w}"
        );
        let err = from_toml_str("[fitness]\noscillation = \"reversals\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("zero-crossings") && err.contains("direction-changes"),
            "{err}"
        );
        for o in [Oscillation::ZeroCrossings, Oscillation::DirectionChanges] {
            assert_eq!(toml::Value::try_from(o).unwrap().as_str(), Some(o.name()));
        }
    }

    #[test]
    fn partial_toml_keeps_defaults() {
        let p =
            from_toml_str("[sensor]\nkind = \"real-a\"\n[trajectory]\nkind = \"composite-b\"\n")
                .unwrap();
        assert_eq!(p.sensor.kind, SensorKind::RealA);
        assert_eq!(p.sensor.counts_per_unit, 10_000.0);
        assert_eq!(p.trajectory.kind, TrajectoryKind::CompositeB);
        assert_eq!(p.plant, PlantParams::default());
    }

    #[test]
    fn unknown_keys_are_rejected_at_every_level() {
        for text in [
            "bogus = 1\n",
            "[clock]\ncontrol_periodd = 0.001\n",
            "[plant]\nfriction = 3.0\n",
            "[sensor]\nkind = \"ideal\"\nnoise = 1\n",
            "[fitness]\npenalty_on = true\n",
            "[trajectory]\nslop = 0.2\n",
            "[sensor]\nkind = \"real-c\"\n",
        ] {
            let err = from_toml_str(text).unwrap_err();
            assert!(matches!(err, ParamError::Toml(_)), "{text}: {err}");
        }
    }

    fn rejected(edit: impl FnOnce(&mut ServoParams)) -> String {
        let mut p = ServoParams::default();
        edit(&mut p);
        p.validate().unwrap_err().to_string()
    }

    #[test]
    fn invalid_values_are_rejected_with_their_path() {
        assert_eq!(
            rejected(|p| p.clock.substeps = 0),
            "servo.clock.substeps must be at least 1, got 0"
        );
        assert!(
            rejected(|p| p.clock.control_period = 0.0).starts_with("servo.clock.control_period")
        );
        assert!(
            rejected(|p| p.clock.control_period = f64::NAN)
                .starts_with("servo.clock.control_period")
        );
        assert!(
            rejected(|p| p.clock.control_period = -1e-3).starts_with("servo.clock.control_period")
        );
        assert!(
            rejected(|p| {
                p.clock.control_period = 1e-300;
                p.clock.substeps = u32::MAX;
            })
            .contains("positive normal")
        );
        assert!(rejected(|p| p.plant.gain = 0.0).starts_with("servo.plant.gain"));
        assert!(rejected(|p| p.plant.inertia = f64::INFINITY).starts_with("servo.plant.inertia"));
        assert!(
            rejected(|p| p.plant.static_friction = -0.1).starts_with("servo.plant.static_friction")
        );
        assert!(
            rejected(|p| p.plant.coulomb_friction = f64::NAN)
                .starts_with("servo.plant.coulomb_friction")
        );
        assert!(
            rejected(|p| p.plant.viscous_friction = -1.0)
                .starts_with("servo.plant.viscous_friction")
        );
        assert!(
            rejected(|p| p.plant.stribeck_velocity = 0.0)
                .starts_with("servo.plant.stribeck_velocity")
        );
        assert!(rejected(|p| p.plant.stick_band = 0.0).starts_with("servo.plant.stick_band"));
        assert!(rejected(|p| p.plant.control_min = 10.0).starts_with("servo.plant.control_min"));
        assert!(
            rejected(|p| p.sensor.counts_per_unit = 0.0)
                .starts_with("servo.sensor.counts_per_unit")
        );
        assert!(
            rejected(|p| p.sensor.filter_time_constant = -0.002)
                .starts_with("servo.sensor.filter_time_constant")
        );
        assert!(rejected(|p| p.fitness.penalty = -1.0).starts_with("servo.fitness.penalty"));
        assert!(rejected(|p| p.fitness.penalty = f64::NAN).starts_with("servo.fitness.penalty"));
        assert!(rejected(|p| p.trajectory.slope = f64::NAN).starts_with("servo.trajectory.slope"));
        assert!(
            rejected(|p| p.trajectory.kind = TrajectoryKind::Csv)
                .starts_with("servo.trajectory.csv")
        );
        assert!(
            rejected(|p| p.trajectory.windows = Some(vec![[2.0, 5.0], [5.0, 5.0]]))
                .starts_with("servo.trajectory.windows[1]")
        );
        assert!(
            rejected(|p| p.trajectory.windows = Some(vec![[-1.0, 5.0]]))
                .starts_with("servo.trajectory.windows[0]")
        );
        assert!(
            rejected(|p| p.trajectory.windows = Some(vec![[9.0, 10.5]]))
                .contains("within the trajectory")
        );
        assert!(
            rejected(|p| p.trajectory.windows = Some(vec![]))
                .starts_with("servo.trajectory.windows")
        );
        // Composite a lasts 16 s, so (9, 16] is fine there.
        let mut p = ServoParams::default();
        p.trajectory.kind = TrajectoryKind::CompositeA;
        p.trajectory.windows = Some(vec![[9.0, 16.0]]);
        p.validate().unwrap();
    }

    #[test]
    fn coulomb_above_static_friction_is_allowed() {
        let mut p = ServoParams::default();
        p.plant.coulomb_friction = 5.0;
        p.validate().unwrap();
    }

    #[test]
    fn invalid_values_in_toml_are_rejected() {
        let err = from_toml_str("[clock]\nsubsteps = 0\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "servo.clock.substeps must be at least 1, got 0"
        );
    }

    #[test]
    fn the_paper_fitness_drops_extra_trajectories_and_the_direction_count() {
        let mut servo = ServoParams::default();
        servo.plant.static_friction = 2.5;
        servo.fitness.oscillation = Oscillation::DirectionChanges;
        servo.fitness.direction_change_limit = 3;
        servo.fitness.direction_change_band = 0.0;
        servo.extra_trajectories = vec![TrajectoryParams {
            slope: 0.2,
            ..TrajectoryParams::default()
        }];
        let paper = servo.with_paper_fitness();
        let mut expected = ServoParams::default();
        expected.plant.static_friction = 2.5;
        assert_eq!(paper, expected);
    }
}
