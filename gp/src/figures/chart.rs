//! Line charts: one or more panels of series over shared conventions.
//!
//! Each [`Panel`] has labelled axes (with units in the label), linear or
//! log scales (log axes tick and label every decade as `1e-6`), a legend,
//! dashed labelled reference lines (such as the paper's J_minPID) and
//! shaded x spans (fitness windows, PID intervals). Non-finite points, and
//! non-positive ones on a log axis, break a line instead of ending the
//! chart. Long series are drawn through a min/max envelope per pixel
//! column, which keeps every spike; the CSV beside the figure holds every point.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use super::{Figure, FigureError, SANS};

/// How an axis maps values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// One axis: its label (with units), scale and, optionally, a fixed range.
#[derive(Clone, Debug)]
pub struct Axis {
    pub label: String,
    pub scale: Scale,
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis fitted to the data.
    pub fn linear(label: &str) -> Axis {
        Axis {
            label: label.to_string(),
            scale: Scale::Linear,
            range: None,
        }
    }

    /// A log axis fitted to the data (whole decades).
    pub fn log(label: &str) -> Axis {
        Axis {
            scale: Scale::Log,
            ..Axis::linear(label)
        }
    }

    /// The same axis over a fixed range.
    pub fn over(mut self, from: f64, to: f64) -> Axis {
        self.range = Some((from, to));
        self
    }
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// The SVG class suffix (`series-CLASS`): letters, digits, `-`, `_`.
    pub class: String,
    /// The legend entry (empty: none).
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub dashed: bool,
}

impl Series {
    /// A solid series.
    pub fn new(class: &str, label: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Series {
        Series {
            class: class.to_string(),
            label: label.to_string(),
            points,
            color,
            dashed: false,
        }
    }

    /// The same series drawn dashed.
    pub fn dashed(mut self) -> Series {
        self.dashed = true;
        self
    }
}

/// A horizontal dashed line at `y`, labelled in the legend.
#[derive(Clone, Debug)]
pub struct ReferenceLine {
    pub label: String,
    pub y: f64,
}

/// A shaded band over x ∈ [from, to].
#[derive(Clone, Copy, Debug)]
pub struct Span {
    pub from: f64,
    pub to: f64,
}

/// One plot area.
#[derive(Clone, Debug)]
pub struct Panel {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub references: Vec<ReferenceLine>,
    pub spans: Vec<Span>,
    /// What the shaded spans are, for the legend (empty: no entry).
    pub span_label: String,
}

impl Panel {
    /// An empty panel.
    pub fn new(title: &str, x: Axis, y: Axis) -> Panel {
        Panel {
            title: title.to_string(),
            x,
            y,
            series: Vec::new(),
            references: Vec::new(),
            spans: Vec::new(),
            span_label: String::new(),
        }
    }
}

/// Panels in a grid of `columns` columns, each `panel_size` pixels, under a title.
#[derive(Clone, Debug)]
pub struct Chart {
    pub title: String,
    pub panels: Vec<Panel>,
    pub columns: usize,
    pub panel_size: (u32, u32),
}

/// The colour of reference lines.
const REFERENCE_COLOR: RGBColor = RGBColor(0x40, 0x40, 0x40);
/// The colour of shaded spans.
const SPAN_COLOR: RGBColor = RGBColor(0xEE, 0xEE, 0xB0);
/// The height of the chart's title strip.
const TITLE_HEIGHT: u32 = 36;

impl Chart {
    /// A chart of one column.
    pub fn new(title: &str, panels: Vec<Panel>) -> Chart {
        Chart {
            title: title.to_string(),
            panels,
            columns: 1,
            panel_size: (1000, 360),
        }
    }

    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns.max(1))
    }
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        let columns = self.columns.clamp(1, self.panels.len().max(1)) as u32;
        (
            self.panel_size.0 * columns,
            self.panel_size.1 * self.rows() as u32 + TITLE_HEIGHT,
        )
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (title, body) = area.split_vertically(TITLE_HEIGHT);
        title
            .titled(&self.title, (SANS, 22))
            .map_err(|e| FigureError::draw("title", e))?;
        let columns = self.columns.clamp(1, self.panels.len().max(1));
        let cells = body.split_evenly((self.rows(), columns));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            draw_panel(panel, cell)?;
        }
        Ok(())
    }

    fn series_classes(&self) -> Vec<(RGBColor, String)> {
        let mut classes: Vec<(RGBColor, String)> = Vec::new();
        for s in self.panels.iter().flat_map(|p| &p.series) {
            if !classes.iter().any(|(c, _)| *c == s.color) {
                classes.push((s.color, s.class.clone()));
            }
        }
        if self.panels.iter().any(|p| !p.references.is_empty()) {
            classes.push((REFERENCE_COLOR, "reference".into()));
        }
        if self.panels.iter().any(|p| !p.spans.is_empty()) {
            classes.push((SPAN_COLOR, "span".into()));
        }
        classes
    }
}

