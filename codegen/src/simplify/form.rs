//! The working form of a simplified subtree: `c₀ + Σ c·z^-d s + Σ w·z^-d M`.
//!
//! Every subtree the simplifier has seen is one [`Form`]: a constant, linear
//! terms over delayed signals, and weighted nonlinear *atoms* (a DAG node
//! `M` delayed `d` cycles). A delayed constant `U^d(c)` is the atom
//! `c · U^d(1)` (the "step" atom), never part of the constant.
//!
//! Two representation tricks keep deep inputs linear-time: delays are stored
//! relative to a lazy `shift` (so `U` is O(1)) and signs relative to a lazy
//! `sign` (so negation is O(1)); sums merge the smaller form into the larger.
//! Both tricks are exact: shifting is bookkeeping and `sign` is ±1.

use std::collections::BTreeMap;
use std::collections::btree_map::Entry;

use super::dag::Id;
use crate::lang::tree::Signal;

/// One term of a form, with its actual delay and coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Term {
    /// `coef · z^-delay signal`.
    Linear {
        signal: Signal,
        delay: u64,
        coef: f64,
    },
    /// `weight · z^-delay atom`.
    Atom { atom: Id, delay: u64, weight: f64 },
}

/// A subtree in working form (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) struct Form {
    /// The constant term; absent when zero and the form has other terms.
    pub(crate) constant: f64,
    /// Added to every stored delay.
    shift: i64,
    /// Multiplies every stored coefficient and weight (±1).
    sign: f64,
    /// Stored linear coefficients, keyed by (signal, delay − shift).
    linear: BTreeMap<(Signal, i64), f64>,
    /// Stored atom weights, keyed by (delay − shift, atom).
    atoms: BTreeMap<(i64, Id), f64>,
}

/// Adds `value` to the entry at `key`, removing it when the sum is zero.
fn accumulate<K: Ord>(map: &mut BTreeMap<K, f64>, key: K, value: f64) {
    match map.entry(key) {
        Entry::Vacant(e) => {
            if value != 0.0 {
                e.insert(value);
            }
        }
        Entry::Occupied(mut e) => {
            let sum = *e.get() + value;
            if sum == 0.0 {
                e.remove();
            } else {
                *e.get_mut() = sum;
            }
        }
    }
}

impl Form {
    /// The constant `c`.
    pub(crate) fn constant(c: f64) -> Form {
        Form {
            constant: c,
            shift: 0,
            sign: 1.0,
            linear: BTreeMap::new(),
            atoms: BTreeMap::new(),
        }
    }

    /// The undelayed signal `s`.
    pub(crate) fn signal(s: Signal) -> Form {
        let mut f = Form::constant(0.0);
        f.linear.insert((s, 0), 1.0);
        f
    }

    /// The undelayed atom `atom` with weight 1.
    pub(crate) fn atom(atom: Id) -> Form {
        let mut f = Form::constant(0.0);
        f.atoms.insert((0, atom), 1.0);
        f
    }

    /// Adds `coef · z^-delay signal`.
    pub(crate) fn add_linear(&mut self, signal: Signal, delay: u64, coef: f64) {
        let key = (signal, delay as i64 - self.shift);
        accumulate(&mut self.linear, key, coef * self.sign);
    }

    /// Number of linear terms and atoms.
    pub(crate) fn term_count(&self) -> usize {
        self.linear.len() + self.atoms.len()
    }

    /// The value if the form is a pure constant.
    pub(crate) fn as_constant(&self) -> Option<f64> {
        (self.term_count() == 0).then_some(self.constant)
    }

    /// The terms with their actual delays and coefficients, in key order.
    pub(crate) fn terms(&self) -> impl Iterator<Item = Term> + '_ {
        let lin = self.linear.iter().map(|(&(signal, d), &v)| Term::Linear {
            signal,
            delay: (d + self.shift) as u64,
            coef: v * self.sign,
        });
        let atoms = self.atoms.iter().map(|(&(d, atom), &v)| Term::Atom {
            atom,
            delay: (d + self.shift) as u64,
            weight: v * self.sign,
        });
        lin.chain(atoms)
    }

    /// The only term, if the form is exactly one term with no constant.
    pub(crate) fn single_term(&self) -> Option<Term> {
        if self.term_count() == 1 && self.constant == 0.0 {
            self.terms().next()
        } else {
            None
        }
    }

    /// The same form without its constant and linear terms.
    pub(crate) fn atoms_only(&self) -> Form {
        Form {
            constant: 0.0,
            shift: self.shift,
            sign: self.sign,
            linear: BTreeMap::new(),
            atoms: self.atoms.clone(),
        }
    }

    /// `-self`, exactly.
    pub(crate) fn negate(mut self) -> Form {
        self.constant = -self.constant;
        self.sign = -self.sign;
        self
    }

    /// `self + other`. The constants add as `self.constant + other.constant`
    /// (the interpreter's operand order, so constant sums fold bit-exactly).
    pub(crate) fn add(self, other: Form) -> Form {
        let constant = self.constant + other.constant;
        let (mut big, small) = if self.term_count() >= other.term_count() {
            (self, other)
        } else {
            (other, self)
        };
        // Translate the small form's stored keys and values into the big one's frame.
        let rebase = small.shift - big.shift;
        let resign = small.sign * big.sign;
        for ((s, d), v) in small.linear {
            accumulate(&mut big.linear, (s, d + rebase), v * resign);
        }
        for ((d, atom), v) in small.atoms {
            accumulate(&mut big.atoms, (d + rebase, atom), v * resign);
        }
        big.constant = constant;
        big
    }

    /// `self · k` for a constant `k`; zero terms disappear.
    pub(crate) fn scale(mut self, k: f64) -> Form {
        if k == 0.0 && self.term_count() > 0 {
            // 0 · x → 0 (exact for finite x); `+ 0.0` turns −0 into +0.
            return Form::constant(self.constant * k + 0.0);
        }
        self.constant *= k;
        self.map_values(|v| v * k);
        self
    }

    /// `self / b` for a nonzero constant `b`, dividing every coefficient.
    /// Exact when `b` is a power of two; otherwise `(c/b)·x` may differ from
    /// `(c·x)/b` in the last place.
    pub(crate) fn divide(mut self, b: f64) -> Form {
        self.constant /= b;
        self.map_values(|v| v / b);
        self
    }

    /// Applies `f` to every stored coefficient (which commutes with the ±1
    /// sign), dropping those that become zero.
    fn map_values(&mut self, f: impl Fn(f64) -> f64) {
        self.linear.retain(|_, v| {
            *v = f(*v);
            *v != 0.0
        });
        self.atoms.retain(|_, v| {
            *v = f(*v);
            *v != 0.0
        });
    }

    /// `U(self)`: every delay grows by one and the constant `c` becomes the
    /// step atom `c · U(1)`, which is 0 at k = 0.
    pub(crate) fn delay(mut self, step: Id) -> Form {
        if self.constant != 0.0 {
            let stored = self.constant * self.sign;
            accumulate(&mut self.atoms, (-self.shift, step), stored);
        }
        self.constant = 0.0;
        self.shift += 1;
        self
    }
}
