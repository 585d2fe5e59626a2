//! The picture of a folded tree: boxes labelled with the operator, signal
//! or constant, edges as lines, the shared definitions `S1 …` below the
//! tree, and for the simplified form the linear part as a row of terms.
//!
//! Everything is placed first in nominal pixels as [`Block`]s (a tree, a
//! caption, a box) that stack and wrap into rows; the figure's size follows
//! from that. A figure wider than [`MAX_WIDTH`] first narrows the gaps
//! between boxes and then shrinks as a whole (boxes and labels alike), so
//! nothing overlaps at any size.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use codegen::{Canonical, LinearTerm, Tree};

use super::fold::{Folded, Shown};
use super::kind::{Kind, TreeOptions, compact_constant};
use super::layout::tidy;
use crate::figures::title::{fit_lines, text_width};
use crate::figures::{Figure, FigureError, MONO, SANS};

/// Size of the node labels (monospace).
const LABEL_PX: f64 = 14.0;
/// Size of captions (the linear part, the definitions' names).
const CAPTION_PX: f64 = 15.0;
const BOX_HEIGHT: f64 = 24.0;
/// Space between a box's label and its sides.
const BOX_PADDING: f64 = 7.0;
const MIN_BOX_WIDTH: f64 = 26.0;
/// From the top of one row of a tree to the next.
const ROW_HEIGHT: f64 = 56.0;
/// Between blocks side by side and between sections one above the other.
const BLOCK_GAP: f64 = 32.0;
/// Between a caption and the tree it names.
const CAPTION_GAP: f64 = 10.0;
/// Gaps between neighbouring boxes of a row, widest first: the narrower
/// ones are tried when the figure would be wider than [`MAX_WIDTH`].
const BOX_GAPS: [f64; 3] = [12.0, 6.0, 3.0];
/// The largest canvas; a larger drawing is scaled down to fit.
const MAX_WIDTH: f64 = 6000.0;
const MAX_HEIGHT: f64 = 6000.0;
/// The narrowest row the definitions and linear terms wrap at.
const MIN_WRAP: f64 = 1100.0;
const MARGIN: f64 = 24.0;
/// The title strip: title and summary line.
const HEADER: f64 = 76.0;
const TITLE_PX: f64 = 22.0;
const SUMMARY_PX: f64 = 15.0;

const EDGE_COLOR: RGBColor = RGBColor(0x8A, 0x8A, 0x8A);
const BORDER_COLOR: RGBColor = RGBColor(0x40, 0x40, 0x40);
const TEXT_COLOR: RGBColor = RGBColor(0x10, 0x10, 0x10);

/// One thing drawn, in nominal pixels relative to its block.
#[derive(Clone, Debug)]
enum Mark {
    Edge {
        from: (f64, f64),
        to: (f64, f64),
    },
    /// A labelled box; `(x, y)` is its top left corner.
    Box {
        x: f64,
        y: f64,
        width: f64,
        label: String,
        kind: Kind,
    },
    /// A line of text, vertically centred on a box's height from `y`.
    Caption {
        x: f64,
        y: f64,
        text: String,
    },
}

impl Mark {
    fn moved(self, dx: f64, dy: f64) -> Mark {
        match self {
            Mark::Edge { from, to } => Mark::Edge {
                from: (from.0 + dx, from.1 + dy),
                to: (to.0 + dx, to.1 + dy),
            },
            Mark::Box {
                x,
                y,
                width,
                label,
                kind,
            } => Mark::Box {
                x: x + dx,
                y: y + dy,
                width,
                label,
                kind,
            },
            Mark::Caption { x, y, text } => Mark::Caption {
                x: x + dx,
                y: y + dy,
                text,
            },
        }
    }
}

/// A rectangle of marks with its origin at the top left.
#[derive(Clone, Debug, Default)]
struct Block {
    marks: Vec<Mark>,
    width: f64,
    height: f64,
}

fn box_width(label: &str) -> f64 {
    (text_width(label, MONO, LABEL_PX) + 2.0 * BOX_PADDING).max(MIN_BOX_WIDTH)
}

impl Block {
    fn caption(text: &str) -> Block {
        Block {
            width: text_width(text, SANS, CAPTION_PX),
            height: BOX_HEIGHT,
            marks: vec![Mark::Caption {
                x: 0.0,
                y: 0.0,
                text: text.to_string(),
            }],
        }
    }

    fn single_box(label: String, kind: Kind) -> Block {
        let width = box_width(&label);
        Block {
            width,
            height: BOX_HEIGHT,
            marks: vec![Mark::Box {
                x: 0.0,
                y: 0.0,
                width,
                label,
                kind,
            }],
        }
    }

