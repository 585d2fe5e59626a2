//! Figures a person can look at: every figure is drawn once through
//! `plotters` and written as SVG and PNG side by side, atomically.
//!
//! A [`Figure`] draws itself on any `plotters` drawing area; [`save`]
//! renders it to an SVG string and an RGB buffer and writes `STEM.svg` and
//! `STEM.png` together (so a reader never sees one without the other). The
//! PNG's text uses fonts compiled into the binary (`fonts`): no system
//! font, Graphviz or network is needed. In the SVG every element drawn in a
//! series' colour carries `class="series series-NAME"`, so tools and tests
//! can find the curves ([`Figure::series_classes`]).
//!
//! [`chart`] holds line charts (log axes with decade ticks, legends,
//! labelled reference lines, shaded spans); [`tree`] the figures of an
//! expression tree and its simplified form (with their Graphviz DOT text);
//! [`pareto`] a run's hall of fame; [`title`] fits titles to their canvas.

pub mod chart;
pub mod csv;
pub mod explain;
mod fonts;
pub mod pareto;
pub mod pid;
pub mod sensitivity;
pub mod title;
pub mod track;
pub mod tree;

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::runs::atomic_file::write_atomic_all;

pub use fonts::{MONO, SANS};

/// Something drawn on a canvas of a fixed size.
pub trait Figure {
    /// Width and height in pixels (the SVG's user units).
    fn size(&self) -> (u32, u32);
    /// Draws the figure on `area` (the whole canvas, already filled white).
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), FigureError>;
    /// The series' colours and class names (`NAME` in `series-NAME`).
    fn series_classes(&self) -> Vec<(RGBColor, String)> {
        Vec::new()
    }
}

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The drawing library refused (a range, a font, a backend error).
    #[error("drawing {what}: {message}")]
    Draw { what: String, message: String },
    /// Writing the files failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl FigureError {
    /// A drawing error from `plotters`, naming what was being drawn.
    pub fn draw(what: &str, e: impl std::fmt::Display) -> FigureError {
        FigureError::Draw {
            what: what.to_string(),
            message: e.to_string(),
        }
    }
}

/// The SVG text of a figure, with the series classes added.
pub fn render_svg<F: Figure + ?Sized>(figure: &F) -> Result<String, FigureError> {
    fonts::register();
    let mut svg = String::new();
    {
        let backend = SVGBackend::with_string(&mut svg, figure.size());
        let area = backend.into_drawing_area();
        area.fill(&WHITE)
            .map_err(|e| FigureError::draw("background", e))?;
        figure.draw(&area)?;
        area.present().map_err(|e| FigureError::draw("SVG", e))?;
    }
    Ok(tag_series(&svg, &figure.series_classes()))
}

/// The PNG bytes of a figure.
pub fn render_png<F: Figure + ?Sized>(figure: &F) -> Result<Vec<u8>, FigureError> {
    fonts::register();
    let (width, height) = figure.size();
    let mut rgb = vec![255u8; width as usize * height as usize * 3];
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (width, height));
        let area = backend.into_drawing_area();
        area.fill(&WHITE)
            .map_err(|e| FigureError::draw("background", e))?;
        figure.draw(&area)?;
        area.present().map_err(|e| FigureError::draw("PNG", e))?;
    }
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Best);
    let encode = |e: png::EncodingError| FigureError::draw("PNG", e);
    let mut writer = encoder.write_header().map_err(encode)?;
    writer.write_image_data(&rgb).map_err(encode)?;
    writer.finish().map_err(encode)?;
    Ok(bytes)
}

/// The two files of one figure, `DIR/STEM.svg` and `DIR/STEM.png`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FigureFiles {
    pub svg: PathBuf,
    pub png: PathBuf,
}

/// Renders `figure` and writes `DIR/STEM.svg` and `DIR/STEM.png` together.
pub fn save<F: Figure + ?Sized>(
    figure: &F,
    dir: &Path,
    stem: &str,
) -> Result<FigureFiles, FigureError> {
    let svg = render_svg(figure)?;
    let png = render_png(figure)?;
    let files = FigureFiles {
        svg: dir.join(format!("{stem}.svg")),
        png: dir.join(format!("{stem}.png")),
    };
    write_atomic_all(&[(&files.svg, svg.as_bytes()), (&files.png, &png)]).map_err(|source| {
        FigureError::Write {
            path: files.svg.clone(),
            source,
        }
    })?;
    Ok(files)
}

/// Adds `class="series series-NAME"` to every element of the SVG whose
/// stroke or fill is a series' colour (plotters writes colours as
/// `stroke="#RRGGBB"` / `fill="#RRGGBB"`, one element per tag).
fn tag_series(svg: &str, classes: &[(RGBColor, String)]) -> String {
    if classes.is_empty() {
        return svg.to_string();
    }
    // The attributes that mark each series, written once.
    let needles: Vec<(String, String, &str)> = classes
        .iter()
        .map(|(c, name)| {
            let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            (
                format!("stroke=\"{hex}\""),
                format!("fill=\"{hex}\""),
                name.as_str(),
            )
        })
        .collect();
    let mut out = String::with_capacity(svg.len() + 64 * classes.len());
    for (i, element) in svg.split('<').enumerate() {
        if i > 0 {
            out.push('<');
        }
        let name = needles.iter().find_map(|(stroke, fill, name)| {
            (element.contains(stroke.as_str()) || element.contains(fill.as_str())).then_some(*name)
        });
        match (name, element.find(' ')) {
            (Some(name), Some(space)) if !element.starts_with('/') => {
                out.push_str(&element[..space]);
                out.push_str(&format!(" class=\"series series-{name}\""));
                out.push_str(&element[space..]);
            }
            _ => out.push_str(element),
        }
    }
    out
}

/// Colours that tell series apart (Tableau 10), in order of use.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0x1F, 0x77, 0xB4),
    RGBColor(0xD6, 0x27, 0x28),
    RGBColor(0x2C, 0xA0, 0x2C),
    RGBColor(0xFF, 0x7F, 0x0E),
    RGBColor(0x94, 0x67, 0xBD),
    RGBColor(0x8C, 0x56, 0x4B),
    RGBColor(0xE3, 0x77, 0xC2),
    RGBColor(0x17, 0xBE, 0xCF),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_elements_get_their_class_and_others_do_not() {
        let svg = r##"<svg><polyline fill="none" stroke="#1F77B4" points="0,0 1,1"/><line stroke="#000000"/><rect fill="#1F77B4"/></svg>"##;
        let tagged = tag_series(svg, &[(PALETTE[0], "gp".into())]);
        assert_eq!(
            tagged,
            r##"<svg><polyline class="series series-gp" fill="none" stroke="#1F77B4" points="0,0 1,1"/><line stroke="#000000"/><rect class="series series-gp" fill="#1F77B4"/></svg>"##
        );
    }
}
