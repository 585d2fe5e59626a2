//! The rewrite rules, applied bottom-up in one post-order pass.
//!
//! The pass is one [`walk::fold`] over the prefix arena (the interpreter's
//! evaluation order, with an explicit stack of [`Form`]s), so nesting depth
//! costs heap, never call stack. Each node combines its children's forms:
//!
//! - constants fold with [`crate::lang::ops`], bit-identical to the interpreter;
//! - `+`, `-` and multiplication or division by a constant stay linear and
//!   collect like terms (`R − R → 0`, `(S V) + (S V) → 2·(S V)`);
//! - `U` shifts every delay by one, turning the constant into a delayed step;
//! - `(/ a 0) → 0` (protected division), `(/ 0 b) → 0`, `(* 0 b) → 0`;
//! - `I` with a constant condition or structurally equal branches picks a
//!   branch (sound under strict semantics: an untaken branch's delays never
//!   reach the output); a condition scaled by a positive constant loses the
//!   scale;
//! - everything else is an atom whose children are themselves simplified,
//!   with a constant factor of a single-term operand pulled out of products
//!   and numerators, and product operands in canonical order.

use super::build::build;
use super::dag::{Dag, Id};
use super::form::{Form, Term};
use crate::lang::ops;
use crate::lang::tree::{Node, Tree};
use crate::lang::walk::{self, Operands};

/// The simplifier's state: the DAG and the id of the step core `1`.
#[derive(Debug)]
pub(crate) struct Simplifier {
    pub(crate) dag: Dag,
    pub(crate) step: Id,
}

impl Simplifier {
    /// A fresh simplifier.
    pub(crate) fn new() -> Simplifier {
        let mut dag = Dag::new();
        let step = dag.leaf(Node::Const(1.0));
        Simplifier { dag, step }
    }

    /// The form of `tree`, computed bottom-up without recursion.
    pub(crate) fn reduce(&mut self, tree: &Tree) -> Form {
        // The interpreter's order; children arrive first child first.
        walk::fold(
            tree.nodes(),
            |_, node, mut operands: Operands<Form>| match node {
                Node::Const(c) => Form::constant(c),
                Node::Input(s) => Form::signal(s),
                Node::Delay => operands.child().delay(self.step),
                Node::Sin => {
                    let a = operands.child();
                    self.sin(a)
                }
                Node::If => {
                    let c = operands.child();
                    let a = operands.child();
                    let b = operands.child();
                    self.if_positive(c, a, b)
                }
                Node::Add | Node::Sub | Node::Mul | Node::Div => {
                    let a = operands.child();
                    let b = operands.child();
                    match node {
                        Node::Add => a.add(b),
                        Node::Sub => a.add(b.negate()),
                        Node::Mul => self.mul(a, b),
                        _ => self.div(a, b),
                    }
                }
            },
        )
    }

    /// The expression of a form, as a DAG node.
    pub(crate) fn expr(&mut self, form: &Form) -> Id {
        build(&mut self.dag, form, self.step)
    }

    /// A form as `weight · unit`: a single term (other than a delayed
    /// constant) gives its coefficient and the term with coefficient 1;
    /// anything else gives 1 and its own expression.
    fn split(&mut self, form: &Form) -> (f64, Id) {
        match form.single_term() {
            Some(Term::Linear {
                signal,
                delay,
                coef,
            }) => {
                let leaf = self.dag.leaf(Node::Input(signal));
                (coef, self.dag.delayed(leaf, delay))
            }
            Some(Term::Atom {
                atom,
                delay,
                weight,
            }) if atom != self.step => (weight, self.dag.delayed(atom, delay)),
            _ => (1.0, self.expr(form)),
        }
    }

    fn sin(&mut self, a: Form) -> Form {
        if let Some(x) = a.as_constant() {
            return Form::constant(ops::sin(x));
        }
        let x = self.expr(&a);
        Form::atom(self.dag.node(Node::Sin, &[x]))
    }

    fn mul(&mut self, a: Form, b: Form) -> Form {
        match (a.as_constant(), b.as_constant()) {
            (Some(x), Some(y)) => Form::constant(x * y),
            (Some(k), None) => b.scale(k),
            (None, Some(k)) => a.scale(k),
            (None, None) => {
                let (wa, xa) = self.split(&a);
                let (wb, xb) = self.split(&b);
                let (first, second) = if self.dag.order(xa, xb).is_le() {
                    (xa, xb)
                } else {
                    (xb, xa)
                };
                Form::atom(self.dag.node(Node::Mul, &[first, second])).scale(wa * wb)
            }
        }
    }

    fn div(&mut self, a: Form, b: Form) -> Form {
        if let Some(y) = b.as_constant() {
            return match a.as_constant() {
                Some(x) => Form::constant(ops::div(x, y)),
                // Protected division: exactly 0 whatever the numerator.
                None if y == 0.0 => Form::constant(0.0),
                None => a.divide(y),
            };
        }
        if a.as_constant() == Some(0.0) {
            // 0/b is ±0 for finite nonzero b and 0 (protected) for b = 0.
            return Form::constant(0.0);
        }
        let (w, x) = self.split(&a);
        let y = self.expr(&b);
        Form::atom(self.dag.node(Node::Div, &[x, y])).scale(w)
    }

    fn if_positive(&mut self, c: Form, a: Form, b: Form) -> Form {
        if let Some(x) = c.as_constant() {
            return if x > 0.0 { a } else { b };
        }
        let ia = self.expr(&a);
        let ib = self.expr(&b);
        if ia == ib {
            return a;
        }
        // w·x > 0 ⇔ x > 0 for w > 0 (barring underflow of w·x to 0).
        let ic = match self.split(&c) {
            (w, x) if w > 0.0 => x,
            _ => self.expr(&c),
        };
        Form::atom(self.dag.node(Node::If, &[ic, ia, ib]))
    }
}
