//! The difference between two controllers in canonical form.
//!
//! Two GP runs rarely find the same tree, but their simplified forms may
//! agree up to a coefficient or a small nonlinear term; this is what
//! `servogp diff` shows. The linear parts are compared term by term in a
//! table (coefficient of each side and B − A), the nonlinear parts by their
//! structure ([`crate::compare::structure`]): the subtrees they share in
//! place, the ones that moved, and the places where they differ.

use std::collections::BTreeMap;
use std::fmt;

use crate::compare::pretty::compact;
use crate::compare::structure::{SIDE_WIDTH, StructureDiff, structure_diff};
use crate::lang::sexpr::format_constant;
use crate::lang::tree::Signal;
use crate::simplify::{Canonical, LinearTerm};

/// One row of the linear table: a term `coef · z^-delay signal` and its
/// coefficient on each side (`None` where the side has no such term).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TermRow {
    /// The signal.
    pub signal: Signal,
    /// Its delay in cycles.
    pub delay: u32,
    /// The coefficient in A.
    pub a: Option<f64>,
    /// The coefficient in B.
    pub b: Option<f64>,
}

impl TermRow {
    /// B − A, an absent term counting as 0.
    pub fn difference(&self) -> f64 {
        self.b.unwrap_or(0.0) - self.a.unwrap_or(0.0)
    }

    /// True if both sides have the term with bit-identical coefficients.
    pub fn same(&self) -> bool {
        matches!((self.a, self.b), (Some(a), Some(b)) if a.to_bits() == b.to_bits())
    }
}

/// How two canonical forms differ.
#[derive(Clone, Debug, PartialEq)]
pub struct CanonicalDiff {
    /// True iff the constants, the linear terms (coefficients bitwise) and
    /// the nonlinear trees are identical.
    pub equal: bool,
    /// The name of side A (a file name, a run id, ...).
    pub a_label: String,
    /// The name of side B.
    pub b_label: String,
    /// The constant term `c₀` of A and of B.
    pub constant: (f64, f64),
    /// The linear terms of both sides, merged and sorted by `(signal, delay)`.
    pub terms: Vec<TermRow>,
    /// True iff the nonlinear parts are identical (both absent counts).
    pub nonlinear_equal: bool,
    /// Node counts of the nonlinear parts (0 when absent).
    pub nonlinear_sizes: (usize, usize),
    /// The nonlinear parts of A and of B as [`compact`] lines.
    pub nonlinear_lines: (Option<String>, Option<String>),
    /// The structural difference of the nonlinear parts, when both sides
    /// have one and they differ.
    pub structure: Option<StructureDiff>,
}

/// How many changed places and moved subtrees a diff lists.
pub const LISTED: usize = 10;

/// Compares `a` with `b`; the labels name the sides in the output.
pub fn diff(a: &Canonical, b: &Canonical, a_label: &str, b_label: &str) -> CanonicalDiff {
    let constant_equal = a.constant.to_bits() == b.constant.to_bits();
    let linear_equal = a.linear.len() == b.linear.len()
        && a.linear.iter().zip(&b.linear).all(|(x, y)| same_term(x, y));
    let nonlinear_equal = a.nonlinear == b.nonlinear;

    // A malformed canonical form could repeat a (signal, delay) pair: the
    // table then shows the sum, while `equal` still compares the lists.
    let mut merged: BTreeMap<(Signal, u32), (Option<f64>, Option<f64>)> = BTreeMap::new();
    for term in &a.linear {
        let entry = &mut merged.entry((term.signal, term.delay)).or_default().0;
        *entry = Some(entry.unwrap_or(0.0) + term.coef);
    }
    for term in &b.linear {
        let entry = &mut merged.entry((term.signal, term.delay)).or_default().1;
        *entry = Some(entry.unwrap_or(0.0) + term.coef);
    }
    let terms = merged
        .into_iter()
        .map(|((signal, delay), (a, b))| TermRow {
            signal,
            delay,
            a,
            b,
        })
        .collect();

    let structure = match (&a.nonlinear, &b.nonlinear) {
        (Some(x), Some(y)) if !nonlinear_equal => Some(structure_diff(x, y, LISTED)),
        _ => None,
    };
    let line = |c: &Canonical| c.nonlinear.as_ref().map(|t| compact(t, SIDE_WIDTH));
    let size = |c: &Canonical| c.nonlinear.as_ref().map_or(0, |t| t.len());

    CanonicalDiff {
        equal: constant_equal && linear_equal && nonlinear_equal,
        a_label: a_label.to_string(),
        b_label: b_label.to_string(),
        constant: (a.constant, b.constant),
        terms,
        nonlinear_equal,
        nonlinear_sizes: (size(a), size(b)),
        nonlinear_lines: (line(a), line(b)),
        structure,
    }
}

fn same_term(x: &LinearTerm, y: &LinearTerm) -> bool {
    x.signal == y.signal && x.delay == y.delay && x.coef.to_bits() == y.coef.to_bits()
}

/// A table cell: the exact shortest form of a coefficient, blank when absent.
fn cell(value: Option<f64>) -> String {
    value.map(format_constant).unwrap_or_default()
}

impl CanonicalDiff {
    /// The report: [`CanonicalDiff::header`], then [`CanonicalDiff::forms`].
    pub fn render(&self) -> String {
        format!("{}\n{}", self.header(), self.forms())
    }

