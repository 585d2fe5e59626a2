//! Line charts: one or more panels of series over shared conventions.
//!
//! Each [`Panel`] has labelled axes (with units in the label), linear or
//! log scales (log axes tick and label every decade as `1e-6`), a legend,
//! dashed labelled reference lines (such as the paper's J_minPID) and
//! shaded x spans (fitness windows, PID intervals). A series is a line or
//! a set of markers; an x axis may be categorical (one named tick per
//! integer position, for strip plots). Non-finite points, and
//! non-positive ones on a log axis, break a line instead of ending the
//! chart. Long series are drawn through a min/max envelope per pixel
//! column, which keeps every spike; the CSV beside the figure holds every point.
//!
//! A *context* series (a reference drawn per column, such as a PID's J)
//! widens a log axis by at most [`CONTEXT_DECADES`] beyond the other data:
//! one further away would squeeze them into a sliver, so it is marked by a
//! triangle at the plot's edge instead, and its legend entry says so.
//!
//! Titles that do not fit the canvas wrap onto a second line and are then
//! shortened ([`super::title`]), never cut off at the edges.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::title::fit_lines;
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
    /// Names of the integer positions 1, 2, … (empty: a numeric axis).
    pub categories: Vec<String>,
}

impl Axis {
    /// A linear axis fitted to the data.
    pub fn linear(label: &str) -> Axis {
        Axis {
            label: label.to_string(),
            scale: Scale::Linear,
            range: None,
            categories: Vec::new(),
        }
    }

    /// A linear x axis with one tick per category, at 1, 2, … (points
    /// between the integers, such as jittered runs, stay in their column).
    pub fn categories(label: &str, names: &[String]) -> Axis {
        Axis {
            categories: names.to_vec(),
            ..Axis::linear(label).over(0.5, names.len() as f64 + 0.5)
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

/// The mark of a series drawn point by point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A filled dot (runs).
    Dot,
    /// A filled diamond (a value from elsewhere, such as the paper's).
    Diamond,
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
    /// Drawn as a mark per point instead of a line.
    pub marker: Option<Marker>,
    /// Context (see the module's doc): it does not stretch a log y axis
    /// beyond [`CONTEXT_DECADES`] of the other data.
    pub context: bool,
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
            marker: None,
            context: false,
        }
    }

    /// The same series drawn as dots of `MARKER_RADIUS`, not joined.
    pub fn markers(mut self) -> Series {
        self.marker = Some(Marker::Dot);
        self
    }

    /// The same series drawn as diamonds, not joined.
    pub fn diamonds(mut self) -> Series {
        self.marker = Some(Marker::Diamond);
        self
    }

    /// The same series as context: marked at the edge when far off the other data.
    pub fn context(mut self) -> Series {
        self.context = true;
        self
    }

    /// The same series drawn dashed.
    pub fn dashed(mut self) -> Series {
        self.dashed = true;
        self
    }
}

/// A horizontal line at `y` across the plot, labelled in the legend.
#[derive(Clone, Debug)]
pub struct ReferenceLine {
    pub label: String,
    pub y: f64,
    /// Dotted instead of dashed, to tell two reference lines apart.
    pub dotted: bool,
}

impl ReferenceLine {
    /// A dashed reference line.
    pub fn new(label: impl Into<String>, y: f64) -> ReferenceLine {
        ReferenceLine {
            label: label.into(),
            y,
            dotted: false,
        }
    }

    /// The same line dotted.
    pub fn dotted(mut self) -> ReferenceLine {
        self.dotted = true;
        self
    }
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
/// The height of the chart's title strip of one line.
const TITLE_HEIGHT: u32 = 36;
/// The title's font size, and the height each further line of it adds.
const TITLE_PX: u32 = 22;
const TITLE_LINE: u32 = 27;
/// Lines a chart's title may take; a longer one is shortened at the end.
const TITLE_LINES: usize = 2;
/// Pixels kept free at each end of a title line.
const TITLE_MARGIN: f64 = 12.0;
/// The panels' title size.
const PANEL_TITLE_PX: u32 = 17;
/// The radius of a marker dot in pixels.
pub const MARKER_RADIUS: u32 = 3;
/// How many decades a context series may widen a log y axis beyond the other data.
pub const CONTEXT_DECADES: f64 = 8.0;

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

    fn width(&self) -> u32 {
        let columns = self.columns.clamp(1, self.panels.len().max(1)) as u32;
        self.panel_size.0 * columns
    }