/// The x and y ranges a panel shows.
fn panel_ranges(panel: &Panel) -> (Range<f64>, Range<f64>) {
    let shown =
        |axis: &Axis, value: f64| value.is_finite() && (axis.scale == Scale::Linear || value > 0.0);
    let xs = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(panel.spans.iter().flat_map(|s| [s.from, s.to]));
    let x = fit_range(&panel.x, xs.filter(|&v| shown(&panel.x, v)));
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0 >= x.start && p.0 <= x.end)
        .map(|p| p.1)
        .chain(panel.references.iter().map(|r| r.y));
    let y = fit_range(&panel.y, ys.filter(|&v| shown(&panel.y, v)));
    (x, y)
}

/// The axis's fixed range, or the data's (padded by 5 % on a linear axis,
/// widened to whole decades on a log axis).
fn fit_range(axis: &Axis, values: impl Iterator<Item = f64>) -> Range<f64> {
    if let Some((from, to)) = axis.range {
        return from..to;
    }
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    match axis.scale {
        Scale::Linear => {
            if !lo.is_finite() {
                return 0.0..1.0;
            }
            let pad = if hi > lo {
                0.05 * (hi - lo)
            } else {
                lo.abs().max(1.0) * 0.05
            };
            (lo - pad)..(hi + pad)
        }
        Scale::Log => {
            if !lo.is_finite() {
                return 1.0..10.0;
            }
            let (a, b) = (lo.log10().floor(), hi.log10().ceil());
            let b = if b <= a { a + 1.0 } else { b };
            10f64.powf(a)..10f64.powf(b)
        }
    }
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), FigureError> {
    let (x, y) = panel_ranges(panel);
    match (panel.x.scale, panel.y.scale) {
        (Scale::Linear, Scale::Linear) => draw_in(panel, area, x.clone(), y.clone(), x, y),
        (Scale::Linear, Scale::Log) => draw_in(panel, area, x.clone(), y.clone().log_scale(), x, y),
        (Scale::Log, Scale::Linear) => draw_in(panel, area, x.clone().log_scale(), y.clone(), x, y),
        (Scale::Log, Scale::Log) => draw_in(
            panel,
            area,
            x.clone().log_scale(),
            y.clone().log_scale(),
            x,
            y,
        ),
    }
}