    /// The names of the sides and the verdict, three lines.
    pub fn header(&self) -> String {
        format!(
            "A = {}\nB = {}\n{}\n",
            self.a_label,
            self.b_label,
            if self.equal {
                "the canonical forms are equal"
            } else {
                "the canonical forms differ"
            }
        )
    }

    /// The table of the constant and the linear terms, then the nonlinear
    /// parts: their structure when both have one and they differ.
    ///
    /// In the table's first column ` ` marks an identical row, `~` a changed
    /// coefficient, `-` a term only in A and `+` a term only in B.
    pub fn forms(&self) -> String {
        let mut out = String::new();
        // Rows: marker, term, A, B, B − A.
        let mut rows: Vec<Vec<String>> = Vec::with_capacity(self.terms.len() + 2);
        rows.push(["", "term", "A", "B", "B - A"].map(String::from).to_vec());
        let (ca, cb) = self.constant;
        rows.push(vec![
            if ca.to_bits() == cb.to_bits() {
                " "
            } else {
                "~"
            }
            .to_string(),
            "1".to_string(),
            format_constant(ca),
            format_constant(cb),
            format_constant(cb - ca),
        ]);
        for row in &self.terms {
            let marker = match (row.a, row.b) {
                (Some(_), None) => "-",
                (None, Some(_)) => "+",
                _ if row.same() => " ",
                _ => "~",
            };
            let term = if row.delay == 0 {
                row.signal.name().to_string()
            } else {
                format!("z^-{} {}", row.delay, row.signal.name())
            };
            rows.push(vec![
                marker.to_string(),
                term,
                cell(row.a),
                cell(row.b),
                format_constant(row.difference()),
            ]);
        }
        out.push_str("linear part, u = Σ coef · z^-d signal (term `1` is the constant):\n");
        out.push_str(&table("", &rows));

        out.push('\n');
        let (na, nb) = self.nonlinear_sizes;
        match (&self.nonlinear_lines, &self.structure) {
            _ if self.nonlinear_equal && na == 0 => {
                out.push_str("nonlinear part: none on either side\n");
            }
            _ if self.nonlinear_equal => {
                out.push_str(&format!(
                    "nonlinear part: identical ({})\n",
                    counted(na, "node")
                ));
            }
            (_, Some(s)) => out.push_str(&render_structure(s)),
            ((Some(line), None), None) | ((None, Some(line)), None) => {
                let (side, n) = if na > 0 { ("A", na) } else { ("B", nb) };
                out.push_str(&format!(
                    "nonlinear part: only in {side} ({}): {line}\n",
                    counted(n, "node")
                ));
            }
            _ => unreachable!("differing nonlinear parts have a structure or one side"),
        }
        out
    }
}

/// The nonlinear parts' structure: the node counts, then the largest
/// changed places and moved subtrees.
fn render_structure(s: &StructureDiff) -> String {
    let mut out = format!(
        "nonlinear part: A {} nodes, B {} nodes; in place {}, moved {}, changed {} of A and {} of B\n",
        s.nodes.0, s.nodes.1, s.in_place, s.moved, s.changed.0, s.changed.1
    );
    let more = |out: &mut String, shown: usize, total: usize| {
        if total > shown {
            out.push_str(&format!("  … and {} more\n", total - shown));
        }
    };
    if s.change_count > 0 {
        out.push_str(&format!(
            "changed at {} (operand numbers from the root), most changed first:\n",
            counted(s.change_count, "place")
        ));
        let mut rows = Vec::new();
        for c in &s.changes {
            for (letter, side) in [("A", &c.a), ("B", &c.b)] {
                let at = if letter == "A" {
                    c.at.clone()
                } else {
                    String::new()
                };
                let size = if c.operator_only {
                    "operator".to_string()
                } else {
                    counted(side.nodes, "node")
                };
                rows.push(vec![at, letter.to_string(), size, side.text.clone()]);
            }
        }
        out.push_str(&table("  ", &rows));
        more(&mut out, s.changes.len(), s.change_count);
    }
    if s.move_count > 0 {
        out.push_str(&format!(
            "moved: {}, largest first:\n",
            counted(s.move_count, "subtree")
        ));
        let rows: Vec<Vec<String>> = s
            .moves
            .iter()
            .map(|m| {
                vec![
                    format!("#{}", m.mark),
                    counted(m.nodes, "node"),
                    format!("A {}", m.from),
                    format!("B {}", m.to),
                    m.text.clone(),
                ]
            })
            .collect();
        out.push_str(&table("  ", &rows));
        more(&mut out, s.moves.len(), s.move_count);
    }
    out
}

/// `n nouns`, or `1 noun`.
fn counted(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Rows as columns padded to their widest cell, two spaces apart, each
/// line indented by `indent` and without trailing blanks.
fn table(indent: &str, rows: &[Vec<String>]) -> String {
    let mut widths: Vec<usize> = Vec::new();
    for row in rows {
        widths.resize(widths.len().max(row.len()), 0);
        for (width, text) in widths.iter_mut().zip(row) {
            *width = (*width).max(text.chars().count());
        }
    }
    let mut out = String::new();
    for row in rows {
        let mut line = indent.to_string();
        for (i, (text, width)) in row.iter().zip(&widths).enumerate() {
            if i > 0 {
                line.push_str("  ");
            }
            line.push_str(text);
            line.extend(std::iter::repeat_n(' ', width - text.chars().count()));
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

impl fmt::Display for CanonicalDiff {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}