    /// The title as drawn: one line if it fits the canvas, else wrapped and shortened.
    fn title_lines(&self) -> Vec<String> {
        let room = f64::from(self.width()) - 2.0 * TITLE_MARGIN;
        fit_lines(&self.title, SANS, f64::from(TITLE_PX), room, TITLE_LINES)
    }

    fn title_height(&self, lines: usize) -> u32 {
        TITLE_HEIGHT + TITLE_LINE * (lines.max(1) as u32 - 1)
    }
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        (
            self.width(),
            self.panel_size.1 * self.rows() as u32 + self.title_height(self.title_lines().len()),
        )
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let lines = self.title_lines();
        let (title, body) = area.split_vertically(self.title_height(lines.len()));
        if let [line] = &lines[..] {
            title
                .titled(line, (SANS, TITLE_PX))
                .map_err(|e| FigureError::draw("title", e))?;
        } else {
            // As `titled` places one line, the others below it.
            let centre = (self.width() / 2) as i32;
            let style = TextStyle::from((SANS, TITLE_PX).into_font())
                .pos(Pos::new(HPos::Center, VPos::Top));
            for (i, line) in lines.iter().enumerate() {
                let y = 5 + (TITLE_LINE * i as u32) as i32;
                title
                    .draw(&Text::new(line.as_str(), (centre, y), style.clone()))
                    .map_err(|e| FigureError::draw("title", e))?;
            }
        }
        let columns = self.columns.clamp(1, self.panels.len().max(1));
        let cells = body.split_evenly((self.rows(), columns));
        // One legend width for all panels, so that their plots line up.
        let legend_width = self.panels.iter().map(legend_width).max().unwrap_or(0);
        for (panel, cell) in self.panels.iter().zip(&cells) {
            draw_panel(panel, cell, legend_width)?;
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
    let ys_of = |context: bool| {
        panel
            .series
            .iter()
            .filter(move |s| s.context == context)
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0 >= x.start && p.0 <= x.end)
            .map(|p| p.1)
            .filter(|&v| shown(&panel.y, v))
    };
    let primary: Vec<f64> = ys_of(false)
        .chain(panel.references.iter().map(|r| r.y))
        .filter(|&v| shown(&panel.y, v))
        .collect();
    let (lo, hi) = primary
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    // Context within CONTEXT_DECADES of the other data widens the axis; the rest is marked at its edge.
    let near = |v: f64| {
        panel.y.scale == Scale::Linear
            || !lo.is_finite()
            || (v.log10() >= lo.log10() - CONTEXT_DECADES
                && v.log10() <= hi.log10() + CONTEXT_DECADES)
    };
    let context: Vec<f64> = ys_of(true).filter(|&v| near(v)).collect();
    let y = fit_range(&panel.y, primary.into_iter().chain(context));
    (x, y)
}

/// Which edge of the plot a context point off the y range is marked at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Edge {
    Bottom,
    Top,
}

