//! The simplified form of a controller (docs/model.md §11):
//! `u = c₀ + Σ c[s,d]·z^-d s + N`, a linear part over delayed input signals
//! and a nonlinear remainder.
//!
//! This type is the contract between the simplifier, the emitter, the reader
//! and the diff: all of them speak in `Canonical`.

use std::fmt;
use std::fmt::Write as _;

use super::form::{Form, Term};
use super::rules::Simplifier;
use crate::lang::sexpr::{format_constant, print};
use crate::lang::tree::{Signal, Tree};

/// One linear term `coef · z^-delay signal`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearTerm {
    /// The input signal.
    pub signal: Signal,
    /// How many cycles it is delayed (0 = the current sample).
    pub delay: u32,
    /// Its coefficient; never zero in a canonical form.
    pub coef: f64,
}

/// A controller in canonical form.
///
/// Invariants: `linear` is sorted by `(signal, delay)` with at most one term
/// per pair and no zero coefficient; `nonlinear` is itself simplified and is
/// `None` when the controller is affine. Delayed constants such as `(U 5)`
/// (0 at k = 0, 5 afterwards) are not linear terms: they stay in `nonlinear`.
#[derive(Clone, Debug, PartialEq)]
pub struct Canonical {
    /// The constant term `c₀`.
    pub constant: f64,
    /// The linear terms.
    pub linear: Vec<LinearTerm>,
    /// The nonlinear remainder `N`, if any.
    pub nonlinear: Option<Tree>,
}

impl Canonical {
    /// An evaluable tree with the same behaviour: `c₀ + Σ coef·U^d(s) + N`,
    /// with the constant first, the linear terms in `(signal, delay)` order,
    /// and delays nested Horner-style (`L₀ + U(L₁ + U(…))`) so that each
    /// level of delay costs one `U` node in all.
    pub fn to_tree(&self) -> Tree {
        let mut s = Simplifier::new();
        let form = form_of(&mut s, self);
        let id = s.expr(&form);
        s.dag.to_tree(id)
    }

    /// Number of nodes of [`Canonical::to_tree`].
    pub fn node_count(&self) -> usize {
        self.to_tree().len()
    }

    /// True when there is no nonlinear remainder.
    pub fn is_affine(&self) -> bool {
        self.nonlinear.is_none()
    }

    /// The controller as a difference equation, e.g.
    /// `u[k] = 3 + 600·R[k] - 600·P[k] - 40·V[k-1] + N[k]`, followed by a
    /// second line `N[k] = <s-expression>` when there is a nonlinear part.
    pub fn difference_equation(&self) -> String {
        let mut out = self.linear_equation();
        if let Some(n) = &self.nonlinear {
            let _ = write!(out, "\nN[k] = {}", print(n));
        }
        out
    }

    /// The first line of [`Canonical::difference_equation`] alone: the
    /// linear part, with `N[k]` standing for the nonlinear remainder.
    pub fn linear_equation(&self) -> String {
        let mut out = String::from("u[k] =");
        let mut first = true;
        let mut push = |out: &mut String, negative: bool, text: &str| {
            match (first, negative) {
                (true, false) => out.push(' '),
                (true, true) => out.push_str(" -"),
                (false, false) => out.push_str(" + "),
                (false, true) => out.push_str(" - "),
            }
            out.push_str(text);
            first = false;
        };
        let has_terms = !self.linear.is_empty() || self.nonlinear.is_some();
        if self.constant != 0.0 || !has_terms {
            if has_terms {
                let negative = self.constant < 0.0;
                push(&mut out, negative, &format_constant(self.constant.abs()));
            } else {
                push(&mut out, false, &format_constant(self.constant));
            }
        }
        for t in &self.linear {
            let at = if t.delay == 0 {
                format!("{}[k]", t.signal)
            } else {
                format!("{}[k-{}]", t.signal, t.delay)
            };
            let m = t.coef.abs();
            let text = if m == 1.0 {
                at
            } else {
                format!("{}·{at}", format_constant(m))
            };
            push(&mut out, t.coef < 0.0, &text);
        }
        if self.nonlinear.is_some() {
            push(&mut out, false, "N[k]");
        }
        out
    }

    /// The linear part as an aligned table with the columns signal, delay
    /// and coefficient; the constant is the row `1` with delay `-`.
    pub fn linear_table(&self) -> String {
        let mut rows: Vec<[String; 3]> =
            vec![["signal".into(), "delay".into(), "coefficient".into()]];
        if self.constant != 0.0 {
            rows.push(["1".into(), "-".into(), format_constant(self.constant)]);
        }
        for t in &self.linear {
            rows.push([
                t.signal.name().into(),
                t.delay.to_string(),
                format_constant(t.coef),
            ]);
        }
        let widths: Vec<usize> = (0..3)
            .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
            .collect();
        let mut out = String::new();
        for r in &rows {
            // Text columns left-aligned, the coefficient right-aligned.
            let line = format!(
                "{:<w0$}  {:>w1$}  {:>w2$}",
                r[0],
                r[1],
                r[2],
                w0 = widths[0],
                w1 = widths[1],
                w2 = widths[2]
            );
            out.push_str(line.trim_end());
            out.push('\n');
        }
        out
    }
}

impl fmt::Display for Canonical {
    /// One line: the s-expression of [`Canonical::to_tree`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&print(&self.to_tree()))
    }
}

/// Splits a working form into the public canonical form.
pub(super) fn canonical_of(s: &mut Simplifier, form: &Form) -> Canonical {
    if let Some(c) = form.as_constant() {
        // A pure constant keeps its exact bits (it is a fold).
        return Canonical {
            constant: c,
            linear: Vec::new(),
            nonlinear: None,
        };
    }
    let mut linear: Vec<LinearTerm> = form
        .terms()
        .filter_map(|t| match t {
            Term::Linear {
                signal,
                delay,
                coef,
            } => Some(LinearTerm {
                signal,
                delay: u32::try_from(delay).unwrap_or(u32::MAX),
                coef,
            }),
            Term::Atom { .. } => None,
        })
        .collect();
    linear.sort_by_key(|t| (t.signal, t.delay));
    let atoms = form.atoms_only();
    let nonlinear = (atoms.term_count() > 0).then(|| {
        let id = s.expr(&atoms);
        s.dag.to_tree(id)
    });
    Canonical {
        // ±0 next to other terms is dropped: x + (−0) is x exactly.
        constant: if form.constant == 0.0 {
            0.0
        } else {
            form.constant
        },
        linear,
        nonlinear,
    }
}

/// The working form of a canonical form (for `to_tree`).
fn form_of(s: &mut Simplifier, canon: &Canonical) -> Form {
    let mut form = Form::constant(canon.constant);
    for t in &canon.linear {
        form.add_linear(t.signal, u64::from(t.delay), t.coef);
    }
    match &canon.nonlinear {
        Some(n) => {
            let nonlinear = s.reduce(n);
            form.add(nonlinear)
        }
        None => form,
    }
}