    /// A tree of boxes in its tidy layout, `gap` apart in a row.
    fn tree(boxes: &[Shown], gap: f64) -> Block {
        let labels: Vec<String> = boxes.iter().map(|b| b.label(compact_constant)).collect();
        let widths: Vec<f64> = labels.iter().map(|l| box_width(l)).collect();
        let arities: Vec<usize> = boxes.iter().map(Shown::arity).collect();
        let placed = tidy(&widths, &arities, gap);
        let top = |i: usize| placed.row[i] as f64 * ROW_HEIGHT;
        let mut marks: Vec<Mark> = (1..boxes.len())
            .filter_map(|i| {
                let p = placed.parent[i]?;
                Some(Mark::Edge {
                    from: (placed.x[p], top(p) + BOX_HEIGHT),
                    to: (placed.x[i], top(i)),
                })
            })
            .collect();
        marks.extend(
            boxes
                .iter()
                .zip(labels)
                .enumerate()
                .map(|(i, (shown, label))| Mark::Box {
                    x: placed.x[i] - widths[i] / 2.0,
                    y: top(i),
                    width: widths[i],
                    label,
                    kind: shown.kind(),
                }),
        );
        Block {
            marks,
            width: placed.width,
            height: (placed.rows - 1) as f64 * ROW_HEIGHT + BOX_HEIGHT,
        }
    }

    /// The blocks one above the other, `gap` apart, left-aligned.
    fn stack(blocks: Vec<Block>, gap: f64) -> Block {
        let mut out = Block::default();
        for (i, block) in blocks.into_iter().enumerate() {
            let y = if i == 0 { 0.0 } else { out.height + gap };
            out.width = out.width.max(block.width);
            out.height = y + block.height;
            out.marks
                .extend(block.marks.into_iter().map(|m| m.moved(0.0, y)));
        }
        out
    }

    /// The blocks left to right, `gap` apart, in rows no wider than `wrap`
    /// (a block wider than that gets a row of its own).
    fn flow(blocks: Vec<Block>, gap: f64, wrap: f64) -> Block {
        let mut out = Block::default();
        let (mut x, mut row_top, mut row_height) = (0.0, 0.0, 0.0f64);
        for block in blocks {
            if x > 0.0 && x + block.width > wrap {
                row_top += row_height + gap;
                (x, row_height) = (0.0, 0.0);
            }
            out.marks
                .extend(block.marks.into_iter().map(|m| m.moved(x, row_top)));
            out.width = out.width.max(x + block.width);
            row_height = row_height.max(block.height);
            out.height = row_top + row_height;
            x += block.width + gap;
        }
        out
    }
}

/// A tree figure, ready to draw.
pub struct TreeFigure {
    /// The figure's title, also the DOT graph's label.
    pub title: String,
    /// The title as drawn: on one line, shortened if the canvas is too narrow.
    title_line: String,
    summary: String,
    body: Block,
    /// Pixels per nominal pixel (below 1 when the drawing had to shrink).
    scale: f64,
    size: (u32, u32),
}

impl TreeFigure {
    /// The raw parse tree.
    pub fn raw(label: &str, tree: &Tree, folded: &Folded, options: TreeOptions) -> TreeFigure {
        let title = format!(
            "{label}: raw tree, {} nodes, depth {}",
            tree.len(),
            tree.depth()
        );
        TreeFigure::fit(title, summary(folded, options), |gap| {
            let main = Block::tree(&folded.main, gap);
            let wrap = wrap_width(main.width);
            let mut sections = vec![main];
            sections.extend(definitions(folded, gap, wrap));
            Block::stack(sections, BLOCK_GAP)
        })
    }

    /// The simplified form: its linear part as a row of terms and its
    /// nonlinear remainder (folded as `nonlinear`) as a tree.
    pub fn simplified(
        label: &str,
        canon: &Canonical,
        simplified: &Tree,
        nonlinear: Option<&Folded>,
        options: TreeOptions,
    ) -> TreeFigure {
        let title = format!(
            "{label}: simplified, {} nodes, depth {}",
            simplified.len(),
            simplified.depth()
        );
        let summary = match nonlinear {
            Some(folded) => format!("nonlinear part: {}", summary(folded, options)),
            None => "the controller is affine: all of it is the linear part".to_string(),
        };
        TreeFigure::fit(title, summary, |gap| {
            let tree = nonlinear.map(|folded| Block::tree(&folded.main, gap));
            let wrap = wrap_width(tree.as_ref().map_or(0.0, |t| t.width));
            let mut sections = vec![linear_part(canon, nonlinear.is_some(), wrap)];
            match (tree, nonlinear) {
                (Some(tree), Some(folded)) => {
                    let caption = Block::caption("nonlinear part N:");
                    sections.push(Block::stack(vec![caption, tree], CAPTION_GAP));
                    sections.extend(definitions(folded, gap, wrap));
                }
                _ => sections.push(Block::caption("nonlinear part: none")),
            }
            Block::stack(sections, BLOCK_GAP)
        })
    }