/// Where a context series' points fall off `y`: the x of each mark and its
/// edge (a line's segments are marked once, at their middle).
fn off_scale(s: &Series, x: &Range<f64>, y: &Range<f64>) -> Vec<(f64, Edge)> {
    if !s.context {
        return Vec::new();
    }
    let edge = |v: f64| {
        if !v.is_finite() {
            None
        } else if v < y.start {
            Some(Edge::Bottom)
        } else if v > y.end {
            Some(Edge::Top)
        } else {
            None
        }
    };
    let marks: Vec<(f64, Edge)> = if s.marker.is_some() {
        s.points
            .iter()
            .filter_map(|p| edge(p.1).map(|e| (p.0, e)))
            .collect()
    } else {
        segments(&s.points, |p| p.0.is_finite() && p.1.is_finite())
            .filter_map(|seg| {
                let mid = seg.iter().map(|p| p.0).sum::<f64>() / seg.len() as f64;
                seg.iter().find_map(|p| edge(p.1)).map(|e| (mid, e))
            })
            .collect()
    };
    marks
        .into_iter()
        .filter(|(px, _)| *px >= x.start && *px <= x.end)
        .collect()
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

/// The pixels kept right of a panel's plot for its legend.
fn legend_width(panel: &Panel) -> u32 {
    legend_entries(panel)
        .iter()
        .map(|(label, _)| 36 + (6.6 * label.chars().count() as f64) as u32)
        .max()
        .map_or(0, |w| w + 8)
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    legend_width: u32,
) -> Result<(), FigureError> {
    let (x, y) = panel_ranges(panel);
    let log = |r: &Range<f64>| {
        let (bold, light) = log_ticks(r);
        r.clone()
            .log_scale()
            .with_key_points(bold)
            .with_light_points(light)
    };
    match (panel.x.scale, panel.y.scale) {
        (Scale::Linear, Scale::Linear) => {
            draw_in(panel, area, legend_width, x.clone(), y.clone(), x, y)
        }
        (Scale::Linear, Scale::Log) => draw_in(panel, area, legend_width, x.clone(), log(&y), x, y),
        (Scale::Log, Scale::Linear) => draw_in(panel, area, legend_width, log(&x), y.clone(), x, y),
        (Scale::Log, Scale::Log) => draw_in(panel, area, legend_width, log(&x), log(&y), x, y),
    }
}

/// The labelled and the light ticks of a log axis over `range`: over a few
/// decades 1, 2 and 5 times each power of ten (light: 1 to 9 times), over
/// more every decade or every few (light: every decade), at most about 12 labels.
fn log_ticks(range: &Range<f64>) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = (range.start.log10(), range.end.log10());
    let (first, last) = (lo.floor() as i32, hi.ceil() as i32);
    let inside = |v: &f64| *v >= range.start * (1.0 - 1e-12) && *v <= range.end * (1.0 + 1e-12);
    let decade = |e: i32| 10f64.powi(e);
    if hi - lo <= 2.5 {
        let bold = (first..=last)
            .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * decade(e)))
            .filter(inside)
            .collect();
        let light = (first..=last)
            .flat_map(|e| (1..10).map(move |m| f64::from(m) * decade(e)))
            .filter(inside)
            .collect();
        return (bold, light);
    }
    let step = ((hi - lo) / 12.0).ceil().max(1.0) as i32;
    let bold = (first..=last)
        .filter(|e| e.rem_euclid(step) == 0)
        .map(decade)
        .filter(inside)
        .collect();
    let light = (first..=last).map(decade).filter(inside).collect();
    (bold, light)
}

/// `v` itself, or 0 when it is rounding noise next to a linear axis's span
/// (the tick at 0 of a range like −0.01 … 0.02 comes out as 1.7e-18); a
/// log axis has no 0, and its small ticks are no noise.
fn snap_zero(scale: Scale, v: f64, range: &Range<f64>) -> f64 {
    if scale == Scale::Linear && v.abs() < 1e-9 * (range.end - range.start).abs() {
        0.0
    } else {
        v
    }
}

/// The category named at tick `v` (categories sit at 1, 2, …), if any.
fn category_of(categories: &[String], v: f64) -> Option<&str> {
    let i = v.round();
    if (v - i).abs() > 1e-9 || i < 1.0 {
        return None;
    }
    categories.get(i as usize - 1).map(String::as_str)
}

