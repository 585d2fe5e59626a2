//! The difference between two controllers in canonical form.
//!
//! Two GP runs rarely find the same tree, but their simplified forms may
//! agree up to a coefficient or a small nonlinear term; this is what
//! `servogp diff` shows. The linear parts are compared term by term in a
//! table (coefficient of each side and B − A), the nonlinear parts as a
//! unified diff of their one-node-per-line outlines ([`crate::compare::pretty`]).

use std::collections::BTreeMap;
use std::fmt;

use similar::TextDiff;

use crate::compare::pretty::pretty;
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
    /// The unified diff of the nonlinear outlines; empty when they are equal.
    pub nonlinear_diff: String,
}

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

    let outline = |c: &Canonical| c.nonlinear.as_ref().map(pretty).unwrap_or_default();
    let nonlinear_diff = if nonlinear_equal {
        String::new()
    } else {
        let (old, new) = (outline(a), outline(b));
        TextDiff::from_lines(&old, &new)
            .unified_diff()
            .header(a_label, b_label)
            .to_string()
    };
    let size = |c: &Canonical| c.nonlinear.as_ref().map_or(0, |t| t.len());

    CanonicalDiff {
        equal: constant_equal && linear_equal && nonlinear_equal,
        a_label: a_label.to_string(),
        b_label: b_label.to_string(),
        constant: (a.constant, b.constant),
        terms,
        nonlinear_equal,
        nonlinear_sizes: (size(a), size(b)),
        nonlinear_diff,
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
    /// The report: a verdict line, the table of the constant and the linear
    /// terms, and the nonlinear diff.
    ///
    /// In the first column ` ` marks an identical row, `~` a changed
    /// coefficient, `-` a term only in A and `+` a term only in B.
    pub fn render(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "A = {}\nB = {}\n{}\n\n",
            self.a_label,
            self.b_label,
            if self.equal {
                "the canonical forms are identical"
            } else {
                "the canonical forms differ"
            }
        ));

        // Rows: marker, term, A, B, B − A.
        let mut rows: Vec<[String; 5]> = Vec::with_capacity(self.terms.len() + 1);
        let (ca, cb) = self.constant;
        rows.push([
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
            rows.push([
                marker.to_string(),
                term,
                cell(row.a),
                cell(row.b),
                format_constant(row.difference()),
            ]);
        }
        let header = [
            String::new(),
            "term".to_string(),
            "A".to_string(),
            "B".to_string(),
            "B - A".to_string(),
        ];
        let mut widths = [0usize; 5];
        for row in std::iter::once(&header).chain(&rows) {
            for (width, text) in widths.iter_mut().zip(row) {
                *width = (*width).max(text.chars().count());
            }
        }
        out.push_str("linear part, u = Σ coef · z^-d signal (term `1` is the constant):\n");
        for row in std::iter::once(&header).chain(&rows) {
            let mut line = String::new();
            for (i, (text, width)) in row.iter().zip(widths).enumerate() {
                if i > 0 {
                    line.push_str("  ");
                }
                line.push_str(text);
                line.extend(std::iter::repeat_n(' ', width - text.chars().count()));
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }

        out.push('\n');
        let (na, nb) = self.nonlinear_sizes;
        if self.nonlinear_equal {
            if na == 0 {
                out.push_str("nonlinear part: none on either side\n");
            } else {
                out.push_str(&format!("nonlinear part: identical ({na} nodes)\n"));
            }
        } else {
            let describe = |n: usize| {
                if n == 0 {
                    "none".to_string()
                } else {
                    format!("{n} nodes")
                }
            };
            out.push_str(&format!(
                "nonlinear part: differs (A: {}, B: {}), one node per line:\n",
                describe(na),
                describe(nb)
            ));
            out.push_str(&self.nonlinear_diff);
            if !self.nonlinear_diff.ends_with('\n') {
                out.push('\n');
            }
        }
        out
    }
}

impl fmt::Display for CanonicalDiff {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}
