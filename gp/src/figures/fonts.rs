//! The fonts of the PNG figures, compiled into the binary.
//!
//! `plotters` rasterizes text with `ab_glyph` from fonts registered by
//! name; these come from the `epaint_default_fonts` crate (Ubuntu Light for
//! prose, Hack for expressions), so a fresh machine needs no font files.
//! The SVGs name the same families; a viewer substitutes its own.

use std::sync::Once;

use plotters::style::FontStyle;

/// The family name of axis labels, titles and legends.
pub const SANS: &str = "sans-serif";
/// The family name of expressions and node labels.
pub const MONO: &str = "monospace";

/// Registers the bundled fonts under [`SANS`] and [`MONO`] (once per process).
pub fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for (name, bytes) in [
            (SANS, epaint_default_fonts::UBUNTU_LIGHT),
            (MONO, epaint_default_fonts::HACK_REGULAR),
        ] {
            for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic] {
                // The bytes are valid TrueType (the crate's own fonts): an
                // error here would be a broken build, which every figure test shows.
                let _ = plotters::style::register_font(name, style, bytes);
            }
        }
    });
}
