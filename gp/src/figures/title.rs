//! Text that fits its canvas: titles wrapped at spaces and shortened with
//! "…", so that no title runs off a figure's edges whatever it names (a
//! long `--run` path, say).
//!
//! Widths are measured in the bundled fonts the PNG draws with, with a
//! little slack for the font an SVG viewer substitutes. A word too long for
//! a line is shortened in its middle (a path keeps its start and its run
//! directory); text that needs more lines than allowed is shortened at the
//! end of its last line.

use plotters::style::IntoFont;

use super::fonts;

/// Room added to measured text for the font an SVG viewer substitutes.
pub const TEXT_SLACK: f64 = 1.08;

/// What stands for the characters left out.
const ELLIPSIS: char = '…';

/// The width of `text` in the bundled font `family` at `px` pixels, as
/// the PNG draws it, with [`TEXT_SLACK`] to spare.
pub fn text_width(text: &str, family: &str, px: f64) -> f64 {
    fonts::register();
    let measured = (family, px)
        .into_font()
        .box_size(text)
        .map(|(w, _)| f64::from(w));
    // The bundled fonts always measure; an estimate of wide glyphs otherwise.
    measured.unwrap_or(text.chars().count() as f64 * px * 0.6) * TEXT_SLACK
}

/// `text` as at most `max_lines` (≥ 1) lines, each at most `width` pixels
/// wide in `family` at `px`: broken at spaces, a word too wide for a line
/// shortened in its middle, and the last line shortened at its end when
/// the text needs more lines. Text that fits is one line, unchanged.
pub fn fit_lines(text: &str, family: &str, px: f64, width: f64, max_lines: usize) -> Vec<String> {
    let fits = |line: &str| text_width(line, family, px) <= width;
    if fits(text) {
        return vec![text.to_string()];
    }
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split(' ') {
        let word = if fits(word) {
            word.to_string()
        } else {
            shorten_middle(word, &fits)
        };
        let candidate = if current.is_empty() {
            word.clone()
        } else {
            format!("{current} {word}")
        };
        if current.is_empty() || fits(&candidate) {
            current = candidate;
        } else {
            lines.push(std::mem::replace(&mut current, word));
        }
    }
    lines.push(current);
    let max_lines = max_lines.max(1);
    if lines.len() > max_lines {
        let rest = lines.split_off(max_lines - 1).join(" ");
        lines.push(shorten_end(&rest, &fits));
    }
    lines
}

/// The longest `head…tail` of `word` (head and tail as long as each other,
/// or the head one longer) that fits; `…` alone if nothing does.
fn shorten_middle(word: &str, fits: &dyn Fn(&str) -> bool) -> String {
    let chars: Vec<char> = word.chars().collect();
    (0..chars.len())
        .rev()
        .map(|kept| {
            let head = kept.div_ceil(2);
            let tail = kept - head;
            let mut s: String = chars[..head].iter().collect();
            s.push(ELLIPSIS);
            s.extend(&chars[chars.len() - tail..]);
            s
        })
        .find(|s| fits(s))
        .unwrap_or_else(|| ELLIPSIS.to_string())
}

/// The longest start of `text` followed by `…` that fits; `…` alone if nothing does.
fn shorten_end(text: &str, fits: &dyn Fn(&str) -> bool) -> String {
    if fits(text) {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    (0..chars.len())
        .rev()
        .map(|kept| {
            let mut s: String = chars[..kept]
                .iter()
                .collect::<String>()
                .trim_end()
                .to_string();
            s.push(ELLIPSIS);
            s
        })
        .find(|s| fits(s))
        .unwrap_or_else(|| ELLIPSIS.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::SANS;

    #[test]
    fn text_that_fits_is_left_alone_and_long_text_wraps_then_shortens() {
        let short = "a short title";
        assert_eq!(fit_lines(short, SANS, 22.0, 1000.0, 2), vec![short]);

        let long = "servogp explain: the control u and its least-squares fits of a controller read from a file with a rather long name indeed";
        let lines = fit_lines(long, SANS, 22.0, 500.0, 2);
        assert_eq!(lines.len(), 2, "{lines:?}");
        for line in &lines {
            assert!(text_width(line, SANS, 22.0) <= 500.0, "{line}");
        }
        assert!(long.starts_with(&lines[0]), "{lines:?}");
        assert!(lines[1].ends_with('…'), "{lines:?}");

        let path = format!("/{}/runs/NA02-seed1", "very-long-directory".repeat(6));
        let lines = fit_lines(&format!("{path} (run NA02)"), SANS, 22.0, 600.0, 3);
        let first = &lines[0];
        assert!(
            first.starts_with("/very-long") && first.ends_with("NA02-seed1"),
            "{lines:?}"
        );
        assert!(
            first.contains('…') && text_width(first, SANS, 22.0) <= 600.0,
            "{lines:?}"
        );
        assert_eq!(lines[1], "(run NA02)");

        // Nothing fits a canvas of no width, and nothing panics.
        assert_eq!(fit_lines("word", SANS, 22.0, 0.0, 1), vec!["…"]);
    }
}
