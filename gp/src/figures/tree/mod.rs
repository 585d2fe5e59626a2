//! Figures of a controller's expression tree: the raw parse tree and the
//! simplified form (linear part as a row of terms, nonlinear remainder as a
//! tree), each as SVG, PNG and Graphviz DOT text.
//!
//! The pipeline is [`fold`] (shared subtrees and the depth limit decide
//! what is drawn), [`layout`] (a tidy layout of what is left), then the
//! drawing (`draw`) and the DOT text (`dot`) of the same folded
//! structure. Folding comes first, so a tree a million levels deep costs
//! one linear pass and draws a dozen boxes. [`write_figures`] writes all
//! six files together, atomically: a reader sees all of them or none.

mod dot;
mod draw;
pub mod fold;
pub mod kind;
pub mod layout;

use std::path::{Path, PathBuf};

use codegen::Tree;

use super::{FigureError, FigureFiles, render_png, render_svg};
use crate::runs::atomic_file::write_atomic_all;
use fold::{FoldCounts, Folded};
pub use kind::{Kind, TreeOptions, compact_constant};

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
