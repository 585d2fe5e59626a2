//! Figures of a controller's expression tree: the raw parse tree and the
//! simplified form (linear part as a row of terms, nonlinear remainder as a
//! tree), each as SVG, PNG and Graphviz DOT text.
//!
//! The pipeline is [`fold`] (shared subtrees and the depth limit decide
//! what is drawn), [`layout`] (a tidy layout of what is left), then the
//! drawing ([`draw`]) and the DOT text ([`dot`]) of the same folded
//! structure. Folding comes first, so a tree a million levels deep costs
//! one linear pass and draws a dozen boxes. [`write_figures`] writes all
//! six files together, atomically: a reader sees all of them or none.

mod dot;
mod draw;
pub mod fold;
pub mod layout;

use std::path::{Path, PathBuf};

use codegen::lang::sexpr::format_constant;
use codegen::{Node, Tree};
use plotters::style::RGBColor;

use super::{FigureError, FigureFiles, render_png, render_svg};
use crate::runs::atomic_file::write_atomic_all;
use fold::{FoldCounts, Folded, Shown};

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

/// One form's files and what its figure shows.
#[derive(Clone, Debug)]
pub struct FormReport {
    pub svg: PathBuf,
    pub png: PathBuf,
    pub dot: PathBuf,
    /// Nodes and depth of the form's tree (for the simplified form, of
    /// [`codegen::Canonical::to_tree`]).
    pub nodes: usize,
    pub depth: usize,
    /// What the drawn tree folds and shares (for the simplified form, its
    /// nonlinear remainder's; zero when there is none).
    pub counts: FoldCounts,
}

/// The files of `servogp tree` and what they show.
#[derive(Clone, Debug)]
pub struct TreeReport {
    pub raw: FormReport,
    pub simplified: FormReport,
    /// Terms of the simplified linear part, the constant included.
    pub linear_terms: usize,
    /// Nodes of the simplified nonlinear remainder (0 when affine).
    pub nonlinear_nodes: usize,
}

/// Draws `tree` (called `label` in the titles) and its simplified form and
/// writes `tree-raw.{svg,png,dot}` and `tree-simplified.{svg,png,dot}` in
/// `dir`, all six atomically together.
pub fn write_figures(
    tree: &Tree,
    label: &str,
    options: TreeOptions,
    dir: &Path,
) -> Result<TreeReport, FigureError> {
    let raw = fold::fold(tree, options.max_depth, options.share_min);
    let raw_figure = draw::TreeFigure::raw(label, tree, &raw, options);
    let raw_dot = dot::raw(&raw_figure.title, &raw);

    let canon = codegen::simplify(tree);
    let simplified_tree = canon.to_tree();
    let nonlinear = canon
        .nonlinear
        .as_ref()
        .map(|n| fold::fold(n, options.max_depth, options.share_min));
    let simplified_figure =
        draw::TreeFigure::simplified(label, &canon, &simplified_tree, nonlinear.as_ref(), options);
    let simplified_dot = dot::simplified(&simplified_figure.title, &canon, nonlinear.as_ref());

    let forms = [
        ("tree-raw", &raw_figure, raw_dot),
        ("tree-simplified", &simplified_figure, simplified_dot),
    ];
    let mut written = Vec::new();
    for (stem, figure, dot) in forms {
        let files = FigureFiles {
            svg: dir.join(format!("{stem}.svg")),
            png: dir.join(format!("{stem}.png")),
        };
        let dot_path = dir.join(format!("{stem}.dot"));
        written.push((
            files,
            dot_path,
            render_svg(figure)?,
            render_png(figure)?,
            dot,
        ));
    }
    let contents: Vec<(&Path, &[u8])> = written
        .iter()
        .flat_map(|(files, dot_path, svg, png, dot)| {
            [
                (files.svg.as_path(), svg.as_bytes()),
                (files.png.as_path(), png.as_slice()),
                (dot_path.as_path(), dot.as_bytes()),
            ]
        })
        .collect();
    write_atomic_all(&contents).map_err(|source| FigureError::Write {
        path: dir.to_path_buf(),
        source,
    })?;

    let mut reports = written.into_iter().map(|(files, dot, ..)| (files, dot));
    let mut report = |form: &Tree, folded: Option<&Folded>| {
        let (files, dot) = reports.next().expect("two forms were written");
        FormReport {
            svg: files.svg,
            png: files.png,
            dot,
            nodes: form.len(),
            depth: form.depth(),
            counts: folded.map(Folded::counts).unwrap_or_default(),
        }
    };
    let raw = report(tree, Some(&raw));
    let simplified = report(&simplified_tree, nonlinear.as_ref());
    Ok(TreeReport {
        raw,
        simplified,
        linear_terms: canon.linear.len() + usize::from(canon.constant != 0.0),
        nonlinear_nodes: canon.nonlinear.as_ref().map_or(0, Tree::len),
    })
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
