//! Turning a [`Form`] back into an expression (a DAG node), canonically.
//!
//! The expression is cheap to evaluate and is a fixpoint of the simplifier:
//! terms are grouped by delay level and nested Horner-style in z⁻¹,
//! `L₀ + U(L₁ + U(L₂ + …))`, so a delay of `d` costs `d` unit delays in all
//! rather than `d` per term (`U(a + b)` equals `U(a) + U(b)` exactly: the
//! same values are added, one cycle later). Within a level the constant (or
//! the step weight) comes first, then the linear terms in signal order, then
//! the atoms in the DAG's canonical order, summed left to right with `-`
//! for negative coefficients. Terms sharing a coefficient magnitude other than 1
//! are factored, `3R − 3P → (* 3 (- R P))`, which saves nodes and re-reads to
//! the same coefficients exactly.

use std::collections::HashMap;

use super::dag::{Dag, Id};
use super::form::{Form, Term};
use crate::lang::tree::Node;

/// One summand of a level, before signs and factoring.
#[derive(Clone, Copy, Debug)]
enum Piece {
    /// A constant: `c₀` at level 0, a step weight above.
    Const(f64),
    /// `coef · leaf` where `leaf` is a signal or an atom node.
    Scaled { leaf: Id, coef: f64 },
}

/// The expression of `form`; `step` is the step atom `U(1)`'s core `1`.
pub(crate) fn build(dag: &mut Dag, form: &Form, step: Id) -> Id {
    if let Some(c) = form.as_constant() {
        return dag.leaf(Node::Const(c));
    }
    // Fast path for a lone term with coefficient 1 (what the general path
    // below gives too): chains of nonlinear operators hit it at every level.
    match form.single_term() {
        Some(Term::Linear {
            signal,
            delay,
            coef: 1.0,
        }) => {
            let leaf = dag.leaf(Node::Input(signal));
            return dag.delayed(leaf, delay);
        }
        Some(Term::Atom {
            atom,
            delay,
            weight: 1.0,
        }) if atom != step => return dag.delayed(atom, delay),
        _ => {}
    }
    // (delay, class, order) sort: the class keeps constants first and
    // linear terms (whose leaves are signals) before atoms.
    let mut items: Vec<(u64, Piece, u8)> = Vec::with_capacity(form.term_count() + 1);
    if form.constant != 0.0 {
        items.push((0, Piece::Const(form.constant), 0));
    }
    for term in form.terms() {
        match term {
            Term::Linear {
                signal,
                delay,
                coef,
            } => {
                let leaf = dag.leaf(Node::Input(signal));
                items.push((delay, Piece::Scaled { leaf, coef }, 1));
            }
            Term::Atom {
                atom,
                delay,
                weight,
            } if atom == step => items.push((delay, Piece::Const(weight), 0)),
            Term::Atom {
                atom,
                delay,
                weight,
            } => items.push((
                delay,
                Piece::Scaled {
                    leaf: atom,
                    coef: weight,
                },
                2,
            )),
        }
    }
    items.sort_by(|(da, pa, ca), (db, pb, cb)| {
        da.cmp(db).then(ca.cmp(cb)).then_with(|| match (pa, pb) {
            (Piece::Scaled { leaf: a, .. }, Piece::Scaled { leaf: b, .. }) => {
                if ca == &1 {
                    // Signals: by signal order, which is the order of Input nodes.
                    signal_rank(dag, *a).cmp(&signal_rank(dag, *b))
                } else {
                    dag.order(*a, *b)
                }
            }
            _ => std::cmp::Ordering::Equal,
        })
    });

    // Horner in z⁻¹, from the deepest level outwards. Each level's sum
    // may come back negated (all its summands negative), so that the level
    // above subtracts it: `(- P (U V))` rather than `(+ P (U (* -1 V)))`.
    let mut inner: Option<(u64, Signed)> = None;
    let mut end = items.len();
    while end > 0 {
        let level = items[end - 1].0;
        let mut start = end;
        while start > 0 && items[start - 1].0 == level {
            start -= 1;
        }
        let pieces: Vec<Piece> = items[start..end].iter().map(|(_, p, _)| *p).collect();
        let tail = inner.map(|(l, sum)| Signed {
            id: dag.delayed(sum.id, l - level),
            negative: sum.negative,
        });
        inner = Some((level, sum_level(dag, &pieces, tail)));
        end = start;
    }
    let (level, sum) = inner.expect("a non-constant form has terms");
    // The sign goes inside the outer delays, where it can fold into a
    // coefficient: `(U (* -2 R))` rather than `(* -1 (U (* 2 R)))`.
    let id = if sum.negative {
        negate_first(dag, sum.id)
    } else {
        sum.id
    };
    dag.delayed(id, level)
}