/// A tick label: decades on a log axis as `1e-6` (other ticks unlabelled),
/// plain numbers on a linear one.
fn tick_label(scale: Scale, v: f64) -> String {
    match scale {
        Scale::Log => {
            let exponent = v.log10().round();
            if (v / 10f64.powf(exponent) - 1.0).abs() < 1e-9 {
                match exponent as i32 {
                    0 => "1".into(),
                    1 => "10".into(),
                    -1 => "0.1".into(),
                    e => format!("1e{e}"),
                }
            } else {
                String::new()
            }
        }
        Scale::Linear => {
            let s = format!("{v:.6}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" { "0".into() } else { s.into() }
        }
    }
}

/// Number of labelled ticks a log axis asks for: one per decade (at most 12).
fn tick_count(scale: Scale, range: &Range<f64>, linear: usize) -> usize {
    match scale {
        Scale::Log => ((range.end / range.start).log10().round() as usize).clamp(1, 12),
        Scale::Linear => linear,
    }
}

fn draw_in<DB, X, Y>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    x_coord: X,
    y_coord: Y,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<(), FigureError>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let err = |what: &str| {
        let what = format!("{} ({what})", panel.title);
        move |e: DrawingAreaErrorKind<DB::ErrorType>| FigureError::draw(&what, e)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (SANS, 17))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(x_coord, y_coord)
        .map_err(err("axes"))?;
    let (x_scale, y_scale) = (panel.x.scale, panel.y.scale);
    chart
        .configure_mesh()
        .x_desc(&panel.x.label)
        .y_desc(&panel.y.label)
        .label_style((SANS, 13))
        .axis_desc_style((SANS, 14))
        .x_labels(tick_count(x_scale, &x, 10))
        .y_labels(tick_count(y_scale, &y, 8))
        .x_label_formatter(&|v| tick_label(x_scale, *v))
        .y_label_formatter(&|v| tick_label(y_scale, *v))
        .light_line_style(RGBColor(0xF0, 0xF0, 0xF0))
        .bold_line_style(RGBColor(0xD8, 0xD8, 0xD8))
        .draw()
        .map_err(err("mesh"))?;

    let mut legend = false;
    for (i, span) in panel.spans.iter().enumerate() {
        let (from, to) = (span.from.max(x.start), span.to.min(x.end));
        if from >= to {
            continue;
        }
        let band = chart
            .draw_series(std::iter::once(Rectangle::new(
                [(from, y.start), (to, y.end)],
                SPAN_COLOR.mix(0.45).filled(),
            )))
            .map_err(err("spans"))?;
        if i == 0 && !panel.span_label.is_empty() {
            legend = true;
            band.label(&panel.span_label).legend(|(px, py)| {
                Rectangle::new([(px, py - 5), (px + 18, py + 5)], SPAN_COLOR.filled())
            });
        }
    }

    let width = area.dim_in_pixel().0 as usize;
    let visible = |(px, py): &(f64, f64)| {
        px.is_finite()
            && py.is_finite()
            && (x_scale == Scale::Linear || *px > 0.0)
            && (y_scale == Scale::Linear || *py > 0.0)
    };
    for s in &panel.series {
        let style = ShapeStyle::from(s.color).stroke_width(2);
        let mut first = true;
        for segment in segments(&s.points, visible) {
            let inside: Vec<(f64, f64)> = segment
                .iter()
                .copied()
                .filter(|p| p.0 >= x.start && p.0 <= x.end)
                .collect();
            let drawn = envelope(&inside, 2 * width);
            let annotation = if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(drawn, 8, 5, style))
                    .map_err(err(&s.label))?
            } else {
                chart
                    .draw_series(LineSeries::new(drawn, style))
                    .map_err(err(&s.label))?
            };
            if first && !s.label.is_empty() {
                legend = true;
                let color = s.color;
                annotation.label(&s.label).legend(move |(px, py)| {
                    PathElement::new([(px, py), (px + 18, py)], color.stroke_width(2))
                });
            }
            first = false;
        }
    }

    for r in &panel.references {
        if !(r.y.is_finite() && (y_scale == Scale::Linear || r.y > 0.0)) {
            continue;
        }
        let style = ShapeStyle::from(REFERENCE_COLOR).stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new(
                [(x.start, r.y), (x.end, r.y)],
                6,
                4,
                style,
            ))
            .map_err(err("reference line"))?
            .label(&r.label)
            .legend(move |(px, py)| PathElement::new([(px, py), (px + 18, py)], style));
        legend = true;
    }

    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((SANS, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(0xA0, 0xA0, 0xA0))
            .draw()
            .map_err(err("legend"))?;
    }
    Ok(())
}

/// The runs of consecutive points that can be drawn.
fn segments(
    points: &[(f64, f64)],
    visible: impl Fn(&(f64, f64)) -> bool,
) -> impl Iterator<Item = &[(f64, f64)]> {
    points
        .split(move |p| !visible(p))
        .filter(|segment| !segment.is_empty())
}

/// At most about `buckets` × 4 points that draw like `points`: per bucket
/// of consecutive points, the first, the lowest, the highest and the last,
/// in their order (so every spike survives).
pub fn envelope(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let buckets = buckets.max(1);
    if points.len() <= 4 * buckets {
        return points.to_vec();
    }
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(4 * buckets + 1);
    for chunk in points.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let mut picks = [0, lo, hi, chunk.len() - 1];
        picks.sort_unstable();
        let mut last = usize::MAX;
        for i in picks {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_the_extremes_and_the_order() {
        let points: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, if i == 4321 { 100.0 } else { (i % 7) as f64 }))
            .collect();
        let e = envelope(&points, 100);
        assert!(e.len() <= 400);
        assert!(e.contains(&(4321.0, 100.0)));
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(e.first(), points.first());
        assert_eq!(e.last(), points.last());
    }

    #[test]
    fn log_ticks_label_decades_only() {
        assert_eq!(tick_label(Scale::Log, 1e-6), "1e-6");
        assert_eq!(tick_label(Scale::Log, 1.0), "1");
        assert_eq!(tick_label(Scale::Log, 3e-6), "");
        assert_eq!(tick_label(Scale::Linear, 0.25), "0.25");
        assert_eq!(tick_label(Scale::Linear, -0.0), "0");
    }

    #[test]
    fn log_ranges_are_whole_decades_and_skip_non_positive_values() {
        let axis = Axis::log("J");
        let r = fit_range(&axis, [3e-7, 2e-3].into_iter());
        assert_eq!((r.start, r.end), (1e-7, 1e-2));
        let panel = Panel {
            series: vec![Series::new(
                "a",
                "a",
                super::super::PALETTE[0],
                vec![(1.0, 0.0), (2.0, 5e-3), (3.0, f64::INFINITY)],
            )],
            ..Panel::new("p", Axis::linear("x"), Axis::log("y"))
        };
        let (_, y) = panel_ranges(&panel);
        assert_eq!((y.start, y.end), (1e-3, 1e-2));
    }
}