/// A tick label: on a log axis `m·10^e` as `0.5`, `2`, `20` near 1 and
/// `2e-6` elsewhere; on a linear one the number, without trailing zeros.
fn tick_label(scale: Scale, v: f64) -> String {
    match scale {
        Scale::Log => {
            let exponent = v.log10().floor() as i32;
            let mantissa = (v / 10f64.powi(exponent)).round();
            match exponent {
                -1..=1 => format!("{}", mantissa * 10f64.powi(exponent)),
                e => format!("{mantissa}e{e}"),
            }
        }
        Scale::Linear if v == 0.0 || v.abs() < 1e-300 => "0".into(),
        Scale::Linear if v.abs() < 1e-3 || v.abs() >= 1e5 => {
            // Small or large ticks as `2.5e-8`: three significant digits, trailing zeros dropped.
            let text = format!("{v:.2e}");
            let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        Scale::Linear => {
            let s = format!("{v:.6}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" { "0".into() } else { s.into() }
        }
    }
}

fn draw_in<DB, X, Y>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    legend_width: u32,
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
    let legend = legend_entries(panel);
    // One line: shortened when the panel is too narrow for it.
    let room = f64::from(area.dim_in_pixel().0) - 2.0 * TITLE_MARGIN;
    let caption = fit_lines(&panel.title, SANS, f64::from(PANEL_TITLE_PX), room, 1).remove(0);
    let mut chart = ChartBuilder::on(area)
        .caption(&caption, (SANS, PANEL_TITLE_PX))
        .margin(12)
        .margin_right(24 + legend_width)
        .margin_top(6)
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
        // Over n + 1 units a categorical axis gets a tick at every integer.
        .x_labels(match panel.x.categories.len() {
            0 => 10,
            n => n,
        })
        .y_labels(8)
        .x_label_formatter(&|v| {
            if panel.x.categories.is_empty() {
                tick_label(x_scale, snap_zero(x_scale, *v, &x))
            } else {
                category_of(&panel.x.categories, *v)
                    .unwrap_or("")
                    .to_string()
            }
        })
        .y_label_formatter(&|v| tick_label(y_scale, snap_zero(y_scale, *v, &y)))
        .light_line_style(RGBColor(0xF0, 0xF0, 0xF0))
        .bold_line_style(RGBColor(0xD8, 0xD8, 0xD8))
        .draw()
        .map_err(err("mesh"))?;

    for span in &panel.spans {
        let (from, to) = (span.from.max(x.start), span.to.min(x.end));
        if from >= to {
            continue;
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(from, y.start), (to, y.end)],
                SPAN_COLOR.mix(0.45).filled(),
            )))
            .map_err(err("spans"))?;
    }

    let width = area.dim_in_pixel().0 as usize;
    let visible = |(px, py): &(f64, f64)| {
        px.is_finite()
            && py.is_finite()
            && (x_scale == Scale::Linear || *px > 0.0)
            && (y_scale == Scale::Linear || *py > 0.0)
    };
    // A context point off the y range is marked at the edge, not drawn.
    let on_scale = |s: &Series, v: f64| !s.context || (v >= y.start && v <= y.end);
    for s in &panel.series {
        // One pixel: plotters joins thick bitmap lines with miters, which
        // turn every sharp reversal of a bang-bang control into a long spike.
        let style = ShapeStyle::from(s.color).stroke_width(1);
        if let Some(marker) = s.marker {
            let points: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| visible(p) && p.0 >= x.start && p.0 <= x.end && on_scale(s, p.1))
                .collect();
            match marker {
                Marker::Dot => chart.draw_series(
                    points
                        .iter()
                        .map(|&p| Circle::new(p, MARKER_RADIUS, style.filled())),
                ),
                Marker::Diamond => {
                    chart.draw_series(points.iter().map(|&p| {
                        EmptyElement::at(p) + Polygon::new(diamond((0, 0)), style.filled())
                    }))
                }
            }
            .map_err(err(&s.label))?;
        } else {
            for segment in segments(&s.points, |p| visible(p) && on_scale(s, p.1)) {
                let inside: Vec<(f64, f64)> = segment
                    .iter()
                    .copied()
                    .filter(|p| p.0 >= x.start && p.0 <= x.end)
                    .collect();
                let drawn = envelope(&inside, width);
                if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(drawn, 8, 5, style))
                        .map_err(err(&s.label))?;
                } else {
                    chart
                        .draw_series(LineSeries::new(drawn, style))
                        .map_err(err(&s.label))?;
                }
            }
        }
        let edges = off_scale(s, &x, &y);
        let triangles = edges.iter().map(|&(px, edge)| {
            // A triangle pointing off the plot, its tip on the edge.
            let (at, dy) = match edge {
                Edge::Bottom => ((px, y.start), -9),
                Edge::Top => ((px, y.end), 9),
            };
            EmptyElement::at(at) + Polygon::new(vec![(0, 0), (-6, dy), (6, dy)], style.filled())
        });
        chart.draw_series(triangles).map_err(err(&s.label))?;
    }

    for r in &panel.references {
        if !(r.y.is_finite() && (y_scale == Scale::Linear || r.y > 0.0)) {
            continue;
        }
        let style = ShapeStyle::from(REFERENCE_COLOR).stroke_width(1);
        let (dash, gap) = if r.dotted { (2, 3) } else { (6, 4) };
        chart
            .draw_series(DashedLineSeries::new(
                [(x.start, r.y), (x.end, r.y)],
                dash,
                gap,
                style,
            ))
            .map_err(err("reference line"))?;
    }

    // The legend sits right of the plot, in the margin kept for it, so it never hides a curve.
    let (cell_width, _) = area.dim_in_pixel();
    let left = cell_width as i32 - legend_width as i32;
    let draw = |e: DrawingAreaErrorKind<DB::ErrorType>| FigureError::draw("legend", e);
    for (i, (label, mark)) in legend.iter().enumerate() {
        let y = 40 + 20 * i as i32;
        match *mark {
            Mark::Line(color, pattern) => {
                let style = ShapeStyle::from(color).stroke_width(2);
                let pieces: &[(i32, i32)] = match pattern {
                    Pattern::Solid => &[(0, 20)],
                    Pattern::Dashed => &[(0, 7), (12, 19)],
                    Pattern::Dotted => &[(0, 2), (6, 8), (12, 14), (18, 20)],
                };
                for &(from, to) in pieces {
                    area.draw(&PathElement::new([(left + from, y), (left + to, y)], style))
                        .map_err(draw)?;
                }
            }
            Mark::Point(color, Marker::Dot) => {
                area.draw(&Circle::new((left + 10, y), MARKER_RADIUS, color.filled()))
                    .map_err(draw)?;
            }
            Mark::Point(color, Marker::Diamond) => {
                area.draw(&Polygon::new(diamond((left + 10, y)), color.filled()))
                    .map_err(draw)?;
            }
            Mark::Band => {
                area.draw(&Rectangle::new(
                    [(left, y - 6), (left + 20, y + 6)],
                    SPAN_COLOR.filled(),
                ))
                .map_err(draw)?;
            }
        }
        area.draw(&Text::new(
            label.clone(),
            (left + 28, y - 7),
            (SANS, 13).into_font(),
        ))
        .map_err(draw)?;
    }
    Ok(())
}