    /// Composes the body with the widest gap that fits, then scales it
    /// down if even the narrowest does not.
    fn fit(title: String, summary: String, compose: impl Fn(f64) -> Block) -> TreeFigure {
        let room = (MAX_WIDTH - 2.0 * MARGIN, MAX_HEIGHT - HEADER - MARGIN);
        let mut body = compose(BOX_GAPS[0]);
        for &gap in &BOX_GAPS[1..] {
            if body.width <= room.0 {
                break;
            }
            body = compose(gap);
        }
        let scale = (room.0 / body.width).min(room.1 / body.height).min(1.0);
        // One line each, shortened if even the widest canvas cannot hold it.
        let one_line = |text: &str, px| fit_lines(text, SANS, px, room.0, 1).remove(0);
        let (title_line, summary) = (one_line(&title, TITLE_PX), one_line(&summary, SUMMARY_PX));
        let width = (body.width * scale)
            .max(text_width(&title_line, SANS, TITLE_PX))
            .max(text_width(&summary, SANS, SUMMARY_PX))
            .min(room.0)
            + 2.0 * MARGIN;
        let height = HEADER + body.height * scale + MARGIN;
        TreeFigure {
            title,
            title_line,
            summary,
            body,
            scale,
            size: (width.ceil() as u32, height.ceil() as u32),
        }
    }

    /// A nominal point in canvas pixels.
    fn at(&self, (x, y): (f64, f64)) -> (i32, i32) {
        (
            (MARGIN + x * self.scale).round() as i32,
            (HEADER + y * self.scale).round() as i32,
        )
    }
}

/// The width rows of definitions and terms wrap at, given the main tree's.
fn wrap_width(tree_width: f64) -> f64 {
    tree_width.clamp(MIN_WRAP, MAX_WIDTH - 2.0 * MARGIN)
}