/// A node entering a sum with a sign.
#[derive(Clone, Copy, Debug)]
struct Signed {
    id: Id,
    negative: bool,
}

/// The rank of a signal leaf, for ordering linear terms.
fn signal_rank(dag: &Dag, leaf: Id) -> usize {
    match dag.get(leaf) {
        Node::Input(s) => s.index(),
        _ => usize::MAX,
    }
}

/// `|coef| · leaf` as a node (`leaf` itself when the magnitude is 1).
fn magnitude(dag: &mut Dag, leaf: Id, coef: f64) -> Id {
    let m = coef.abs();
    if m == 1.0 {
        leaf
    } else {
        let k = dag.leaf(Node::Const(m));
        dag.node(Node::Mul, &[k, leaf])
    }
}

/// Sums one level's pieces (already in canonical order) and the delayed
/// tail. The result is negated when every summand is negative.
fn sum_level(dag: &mut Dag, pieces: &[Piece], tail: Option<Signed>) -> Signed {
    // Group the scaled pieces by coefficient magnitude, keeping the
    // position of each group's first member; a group of two or more with a
    // magnitude other than 1 becomes `(* m (± a b …))`.
    let mut groups: Vec<(f64, Vec<(Id, bool)>)> = Vec::new();
    let mut group_of: HashMap<u64, usize> = HashMap::new();
    let mut order: Vec<Slot> = Vec::with_capacity(pieces.len() + 1);
    for p in pieces {
        match *p {
            // A constant keeps its sign: `(- -3 R)` beats `(* -1 (+ 3 R))`.
            Piece::Const(c) => order.push(Slot::Node(Signed {
                id: dag.leaf(Node::Const(c)),
                negative: false,
            })),
            Piece::Scaled { leaf, coef } => {
                let m = coef.abs();
                let negative = coef < 0.0;
                let existing = (m != 1.0).then(|| group_of.get(&m.to_bits())).flatten();
                if let Some(&g) = existing {
                    groups[g].1.push((leaf, negative));
                } else {
                    group_of.insert(m.to_bits(), groups.len());
                    order.push(Slot::Group(groups.len()));
                    groups.push((m, vec![(leaf, negative)]));
                }
            }
        }
    }
    let mut summands: Vec<Signed> = order
        .into_iter()
        .map(|slot| match slot {
            Slot::Node(s) => s,
            Slot::Group(g) => {
                let (m, members) = &groups[g];
                if let [(leaf, negative)] = members[..] {
                    return Signed {
                        id: magnitude(dag, leaf, *m),
                        negative,
                    };
                }
                // Factor out the magnitude; the inner sum starts with the
                // first member, and the group takes that member's sign.
                let flip = members[0].1;
                let mut inner = members[0].0;
                for &(leaf, neg) in &members[1..] {
                    let op = if neg != flip { Node::Sub } else { Node::Add };
                    inner = dag.node(op, &[inner, leaf]);
                }
                let k = dag.leaf(Node::Const(*m));
                Signed {
                    id: dag.node(Node::Mul, &[k, inner]),
                    negative: flip,
                }
            }
        })
        .collect();
    summands.extend(tail);
    // Lead with a positive summand when there is one, so that `C − R` reads
    // `(- C R)` rather than `(+ (* -1 R) C)`; if none is positive, sum the
    // negations and hand the sign to the caller.
    let negated = summands.iter().all(|s| s.negative);
    if negated {
        summands.iter_mut().for_each(|s| s.negative = false);
    } else if let Some(i) = summands.iter().position(|s| !s.negative) {
        let s = summands.remove(i);
        summands.insert(0, s);
    }
    let mut acc: Option<Id> = None;
    for s in summands {
        acc = Some(match acc {
            None => s.id,
            Some(a) => {
                let op = if s.negative { Node::Sub } else { Node::Add };
                dag.node(op, &[a, s.id])
            }
        });
    }
    Signed {
        id: acc.unwrap_or_else(|| dag.leaf(Node::Const(0.0))),
        negative: negated,
    }
}

/// A summand of a level before factoring: a signed node or a coefficient group.
#[derive(Clone, Copy, Debug)]
enum Slot {
    Node(Signed),
    Group(usize),
}

/// `-x` for a leading negative summand `x`, written with the negative
/// coefficient folded in: `(* m x)` → `(* -m x)`, `x` → `(* -1 x)`.
fn negate_first(dag: &mut Dag, id: Id) -> Id {
    if dag.get(id) == Node::Mul
        && let [k, x] = *dag.kids(id)
        && let Node::Const(m) = dag.get(k)
    {
        let neg = dag.leaf(Node::Const(-m));
        return dag.node(Node::Mul, &[neg, x]);
    }
    let minus_one = dag.leaf(Node::Const(-1.0));
    dag.node(Node::Mul, &[minus_one, id])
}