/// The corners of a diamond around `(x, y)`, in pixels.
fn diamond((x, y): (i32, i32)) -> Vec<(i32, i32)> {
    let r = MARKER_RADIUS as i32 + 2;
    vec![(x, y - r), (x + r, y), (x, y + r), (x - r, y)]
}

/// How a legend entry is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mark {
    /// A line sample in a colour and a pattern.
    Line(RGBColor, Pattern),
    /// A point mark in a colour.
    Point(RGBColor, Marker),
    /// A shaded band.
    Band,
}

/// How a line is stroked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pattern {
    Solid,
    Dashed,
    Dotted,
}

/// The legend of a panel: its labelled series (a context series off the
/// scale says where it is marked), the shaded spans, the reference lines.
fn legend_entries(panel: &Panel) -> Vec<(String, Mark)> {
    let (x, y) = panel_ranges(panel);
    let mut entries: Vec<(String, Mark)> = panel
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| {
            let mark = match s.marker {
                Some(m) => Mark::Point(s.color, m),
                None if s.dashed => Mark::Line(s.color, Pattern::Dashed),
                None => Mark::Line(s.color, Pattern::Solid),
            };
            let edges = off_scale(s, &x, &y);
            let label = if edges.is_empty() {
                s.label.clone()
            } else {
                let edge = if edges.iter().all(|e| e.1 == Edge::Bottom) {
                    "off the scale: marks at the bottom"
                } else if edges.iter().all(|e| e.1 == Edge::Top) {
                    "off the scale: marks at the top"
                } else {
                    "off the scale: marks at the edges"
                };
                format!("{} ({edge})", s.label)
            };
            (label, mark)
        })
        .collect();
    if !panel.spans.is_empty() && !panel.span_label.is_empty() {
        entries.push((panel.span_label.clone(), Mark::Band));
    }
    for r in &panel.references {
        let pattern = if r.dotted {
            Pattern::Dotted
        } else {
            Pattern::Dashed
        };
        entries.push((r.label.clone(), Mark::Line(REFERENCE_COLOR, pattern)));
    }
    entries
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
fn envelope(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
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
    fn log_ticks_are_decades_over_many_decades_and_1_2_5_over_few() {
        let (bold, _) = log_ticks(&(1e-34..1e6));
        assert!(bold.len() <= 13 && bold.len() >= 8, "{bold:?}");
        assert!(bold.contains(&1.0));
        let (bold, light) = log_ticks(&(0.5..2.0));
        assert_eq!(bold, vec![0.5, 1.0, 2.0]);
        assert_eq!(light.len(), 7);
        let (bold, _) = log_ticks(&(0.1..10.0));
        assert_eq!(bold.len(), 7);
    }

    #[test]
    fn categories_name_the_integer_ticks_only() {
        let names = vec!["NA02".to_string(), "F02a".to_string()];
        let axis = Axis::categories("configuration", &names);
        assert_eq!(axis.range, Some((0.5, 2.5)));
        assert_eq!(category_of(&axis.categories, 2.0), Some("F02a"));
        assert_eq!(category_of(&axis.categories, 1.5), None);
        assert_eq!(category_of(&axis.categories, 3.0), None);
        assert_eq!(category_of(&axis.categories, 0.0), None);
    }

    #[test]
    fn tick_labels_read_as_numbers() {
        assert_eq!(tick_label(Scale::Log, 1e-6), "1e-6");
        assert_eq!(tick_label(Scale::Log, 1.0), "1");
        assert_eq!(tick_label(Scale::Log, 0.5), "0.5");
        assert_eq!(tick_label(Scale::Log, 20.0), "20");
        assert_eq!(tick_label(Scale::Log, 2e-6), "2e-6");
        assert_eq!(tick_label(Scale::Linear, 0.25), "0.25");
        assert_eq!(tick_label(Scale::Linear, -0.0), "0");
        assert_eq!(tick_label(Scale::Linear, 2.0000000000000003e-8), "2e-8");
        assert_eq!(tick_label(Scale::Linear, -1.5e-11), "-1.5e-11");
        assert_eq!(snap_zero(Scale::Linear, 1.73e-18, &(-0.01..0.02)), 0.0);
        assert_eq!(snap_zero(Scale::Linear, 2e-8, &(-3e-8..3e-8)), 2e-8);
        assert_eq!(snap_zero(Scale::Log, 1e-8, &(1e-9..1e6)), 1e-8);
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

    /// A panel of runs at 1e-3 and 1e-2 and a context series of two bars.
    fn panel_with_context(low: f64) -> Panel {
        let names = vec!["a".to_string(), "b".to_string()];
        let mut panel = Panel::new("p", Axis::categories("c", &names), Axis::log("J"));
        panel.series.push(
            Series::new(
                "runs",
                "runs",
                super::super::PALETTE[0],
                vec![(1.0, 1e-3), (2.0, 1e-2)],
            )
            .markers(),
        );
        let nan = (f64::NAN, f64::NAN);
        panel.series.push(
            Series::new(
                "pid",
                "pid",
                super::super::PALETTE[1],
                vec![(0.6, low), (1.4, low), nan, (1.6, 1e-5), (2.4, 1e-5), nan],
            )
            .context(),
        );
        panel
            .references
            .push(ReferenceLine::new("paper", 9.5e-6).dotted());
        panel
    }

    #[test]
    fn context_far_off_the_data_is_marked_at_the_edge_instead_of_stretching_the_axis() {
        let panel = panel_with_context(1e-32);
        let (x, y) = panel_ranges(&panel);
        let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-9;
        assert!(close(y.start, 1e-6) && close(y.end, 1e-2), "{y:?}");
        assert_eq!(
            off_scale(&panel.series[1], &x, &y),
            vec![(1.0, Edge::Bottom)]
        );
        // Ordinary series never count as off the scale.
        assert!(off_scale(&panel.series[0], &x, &y).is_empty());
        let legend = legend_entries(&panel);
        assert_eq!(
            legend[0],
            (
                "runs".to_string(),
                Mark::Point(super::super::PALETTE[0], Marker::Dot)
            )
        );
        assert_eq!(legend[1].0, "pid (off the scale: marks at the bottom)");
        assert_eq!(
            legend[2],
            (
                "paper".to_string(),
                Mark::Line(REFERENCE_COLOR, Pattern::Dotted)
            )
        );

        // Within CONTEXT_DECADES of the data the axis widens to show it.
        let panel = panel_with_context(1e-9);
        let (x, y) = panel_ranges(&panel);
        assert!(close(y.start, 1e-9), "{y:?}");
        assert!(off_scale(&panel.series[1], &x, &y).is_empty());
        assert_eq!(legend_entries(&panel)[1].0, "pid");
    }

    #[test]
    fn context_points_above_the_data_are_marked_at_the_top() {
        let mut panel = panel_with_context(1e-4);
        panel.series[1].points[0].1 = 1e12;
        panel.series[1].points[1].1 = 1e12;
        let (x, y) = panel_ranges(&panel);
        assert_eq!(off_scale(&panel.series[1], &x, &y), vec![(1.0, Edge::Top)]);
        panel.series[1].points[3].1 = 1e-30;
        panel.series[1].points[4].1 = 1e-30;
        let (x, y) = panel_ranges(&panel);
        assert_eq!(off_scale(&panel.series[1], &x, &y).len(), 2);
        assert_eq!(
            legend_entries(&panel)[1].0,
            "pid (off the scale: marks at the edges)"
        );
    }
}