/// The summary line: what is shared and what is folded.
fn summary(folded: &Folded, options: TreeOptions) -> String {
    let counts = folded.counts();
    let shared = match counts.shared {
        0 => format!("no repeated subtree of {}+ nodes", options.share_min),
        n => format!(
            "{n} repeated subtree{} of {}+ nodes drawn once below as S1…, referenced {} times",
            plural(n),
            options.share_min,
            counts.references
        ),
    };
    let folds = match counts.folded {
        0 => format!("nothing below depth {} to fold", options.max_depth),
        n => format!(
            "{n} subtree{} from depth {} folded into grey boxes, hiding {} nodes",
            plural(n),
            options.max_depth,
            counts.folded_nodes
        ),
    };
    format!("{} boxes drawn; {shared}; {folds}", counts.boxes)
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// The shared definitions, each under its name, in rows `wrap` wide.
fn definitions(folded: &Folded, gap: f64, wrap: f64) -> Option<Block> {
    if folded.definitions.is_empty() {
        return None;
    }
    let blocks = folded
        .definitions
        .iter()
        .map(|d| {
            let name = format!(
                "S{} = ({} nodes, occurs {}×)",
                d.number, d.nodes, d.occurrences
            );
            Block::stack(
                vec![Block::caption(&name), Block::tree(&d.boxes, gap)],
                CAPTION_GAP,
            )
        })
        .collect();
    let heading = Block::caption("shared subtrees, each drawn once:");
    Some(Block::stack(
        vec![heading, Block::flow(blocks, BLOCK_GAP, wrap)],
        CAPTION_GAP,
    ))
}

/// The linear part `u = c₀ + Σ c·z^-d·s (+ N)` as a row of term boxes.
fn linear_part(canon: &Canonical, has_nonlinear: bool, wrap: f64) -> Block {
    let mut terms: Vec<String> = Vec::new();
    if canon.constant != 0.0 {
        terms.push(compact_constant(canon.constant));
    }
    terms.extend(canon.linear.iter().map(term_text));
    if terms.is_empty() {
        return Block::caption("linear part: none");
    }
    let mut blocks = vec![Block::caption("linear part:  u =")];
    for (i, term) in terms.into_iter().enumerate() {
        // Every term but the first shows its sign, like a sum written out.
        let signed = match (i, term.strip_prefix('-')) {
            (_, Some(magnitude)) => format!("−{magnitude}"),
            (0, None) => term,
            (_, None) => format!("+{term}"),
        };
        blocks.push(Block::single_box(signed, Kind::LinearTerm));
    }
    if has_nonlinear {
        blocks.push(Block::caption("+ N"));
    }
    Block::flow(blocks, CAPTION_GAP, wrap)
}

/// `c·z^-d·s`: the coefficient (left out when it is 1), the delay as a
/// power of z (left out when 0), the signal. Plain digits: the font's
/// superscripts are too small to read.
fn term_text(term: &LinearTerm) -> String {
    let coef = match term.coef {
        1.0 => String::new(),
        -1.0 => "-".to_string(),
        c => format!("{}·", compact_constant(c)),
    };
    let delay = match term.delay {
        0 => String::new(),
        d => format!("z^-{d}·"),
    };
    format!("{coef}{delay}{}", term.signal)
}

impl Figure for TreeFigure {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let left_top = Pos::new(HPos::Left, VPos::Top);
        let margin = MARGIN as i32;
        for (text, y, px) in [
            (&self.title_line, 14, TITLE_PX),
            (&self.summary, 46, SUMMARY_PX),
        ] {
            let style = (SANS, px).into_font().color(&TEXT_COLOR).pos(left_top);
            area.draw(&Text::new(text.as_str(), (margin, y), style))
                .map_err(|e| FigureError::draw("title", e))?;
        }
        let label_style = (MONO, LABEL_PX * self.scale)
            .into_font()
            .color(&TEXT_COLOR)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let caption_style = (SANS, CAPTION_PX * self.scale)
            .into_font()
            .color(&TEXT_COLOR)
            .pos(Pos::new(HPos::Left, VPos::Center));
        // Edges first, so boxes cover their ends.
        for mark in &self.body.marks {
            if let Mark::Edge { from, to } = mark {
                let line = PathElement::new(vec![self.at(*from), self.at(*to)], EDGE_COLOR);
                area.draw(&line).map_err(|e| FigureError::draw("edge", e))?;
            }
        }
        for mark in &self.body.marks {
            match mark {
                Mark::Edge { .. } => {}
                Mark::Box {
                    x,
                    y,
                    width,
                    label,
                    kind,
                } => {
                    let corners = [self.at((*x, *y)), self.at((x + width, y + BOX_HEIGHT))];
                    let draw = |e| FigureError::draw("box", e);
                    area.draw(&Rectangle::new(corners, kind.fill().filled()))
                        .map_err(draw)?;
                    area.draw(&Rectangle::new(corners, BORDER_COLOR.stroke_width(1)))
                        .map_err(draw)?;
                    let centre = self.at((x + width / 2.0, y + BOX_HEIGHT / 2.0));
                    area.draw(&Text::new(label.as_str(), centre, label_style.clone()))
                        .map_err(draw)?;
                }
                Mark::Caption { x, y, text } => {
                    let start = self.at((*x, y + BOX_HEIGHT / 2.0));
                    area.draw(&Text::new(text.as_str(), start, caption_style.clone()))
                        .map_err(|e| FigureError::draw("caption", e))?;
                }
            }
        }
        Ok(())
    }

    fn series_classes(&self) -> Vec<(RGBColor, String)> {
        Kind::ALL
            .iter()
            .map(|k| (k.fill(), k.class().to_string()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn term(coef: f64, delay: u32) -> LinearTerm {
        LinearTerm {
            signal: codegen::Signal::V,
            delay,
            coef,
        }
    }

    #[test]
    fn linear_terms_read_as_delayed_signals() {
        assert_eq!(term_text(&term(-40.0, 1)), "-40·z^-1·V");
        assert_eq!(term_text(&term(1.0, 0)), "V");
        assert_eq!(term_text(&term(-1.0, 12)), "-z^-12·V");
        assert_eq!(term_text(&term(0.5, 0)), "0.5·V");
    }

    #[test]
    fn a_wide_tree_shrinks_to_the_largest_canvas() {
        // A complete binary tree of 12 levels: 2048 leaves, far wider than the canvas.
        let mut nodes = Vec::new();
        let mut open = vec![1usize];
        while let Some(depth) = open.pop() {
            if depth < 12 {
                nodes.push(codegen::Node::Add);
                open.extend([depth + 1, depth + 1]);
            } else {
                nodes.push(codegen::Node::Input(codegen::Signal::R));
            }
        }
        let tree = Tree::from_prefix(nodes).unwrap();
        let folded = super::super::fold::fold(&tree, 12, usize::MAX);
        let figure = TreeFigure::raw("wide", &tree, &folded, TreeOptions::default());
        let (width, _) = figure.size();
        assert!(width as f64 <= MAX_WIDTH);
        assert!(figure.scale < 1.0);
    }
}
