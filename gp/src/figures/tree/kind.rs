//! What a tree figure draws and how each box looks: the folding options,
//! the kinds of box (with their colours and SVG classes), their labels and
//! compact constants. Shared by the drawing and the DOT text.

use codegen::Node;
use codegen::lang::sexpr::format_constant;
use plotters::style::RGBColor;

use super::fold::Shown;

/// What a tree figure folds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TreeOptions {
    /// Subtrees starting at this depth (the root is at depth 1) are folded into one box.
    pub max_depth: usize,
    /// The smallest repeated subtree, in nodes, drawn once and referenced.
    pub share_min: usize,
}

impl Default for TreeOptions {
    fn default() -> TreeOptions {
        TreeOptions {
            max_depth: 12,
            share_min: 5,
        }
    }
}

/// The kinds of boxes in a tree figure; each has its own fill colour, so
/// the SVG marks every box with `class="series series-node-KIND"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `+ - * / I S`.
    Function,
    /// `U`, the unit delay.
    Delay,
    /// An input signal.
    Terminal,
    Constant,
    /// A reference to a shared subtree `Sn`.
    Shared,
    /// A folded subtree.
    Folded,
    /// A term of the simplified form's linear part.
    LinearTerm,
}

impl Kind {
    pub const ALL: [Kind; 7] = [
        Kind::Function,
        Kind::Delay,
        Kind::Terminal,
        Kind::Constant,
        Kind::Shared,
        Kind::Folded,
        Kind::LinearTerm,
    ];

    /// The class name in the SVG (`series-` is prefixed there).
    pub fn class(self) -> &'static str {
        match self {
            Kind::Function => "node-function",
            Kind::Delay => "node-delay",
            Kind::Terminal => "node-terminal",
            Kind::Constant => "node-constant",
            Kind::Shared => "node-shared",
            Kind::Folded => "node-folded",
            Kind::LinearTerm => "linear-term",
        }
    }

    /// The box's fill: light, so black labels stay legible, and unlike any
    /// other colour of the figure (the SVG classes are found by colour).
    pub fn fill(self) -> RGBColor {
        match self {
            Kind::Function => RGBColor(0xCF, 0xE2, 0xF3),
            Kind::Delay => RGBColor(0xF9, 0xCB, 0x9C),
            Kind::Terminal => RGBColor(0xD9, 0xEA, 0xD3),
            Kind::Constant => RGBColor(0xFF, 0xF2, 0xCC),
            Kind::Shared => RGBColor(0xD9, 0xD2, 0xE9),
            Kind::Folded => RGBColor(0xE0, 0xE0, 0xE0),
            Kind::LinearTerm => RGBColor(0xF4, 0xCC, 0xCC),
        }
    }
}

impl Shown {
    /// The kind of box this is drawn as.
    pub fn kind(&self) -> Kind {
        match self {
            Shown::Node(Node::Delay) => Kind::Delay,
            Shown::Node(Node::Input(_)) => Kind::Terminal,
            Shown::Node(Node::Const(_)) => Kind::Constant,
            Shown::Node(_) => Kind::Function,
            Shown::Shared { .. } => Kind::Shared,
            Shown::Folded { .. } => Kind::Folded,
        }
    }

    /// The box's text, with constants written by `constant`.
    pub fn label(&self, constant: fn(f64) -> String) -> String {
        match self {
            Shown::Node(Node::Const(c)) => constant(*c),
            Shown::Node(Node::Input(s)) => s.name().to_string(),
            Shown::Node(node) => node.symbol().unwrap_or("?").to_string(),
            Shown::Shared { number, .. } => format!("S{number}"),
            Shown::Folded { nodes, .. } => format!("⋯ {nodes} nodes"),
        }
    }
}

/// A constant in at most about six characters (four significant digits):
/// the figure's boxes stay narrow; the DOT text keeps every digit.
pub fn compact_constant(c: f64) -> String {
    let exact = format_constant(c);
    if exact.chars().count() <= 6 {
        return exact;
    }
    let magnitude = c.abs();
    if (0.01..1e5).contains(&magnitude) {
        let decimals = (3 - magnitude.log10().floor() as i32).max(0) as usize;
        let rounded = format!("{c:.decimals$}");
        rounded
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{c:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_are_compact() {
        assert_eq!(compact_constant(35.0), "35");
        assert_eq!(compact_constant(0.5), "0.5");
        assert_eq!(compact_constant(-600.0), "-600");
        assert_eq!(compact_constant(1.0 / 3.0), "0.3333");
        assert_eq!(compact_constant(123.456789), "123.5");
        assert_eq!(compact_constant(2.5123e-7), "2.51e-7");
        assert_eq!(compact_constant(12_345_678.0), "1.23e7");
    }
}
