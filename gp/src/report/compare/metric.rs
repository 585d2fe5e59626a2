//! What a comparison measures of each run, one definition per metric: its
//! key (CSV column), its label (tables and axes), whether it is read on a
//! log scale and which direction is better.

use crate::analysis::sensitivity::DEFAULT_ZOOM;

use super::super::tables::format_j;
use super::score::{CaseOutcomes, ScoredRun};

/// One measured quantity of a scored run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// J on the learning trajectory, the paper's fitness.
    JLearning,
    /// The share of the slope grid without the penalty.
    SlopeUnpenalized,
    /// The same share within ½ … 2 times the configured slope (the zoom of
    /// `servogp sensitivity`, which holds the slopes 0.05 and 0.2 the
    /// several-trajectories option trains on).
    SlopeZoomUnpenalized,
    /// The largest J within ½ … 2 times the configured slope: small only
    /// for a controller that tracks well at every slope of that range.
    JZoomWorst,
    /// J on composite trajectory (a).
    JCompositeA,
    /// J on composite trajectory (b).
    JCompositeB,
    /// Direction changes D of u on the learning trajectory (default band).
    DirectionChanges,
    /// Zero crossings Z of u on the learning trajectory.
    ZeroCrossings,
    /// Nodes of the champion as applied.
    Nodes,
    /// Nodes of its simplified form.
    SimplifiedNodes,
    /// The run's wall time.
    WallS,
}

impl Metric {
    /// Every metric, in the order of tables and CSV columns.
    pub const ALL: [Metric; 11] = [
        Metric::JLearning,
        Metric::SlopeUnpenalized,
        Metric::SlopeZoomUnpenalized,
        Metric::JZoomWorst,
        Metric::JCompositeA,
        Metric::JCompositeB,
        Metric::DirectionChanges,
        Metric::ZeroCrossings,
        Metric::Nodes,
        Metric::SimplifiedNodes,
        Metric::WallS,
    ];

    /// The CSV column and JSON key.
    pub fn key(self) -> &'static str {
        match self {
            Metric::JLearning => "j_learning",
            Metric::SlopeUnpenalized => "slope_unpenalized",
            Metric::SlopeZoomUnpenalized => "slope_zoom_unpenalized",
            Metric::JZoomWorst => "j_zoom_worst",
            Metric::JCompositeA => "j_composite_a",
            Metric::JCompositeB => "j_composite_b",
            Metric::DirectionChanges => "direction_changes",
            Metric::ZeroCrossings => "zero_crossings",
            Metric::Nodes => "nodes",
            Metric::SimplifiedNodes => "simplified_nodes",
            Metric::WallS => "wall_s",
        }
    }

    /// A short label for table headers and axes.
    pub fn label(self) -> &'static str {
        match self {
            Metric::JLearning => "J, learning",
            Metric::SlopeUnpenalized => "slopes unpenalized",
            Metric::SlopeZoomUnpenalized => "slopes ½–2× unpenalized",
            Metric::JZoomWorst => "worst J, slopes ½–2×",
            Metric::JCompositeA => "J, composite (a)",
            Metric::JCompositeB => "J, composite (b)",
            Metric::DirectionChanges => "D, learning",
            Metric::ZeroCrossings => "Z, learning",
            Metric::Nodes => "nodes",
            Metric::SimplifiedNodes => "simplified nodes",
            Metric::WallS => "wall time (s)",
        }
    }

    /// Whether values spread over decades (J).
    pub fn log_scale(self) -> bool {
        self.is_j()
    }

    /// Whether the value is a J under the paper's fitness (the paper's
    /// J_minPID is drawn beside it).
    pub fn is_j(self) -> bool {
        matches!(
            self,
            Metric::JLearning | Metric::JZoomWorst | Metric::JCompositeA | Metric::JCompositeB
        )
    }

    /// Whether a larger value is better (otherwise a smaller one is).
    pub fn higher_is_better(self) -> bool {
        matches!(
            self,
            Metric::SlopeUnpenalized | Metric::SlopeZoomUnpenalized
        )
    }

    /// Whether the value is a count (printed without decimals).
    fn is_count(self) -> bool {
        matches!(
            self,
            Metric::DirectionChanges
                | Metric::ZeroCrossings
                | Metric::Nodes
                | Metric::SimplifiedNodes
        )
    }

    /// A value as the tables print it: J as the report does, shares in per
    /// cent, counts whole when they are, the rest to one decimal.
    pub fn format(self, v: f64) -> String {
        if v.is_nan() {
            "–".into()
        } else if self.log_scale() {
            format_j(v)
        } else if self.higher_is_better() {
            format!("{:.0} %", 100.0 * v)
        } else if self.is_count() && v.fract() == 0.0 {
            format!("{v:.0}")
        } else {
            format!("{v:.1}")
        }
    }

    /// Its value from a controller's outcomes on the cases alone (NaN when
    /// the case could not be simulated); `None` for what only a run has
    /// (sizes, wall time).
    pub fn of_cases(self, c: &CaseOutcomes, slope_factors: &[f64]) -> Option<f64> {
        let learning = c.learning.outcome();
        Some(match self {
            Metric::JLearning => c.learning.j(),
            Metric::SlopeUnpenalized => {
                c.slope_unpenalized(slope_factors, (f64::NEG_INFINITY, f64::INFINITY))
            }
            Metric::SlopeZoomUnpenalized => c.slope_unpenalized(slope_factors, DEFAULT_ZOOM),
            Metric::JZoomWorst => c.slope_worst_j(slope_factors, DEFAULT_ZOOM),
            Metric::JCompositeA => c.composite_a.j(),
            Metric::JCompositeB => c.composite_b.j(),
            Metric::DirectionChanges => learning.map_or(f64::NAN, |o| o.direction_changes.into()),
            Metric::ZeroCrossings => learning.map_or(f64::NAN, |o| o.zero_crossings.into()),
            Metric::Nodes | Metric::SimplifiedNodes | Metric::WallS => return None,
        })
    }

    /// Its value for `run` (NaN when the case could not be simulated);
    /// `slope_factors` is the slope grid.
    pub fn of(self, run: &ScoredRun, slope_factors: &[f64]) -> f64 {
        match self {
            Metric::Nodes => run.nodes as f64,
            Metric::SimplifiedNodes => run.simplified_nodes as f64,
            Metric::WallS => run.wall_s,
            case => case.of_cases(&run.cases, slope_factors).unwrap_or(f64::NAN),
        }
    }
}
