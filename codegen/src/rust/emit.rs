//! The Rust emitter: turns a controller tree into a standalone Rust module.
//!
//! A champion found by the GP is worth keeping as ordinary source code that
//! can be reviewed, committed and compiled into firmware without the rest of
//! servogp. The module emitted here depends on `core` only (plus a documented
//! `sin` hook when the tree uses `S`), and its `step` is straight-line code
//! with one `let` per function node in the reference interpreter's evaluation
//! order, so it computes bit-identical values and any tree size works without
//! nesting. The module goes `quote!` → `syn::File` → `prettyplease::unparse`,
//! so the output depends only on locked crate versions, never on rustfmt;
//! only the statements of `step` are written as text, in prettyplease's
//! layout, since a syn tree of a deep tree's statements would take kilobytes
//! per node (a million nodes took 5.6 GB). [`crate::rust::read`] reads such a
//! module back into the tree.

use std::fmt::{self, Write as _};
use std::str::FromStr;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::lang::ops::Binary;
use crate::lang::sexpr::{format_constant, print};
use crate::lang::tree::{Node, Signal, Tree};
use crate::lang::walk;

/// Where an emitted controller came from; every field is optional except the
/// tool, and absent fields are left out of the preamble.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Provenance {
    /// The configuration that produced it, e.g. `NA02`.
    pub configuration: Option<String>,
    /// The run's seed.
    pub seed: Option<u64>,
    /// The generation in which it was found.
    pub generation: Option<usize>,
    /// Its fitness J on the learning trajectory.
    pub j: Option<f64>,
    /// The original (unsimplified) expression as an s-expression.
    pub original: Option<String>,
    /// The simplified expression.
    pub simplified: Option<String>,
    /// The linear part written as a difference equation.
    pub linear: Option<String>,
    /// The tool and version that wrote the file, e.g. `servogp 0.1.0`.
    pub tool: String,
    /// What the controller was made for, as Markdown lines under a heading
    /// of their own (its control period, the units of its inputs and
    /// output, the plant and fitness it was tuned on): the caller's words,
    /// since this crate knows no servo. Empty: no such section.
    pub purpose: Vec<String>,
    /// Numbers of what it was made for, emitted as `pub const NAME: f64`
    /// after the control limits, so that code can use them.
    pub constants: Vec<NamedConstant>,
}

/// One `pub const NAME: f64 = value;` of [`Provenance::constants`].
#[derive(Clone, Debug, PartialEq)]
pub struct NamedConstant {
    /// An upper-case Rust identifier other than the module's own constants
    /// (`NAME`, `CONTROL_MIN`, `CONTROL_MAX`).
    pub name: String,
    /// Its doc comment, one line.
    pub doc: String,
    /// Its value (finite).
    pub value: f64,
}

/// The constants every emitted module has, which no [`NamedConstant`] may be called.
pub const OWN_CONSTANTS: [&str; 3] = ["NAME", "CONTROL_MIN", "CONTROL_MAX"];

/// Whether `name` may name a [`NamedConstant`]: `A`–`Z`, digits and `_`,
/// starting with a letter, and none of [`OWN_CONSTANTS`].
pub fn is_constant_name(name: &str) -> bool {
    name.starts_with(|c: char| c.is_ascii_uppercase())
        && name
            .chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
        && !OWN_CONSTANTS.contains(&name)
}

/// What to emit besides the tree itself.
#[derive(Clone, Debug, PartialEq)]
pub struct EmitOptions {
    /// The controller's name, e.g. `na02_seed1`: ASCII letters, digits and
    /// `_`, so that it can end a Rust identifier or a file name.
    pub name: String,
    /// Lower limit of the applied control (finite).
    pub control_min: f64,
    /// Upper limit of the applied control (finite, ≥ `control_min`).
    pub control_max: f64,
    /// Recorded in the preamble.
    pub provenance: Provenance,
}

/// Why a module could not be emitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmitError {
    /// The controller name is empty or has a character that cannot appear in
    /// a Rust identifier.
    #[error("invalid controller name {name:?}: {reason}")]
    InvalidName {
        /// The rejected name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A control limit is NaN or infinite.
    #[error("control limit {which} = {value} is not finite")]
    NonFiniteLimit {
        /// `CONTROL_MIN` or `CONTROL_MAX`.
        which: &'static str,
        /// The offending value.
        value: f64,
    },
    /// `control_min > control_max`: `f64::clamp` would panic.
    #[error("empty control range: CONTROL_MIN = {min} is greater than CONTROL_MAX = {max}")]
    EmptyRange {
        /// The lower limit.
        min: f64,
        /// The upper limit.
        max: f64,
    },
    /// A [`NamedConstant`] has a name that is not an upper-case identifier,
    /// is one of [`OWN_CONSTANTS`] or another constant's, or a value that
    /// is not finite.
    #[error("invalid constant `{name}`: {reason}")]
    InvalidConstant {
        /// The constant's name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The emitter produced tokens that do not parse as a Rust file (a bug in
    /// the emitter, reported instead of panicking).
    #[error("internal emitter error: {0}")]
    Internal(String),
}

/// Emits the Rust module for `tree` (see the module docs for its shape).
///
/// Everything but the statements of `step` goes `quote!` → `syn::File` →
/// `prettyplease`, with a marker where the statements belong; the
/// statements are written as text in prettyplease's layout (one statement
/// that would not fit a line goes through prettyplease alone), so memory is
/// a few bytes of output per node, whatever the tree's depth.
pub fn emit(tree: &Tree, opts: &EmitOptions) -> Result<String, EmitError> {
    let skeleton = module(tree, opts, &body_marker())?;
    let marker = format!("\n{STATEMENT_INDENT}{BODY_MARKER}!();\n");
    let (before, after) = skeleton
        .split_once(&marker)
        .ok_or_else(|| EmitError::Internal("the marker of the step body is missing".into()))?;
    let mut out = String::with_capacity(skeleton.len() + TEXT_BYTES_PER_NODE * tree.len());
    out.push_str(before);
    out.push('\n');
    step_statements(tree, |statement| write_statement(statement, &mut out))?;
    out.push_str(after);
    Ok(out)
}

/// The module with `body` in place of the statements of `step`.
fn module(tree: &Tree, opts: &EmitOptions, body: &TokenStream) -> Result<String, EmitError> {
    check_name(&opts.name)?;
    check_limits(opts.control_min, opts.control_max)?;
    let constants = constant_items(&opts.provenance.constants)?;

    let uses_sin = tree.nodes().iter().any(|n| matches!(n, Node::Sin));
    let slots = tree.delay_count();

    let inner_attrs = preamble(tree, opts, uses_sin)
        .into_iter()
        .map(|line| quote!(#![doc = #line]));
    let allows = lint_allows();
    let name = opts.name.as_str();
    let min = constant_tokens(opts.control_min)?;
    let max = constant_tokens(opts.control_max)?;
    let controller_struct = controller_struct(slots);
    let new_fn = new_fn(slots);
    let reset_fn = reset_fn();
    let accessors = accessors();
    let default_impl = default_impl();
    let sin_hook = if uses_sin { sin_hook() } else { quote!() };
    let step_fn = step_fn(tree, body)?;

    let tokens = quote! {
        #(#inner_attrs)*
        #allows

        /// The controller's name.
        pub const NAME: &str = #name;
        /// Lower limit of the applied control.
        pub const CONTROL_MIN: f64 = #min;
        /// Upper limit of the applied control.
        pub const CONTROL_MAX: f64 = #max;
        #(#constants)*

        #controller_struct

        impl Controller {
            #new_fn
            #reset_fn
            #accessors
            #step_fn
        }

        #default_impl

        #sin_hook
    };
    let file: syn::File =
        syn::parse2(tokens).map_err(|e| EmitError::Internal(format!("generated tokens: {e}")))?;
    Ok(separate_items(&prettyplease::unparse(&file)))
}

/// The items of `constants`, checked: distinct upper-case names, none of
/// the module's own, finite values.
fn constant_items(constants: &[NamedConstant]) -> Result<Vec<TokenStream>, EmitError> {
    let mut items = Vec::with_capacity(constants.len());
    for (i, c) in constants.iter().enumerate() {
        let invalid = |reason: &str| EmitError::InvalidConstant {
            name: c.name.clone(),
            reason: reason.to_string(),
        };
        if !is_constant_name(&c.name) {
            return Err(invalid(
                "a name is upper-case letters, digits and `_`, starting with a letter, \
                 and not NAME, CONTROL_MIN or CONTROL_MAX",
            ));
        }
        if constants[..i].iter().any(|other| other.name == c.name) {
            return Err(invalid("two constants have this name"));
        }
        if !c.value.is_finite() {
            return Err(invalid("its value is not finite"));
        }
        let name = Ident::new(&c.name, Span::call_site());
        let doc = doc_line(&c.doc);
        let value = constant_tokens(c.value)?;
        items.push(quote! {
            #[doc = #doc]
            pub const #name: f64 = #value;
        });
    }
    Ok(items)
}

/// Puts a blank line between top-level items and between methods, which
/// prettyplease does not do.
pub(crate) fn separate_items(text: &str) -> String {
    let indent = |line: &str| line.len() - line.trim_start().len();
    let mut out = String::with_capacity(text.len() + text.len() / 16);
    let mut previous: Option<&str> = None;
    for line in text.lines() {
        if let Some(prev) = previous {
            let prev_trimmed = prev.trim();
            let item_ended = indent(prev) <= 4
                && (prev_trimmed == "}"
                    || prev_trimmed == ")]"
                    || (indent(prev) == 0 && prev_trimmed.ends_with(';')));
            let preamble_ended = prev.starts_with("//!") && !line.starts_with("//!");
            let starts_item = !line.trim().is_empty()
                && indent(line) == indent(prev)
                && !line.trim_start().starts_with('}');
            if (item_ended || preamble_ended) && starts_item {
                out.push('\n');
            }
        }
        out.push_str(line);
        out.push('\n');
        previous = Some(line);
    }
    out
}

/// Rejects names that cannot end a Rust identifier.
pub(crate) fn check_name(name: &str) -> Result<(), EmitError> {
    let invalid = |reason: String| EmitError::InvalidName {
        name: name.to_string(),
        reason,
    };
    if name.is_empty() {
        return Err(invalid("the name is empty".to_string()));
    }
    if let Some((at, ch)) = name
        .char_indices()
        .find(|(_, ch)| !(ch.is_ascii_alphanumeric() || *ch == '_'))
    {
        return Err(invalid(format!(
            "character {ch:?} at byte {at} is not an ASCII letter, digit or `_`"
        )));
    }
    Ok(())
}

/// The limits must be finite and ordered, or `f64::clamp` panics.
pub(crate) fn check_limits(min: f64, max: f64) -> Result<(), EmitError> {
    if !min.is_finite() {
        return Err(EmitError::NonFiniteLimit {
            which: "CONTROL_MIN",
            value: min,
        });
    }
    if !max.is_finite() {
        return Err(EmitError::NonFiniteLimit {
            which: "CONTROL_MAX",
            value: max,
        });
    }
    if min > max {
        return Err(EmitError::EmptyRange { min, max });
    }
    Ok(())
}

/// The signals `step` takes as parameters, in [`Signal::ALL`] order: all
/// but `C`, which the controller keeps itself.
pub(crate) const STEP_PARAMETERS: [Signal; Signal::COUNT - 1] = {
    let mut parameters = [Signal::R; Signal::COUNT - 1];
    let mut next = 0;
    let mut i = 0;
    while i < Signal::COUNT {
        if !matches!(Signal::ALL[i], Signal::C) {
            parameters[next] = Signal::ALL[i];
            next += 1;
        }
        i += 1;
    }
    parameters
};

/// The name of the `step` parameter carrying `signal`, `_`-prefixed when the
/// tree does not read it (so the module compiles without warnings).
fn parameter(signal: Signal, used: bool) -> Ident {
    let base = signal_variable(signal);
    if used {
        Ident::new(base, Span::call_site())
    } else {
        format_ident!("_{}", base)
    }
}

/// The variable that holds a signal in `step`: the parameters `r p v a` and
/// the local `c` copied from `self.c`.
pub(crate) fn signal_variable(signal: Signal) -> &'static str {
    match signal {
        Signal::R => "r",
        Signal::C => "c",
        Signal::P => "p",
        Signal::V => "v",
        Signal::A => "a",
    }
}

/// The prefix of the temporary holding a function node's value.
fn temporary_prefix(node: Node) -> &'static str {
    match node {
        Node::Add => "add",
        Node::Sub => "sub",
        Node::Mul => "mul",
        Node::Div => "div",
        Node::If => "if",
        Node::Sin => "sin",
        Node::Delay => "delay",
        Node::Const(_) | Node::Input(_) => "leaf",
    }
}

/// An expression that evaluates to exactly `c`, sign bit and NaN payload
/// included: a float literal (negated when the sign bit is set, so `-0.0`
/// keeps its sign), `f64::INFINITY`/`f64::NEG_INFINITY`, or
/// `f64::from_bits(..)` for NaN.
pub(crate) fn constant_tokens(c: f64) -> Result<TokenStream, EmitError> {
    let text = ConstantText(c).to_string();
    TokenStream::from_str(&text).map_err(|e| EmitError::Internal(format!("constant `{text}`: {e}")))
}

/// The text of [`constant_tokens`], as prettyplease prints them.
struct ConstantText(f64);

impl fmt::Display for ConstantText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.0;
        if c.is_nan() {
            return write!(f, "f64::from_bits(0x{:016x})", c.to_bits());
        }
        if c.is_infinite() {
            return f.write_str(if c > 0.0 {
                "f64::INFINITY"
            } else {
                "f64::NEG_INFINITY"
            });
        }
        let sign = if c.is_sign_negative() { "-" } else { "" };
        let magnitude = c.abs();
        // `Display` is the shortest text that parses back to the same value; past
        // these bounds it gets long, and the exponent form is also exact.
        if magnitude == 0.0 || (1e-5..1e16).contains(&magnitude) {
            // With `.0` when it has no point, as `Literal::f64_unsuffixed` writes it.
            let digits = magnitude.to_string();
            let point = if digits.contains('.') { "" } else { ".0" };
            write!(f, "{sign}{digits}{point}")
        } else {
            write!(f, "{sign}{magnitude:e}")
        }
    }
}

/// The name of the statement macro that stands for the statements of `step`
/// in the module handed to prettyplease (see [`emit`]).
const BODY_MARKER: &str = "__servogp_step_body";

/// The indentation of a statement of `step` (in `impl Controller`, in `fn step`).
const STATEMENT_INDENT: &str = "        ";

/// The longest line, indentation included, that a statement of `step` is
/// written as text in; a longer one goes through prettyplease (whose margin
/// is 89 columns) alone. Short of the margin, so that a line written as text
/// is always one that prettyplease would leave on one line too.
const MAX_TEXT_LINE: usize = 80;

/// A guess of the bytes of `step` per node, to reserve the output once.
const TEXT_BYTES_PER_NODE: usize = 40;

fn body_marker() -> TokenStream {
    let marker = Ident::new(BODY_MARKER, Span::call_site());
    quote!(#marker!();)
}

/// An operand of a statement: a leaf, written in place, or the temporary
/// holding an earlier function node's value.
#[derive(Clone, Copy, Debug)]
enum Operand {
    Const(f64),
    Signal(Signal),
    Temporary { node: Node, index: usize },
}

impl Operand {
    /// The operand of node `index`, `node`.
    fn of(index: usize, node: Node) -> Operand {
        match node {
            Node::Const(c) => Operand::Const(c),
            Node::Input(signal) => Operand::Signal(signal),
            function => Operand::Temporary {
                node: function,
                index,
            },
        }
    }

    fn tokens(self) -> Result<TokenStream, EmitError> {
        Ok(match self {
            Operand::Const(c) => constant_tokens(c)?,
            Operand::Signal(signal) => {
                let variable = Ident::new(signal_variable(signal), Span::call_site());
                quote!(#variable)
            }
            Operand::Temporary { node, index } => {
                let name = format_ident!("{}_{}", temporary_prefix(node), index);
                quote!(#name)
            }
        })
    }
}

/// The operand as prettyplease prints its tokens.
impl fmt::Display for Operand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Operand::Const(c) => ConstantText(c).fmt(f),
            Operand::Signal(signal) => f.write_str(signal_variable(signal)),
            Operand::Temporary { node, index } => write!(f, "{}_{index}", temporary_prefix(node)),
        }
    }
}

/// One statement of `step`: the `let` of function node `index` (for a
/// delay, its read and write of slot `slot`).
#[derive(Clone, Copy, Debug)]
struct Statement {
    index: usize,
    node: Node,
    /// The children's operands, first child first; `node.arity()` of them are used.
    operands: [Operand; 3],
    slot: usize,
}

/// Hands `statement` every statement of `step` that computes the tree's
/// value, one per function node in the interpreter's order
/// ([`walk::try_fold`]: the prefix array read backwards, children handed
/// over first child first).
fn step_statements(
    tree: &Tree,
    mut statement: impl FnMut(&Statement) -> Result<(), EmitError>,
) -> Result<(), EmitError> {
    let mut slot = tree.delay_count();
    walk::try_fold(tree.nodes(), |index, node, mut children| {
        if node.arity() == 0 {
            return Ok(Operand::of(index, node));
        }
        let mut operands = [Operand::Const(0.0); 3];
        for operand in operands.iter_mut().take(node.arity()) {
            *operand = children.child();
        }
        if matches!(node, Node::Delay) {
            // Slots are numbered in prefix order, so walking backwards hands
            // them out from the top.
            slot -= 1;
        }
        statement(&Statement {
            index,
            node,
            operands,
            slot,
        })?;
        Ok(Operand::of(index, node))
    })?;
    Ok(())
}

/// Writes `statement` as prettyplease lays it out: as text when every line
/// is at most [`MAX_TEXT_LINE`] long, else through prettyplease itself.
fn write_statement(statement: &Statement, out: &mut String) -> Result<(), EmitError> {
    let start = out.len();
    statement.write_text(out);
    if out[start..].lines().any(|line| line.len() > MAX_TEXT_LINE) {
        out.truncate(start);
        out.push_str(&unparse_statement(&statement.tokens()?)?);
    }
    Ok(())
}

/// The lines prettyplease writes for statement tokens `tokens` in the body
/// of `step`.
fn unparse_statement(tokens: &TokenStream) -> Result<String, EmitError> {
    let wrapped = quote!(impl Controller { fn step() { #tokens } });
    let file: syn::File = syn::parse2(wrapped)
        .map_err(|e| EmitError::Internal(format!("generated statement: {e}")))?;
    let text = prettyplease::unparse(&file);
    // `impl Controller {`, `    fn step() {`, the statement, `    }`, `}`.
    let lines: Vec<&str> = text.lines().collect();
    let statement = lines
        .get(2..lines.len().saturating_sub(2))
        .filter(|lines| !lines.is_empty())
        .ok_or_else(|| EmitError::Internal(format!("unexpected layout: {text}")))?;
    Ok(statement.iter().map(|line| format!("{line}\n")).collect())
}

impl Statement {
    fn operand(&self, i: usize) -> Operand {
        self.operands[i]
    }

    fn name(&self) -> Operand {
        Operand::of(self.index, self.node)
    }

    /// The statement as text, each line indented and ended.
    fn write_text(&self, out: &mut String) {
        let indent = STATEMENT_INDENT;
        let (index, slot, name) = (self.index, self.slot, self.name());
        let (a, b, c) = (self.operand(0), self.operand(1), self.operand(2));
        let _ = match (self.node, Binary::of(self.node)) {
            (Node::Delay, _) => writeln!(
                out,
                "{indent}// z^-1 (U node {index}): slot {slot}\n\
                 {indent}let {name} = self.z[{slot}];\n\
                 {indent}self.z[{slot}] = {a};"
            ),
            (Node::If, _) => writeln!(
                out,
                "{indent}let {name} = if {a} > 0.0 {{ {b} }} else {{ {c} }};"
            ),
            (Node::Sin, _) => writeln!(out, "{indent}let {name} = sin({a});"),
            (_, Some(Binary::Div)) => writeln!(
                out,
                "{indent}let {name} = if {b} == 0.0 {{ 0.0 }} else {{ {a} / {b} }};"
            ),
            (_, Some(op)) => {
                let op = match op {
                    Binary::Add => "+",
                    Binary::Sub => "-",
                    _ => "*",
                };
                writeln!(out, "{indent}let {name} = {a} {op} {b};")
            }
            (_, None) => unreachable!("every function node has a statement"),
        };
    }

    /// The statement as tokens.
    fn tokens(&self) -> Result<TokenStream, EmitError> {
        let name = self.name().tokens()?;
        let mut operands = Vec::with_capacity(self.node.arity());
        for i in 0..self.node.arity() {
            operands.push(self.operand(i).tokens()?);
        }
        Ok(match (self.node, operands.as_slice()) {
            (Node::Delay, [a]) => {
                let j = Literal::usize_unsuffixed(self.slot);
                let comment = format!(" z^-1 (U node {}): slot {}", self.index, self.slot);
                quote! {
                    #[comment = #comment]
                    let #name = self.z[#j];
                    self.z[#j] = #a;
                }
            }
            (Node::If, [a, b, c]) => {
                let value = if_positive(a, b, c);
                quote!(let #name = #value;)
            }
            (Node::Sin, [a]) => quote!(let #name = sin(#a);),
            (function, [a, b]) => {
                let op = Binary::of(function).expect("a binary node");
                let value = binary(op, a, b);
                quote!(let #name = #value;)
            }
            _ => unreachable!("a function node has its arity's operands"),
        })
    }
}

/// `a op b` in Rust ([`Binary::apply`]): the operator itself, or the
/// protected division.
fn binary(op: Binary, a: &TokenStream, b: &TokenStream) -> TokenStream {
    match op {
        Binary::Add => quote!(#a + #b),
        Binary::Sub => quote!(#a - #b),
        Binary::Mul => quote!(#a * #b),
        Binary::Div => protected_division(a, b),
    }
}

/// [`ops::div`](crate::lang::ops::div) in Rust (the reader accepts exactly
/// this form).
fn protected_division(a: &TokenStream, b: &TokenStream) -> TokenStream {
    quote!(if #b == 0.0 { 0.0 } else { #a / #b })
}

/// [`ops::if_positive`](crate::lang::ops::if_positive) in Rust (the reader
/// accepts exactly this form).
fn if_positive(a: &TokenStream, b: &TokenStream, c: &TokenStream) -> TokenStream {
    quote!(if #a > 0.0 { #b } else { #c })
}

/// `pub fn step(..)`: `body`, the statements that compute the tree's value,
/// then the clamp of the root's value.
fn step_fn(tree: &Tree, body: &TokenStream) -> Result<TokenStream, EmitError> {
    let used = tree.signals_used();
    let parameters = STEP_PARAMETERS.map(|signal| parameter(signal, used.contains(&signal)));
    let c_alias = if used.contains(&Signal::C) {
        quote!(let c = self.c;)
    } else {
        quote!()
    };
    let root = Operand::of(0, tree.nodes()[0]).tokens()?;
    Ok(quote! {
        /// Runs one control cycle: evaluates the tree on the reference `r`,
        /// the position `p`, the velocity `v`, the acceleration `a` and the
        /// previous applied control `C`, clamps the result to
        /// `[CONTROL_MIN, CONTROL_MAX]`, remembers it as the next cycle's `C`
        /// and returns it. A NaN result stays NaN (`f64::clamp` passes NaN
        /// through); ±∞ become the limits.
        pub fn step(&mut self, #(#parameters: f64),*) -> f64 {
            #c_alias
            #body
            #[comment = " clamp (a NaN stays NaN)"]
            let u = f64::clamp(#root, CONTROL_MIN, CONTROL_MAX);
            self.c = u;
            u
        }
    })
}

/// The state struct: one delay slot per `U` node and the applied control.
pub(crate) fn controller_struct(slots: usize) -> TokenStream {
    let n = Literal::usize_unsuffixed(slots);
    quote! {
        /// The controller's state between control cycles.
        #[derive(Clone, Debug)]
        pub struct Controller {
            /// Delay state: slot `j` holds the last input of the `j`-th `U`
            /// node in prefix order of the tree.
            z: [f64; #n],
            /// The control applied in the previous cycle (the signal `C`).
            c: f64,
        }
    }
}

/// `Controller::new`, a `const fn`.
pub(crate) fn new_fn(slots: usize) -> TokenStream {
    let n = Literal::usize_unsuffixed(slots);
    quote! {
        /// A controller before its first cycle: delays and `C` are zero.
        pub const fn new() -> Self {
            Controller { z: [0.0; #n], c: 0.0 }
        }
    }
}

/// `Controller::reset`.
pub(crate) fn reset_fn() -> TokenStream {
    quote! {
        /// Returns to the state before the first cycle.
        pub fn reset(&mut self) {
            *self = Self::new();
        }
    }
}

/// Read access to the state, for tests and debugging.
pub(crate) fn accessors() -> TokenStream {
    quote! {
        /// The delay state: slot `j` holds the last input of the `j`-th `U`
        /// node in prefix order (the interpreter's numbering).
        pub const fn delay_state(&self) -> &[f64] {
            &self.z
        }

        /// The control returned by the last `step`: the next cycle's `C`.
        pub const fn previous_control(&self) -> f64 {
            self.c
        }
    }
}

/// `impl Default`, same as `new`.
pub(crate) fn default_impl() -> TokenStream {
    quote! {
        impl Default for Controller {
            fn default() -> Self {
                Self::new()
            }
        }
    }
}

/// The `sin` hook: the `libm` crate's sine, which servogp uses everywhere.
pub(crate) fn sin_hook() -> TokenStream {
    quote! {
        /// `S(x)`: `libm::sin`, the sine of servogp's interpreter, so the
        /// results are bit-identical to it on every platform.
        #[inline]
        fn sin(x: f64) -> f64 {
            libm::sin(x)
        }
    }
}

/// Lints that generated arithmetic trips on purpose (`R - R`, exact float
/// comparisons, constants close to π, ...), and `dead_code`: a crate that
/// includes the module privately and calls only `new` and `step` would
/// otherwise be warned of `NAME`, the constants and the accessors.
fn lint_allows() -> TokenStream {
    quote! {
        #![allow(
            dead_code,
            clippy::approx_constant,
            clippy::eq_op,
            clippy::erasing_op,
            clippy::excessive_precision,
            clippy::float_cmp,
            clippy::identity_op,
            clippy::if_same_then_else,
            clippy::neg_multiply,
            clippy::unreadable_literal,
            clippy::zero_divided_by_zero
        )]
    }
}

/// The `//!` lines: what the file is, where it came from, what `step` means.
fn preamble(tree: &Tree, opts: &EmitOptions, uses_sin: bool) -> Vec<String> {
    let prov = &opts.provenance;
    let mut lines: Vec<String> = Vec::new();
    let mut push = |text: &str| lines.push(doc_line(text));
    push("Generated by servogp — do not edit.");
    push("");
    push(&format!(
        "Controller `{}`, written by {} from the expression below; regenerate it instead of editing it.",
        opts.name,
        if prov.tool.is_empty() {
            "servogp"
        } else {
            &prov.tool
        }
    ));
    if !prov.purpose.is_empty() {
        push("");
        push("# What it was made for");
        push("");
        for line in &prov.purpose {
            push(line);
        }
    }
    let facts: Vec<String> = [
        prov.configuration
            .as_ref()
            .map(|c| format!("- configuration: {c}")),
        prov.seed.map(|s| format!("- seed: {s}")),
        prov.generation.map(|g| format!("- generation: {g}")),
        prov.j.map(|j| format!("- J: {}", format_fitness(j))),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !facts.is_empty() {
        push("");
        push("# Where it came from");
        push("");
        for fact in &facts {
            push(fact);
        }
    }
    let expression = print(tree);
    let mut block = |title: &str, text: &str| {
        push("");
        push(title);
        push("");
        push("```text");
        for line in text.lines() {
            push(line);
        }
        push("```");
    };
    // Each expression once: what `step` evaluates is the simplified form,
    // and the others are written out only where they differ from it.
    block("Expression (what `step` evaluates):", &expression);
    if let Some(original) = prov.original.as_deref()
        && original.trim() != expression
    {
        block("Original expression (before simplification):", original);
    }
    if let Some(simplified) = prov.simplified.as_deref()
        && simplified.trim() != expression
    {
        block("Simplified:", simplified);
    }
    if let Some(linear) = prov.linear.as_deref() {
        block("Linear part, as a difference equation:", linear);
    }
    let mut push = |text: &str| lines.push(doc_line(text));
    push("");
    push("# Semantics");
    push("");
    push("`Controller::step` evaluates the tree once per control cycle, with `C` the");
    push("control it returned in the previous cycle (0 after `new` and `reset`), clamps");
    push("the value to `[CONTROL_MIN, CONTROL_MAX]` and returns it. A NaN value passes");
    push("through the clamp as NaN (`f64::clamp` keeps NaN), as in the simulator, which");
    push("scores such a run as invalid; ±∞ become the limits. Evaluation is strict and");
    push("straight-line: one `let` per node in the order of the reference interpreter");
    push("(`codegen::interp::Interpreter`), protected division (0 when the divisor is 0),");
    push("both branches of `I` computed, and delay slot `j` belonging to the `j`-th `U`");
    push("node in prefix order; the results are bit-identical to the interpreter's.");
    push("`dead_code` is allowed, so a crate that calls only `new` and `step` is not");
    push("warned of the constants and the accessors it leaves unused.");
    push("");
    if uses_sin {
        push("# `sin`");
        push("");
        push("The tree uses `S`: `sin` is `libm::sin`, the pure-Rust sine servogp uses in");
        push("every back end, so the including crate needs the `libm` crate (version 0.2,");
        push("which also works in `#![no_std]` crates). std's `f64::sin` would not do: its");
        push("last bit depends on the platform's libm, and a controller's J can depend on it.");
    } else {
        push("The module uses only `core`, so it also builds in `#![no_std]` crates.");
    }
    lines
}

/// J in the shortest exact form, exponent notation for small values.
pub(crate) fn format_fitness(j: f64) -> String {
    if j.is_finite() && j != 0.0 && j.abs() < 1e-3 {
        format!("{j:e}")
    } else {
        format_constant(j)
    }
}

/// One `//!` line: a leading space, control characters escaped (a bare CR is
/// not allowed in a doc comment).
pub(crate) fn doc_line(text: &str) -> String {
    let mut line = String::with_capacity(text.len() + 1);
    if !text.is_empty() {
        line.push(' ');
    }
    for ch in text.chars() {
        if ch.is_control() && ch != '\t' {
            line.extend(ch.escape_default());
        } else {
            line.push(ch);
        }
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(name: &str, min: f64, max: f64) -> EmitOptions {
        EmitOptions {
            name: name.to_string(),
            control_min: min,
            control_max: max,
            provenance: Provenance::default(),
        }
    }

    #[test]
    fn bad_names_and_limits_are_errors() {
        let tree = crate::lang::sexpr::parse("R").unwrap();
        assert!(matches!(
            emit(&tree, &options("", -1.0, 1.0)),
            Err(EmitError::InvalidName { .. })
        ));
        let err = emit(&tree, &options("na-02", -1.0, 1.0)).unwrap_err();
        assert!(err.to_string().contains("'-'"), "{err}");
        assert!(matches!(
            emit(&tree, &options("x", f64::NAN, 1.0)),
            Err(EmitError::NonFiniteLimit {
                which: "CONTROL_MIN",
                ..
            })
        ));
        assert!(matches!(
            emit(&tree, &options("x", -1.0, f64::INFINITY)),
            Err(EmitError::NonFiniteLimit {
                which: "CONTROL_MAX",
                ..
            })
        ));
        assert!(matches!(
            emit(&tree, &options("x", 1.0, -1.0)),
            Err(EmitError::EmptyRange { .. })
        ));
    }

    /// Operands of every kind, of every printed form of a constant, short
    /// and long.
    fn sample_operands() -> Vec<Operand> {
        let mut operands = vec![
            Operand::Signal(Signal::R),
            Operand::Signal(Signal::C),
            Operand::Temporary {
                node: Node::Add,
                index: 3,
            },
            Operand::Temporary {
                node: Node::Delay,
                index: 123_456_789,
            },
        ];
        operands.extend(
            [
                0.0,
                -0.0,
                1.0,
                27.0,
                -0.1,
                123_456.789,
                1e-5,
                9.999_999_999_999_999e-6,
                9_999_999_999_999_998.0,
                1e16,
                -2.225_073_858_507_201_4e-308,
                5e-324,
                f64::MAX,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                f64::from_bits(0xfff8_0000_0000_0001),
            ]
            .map(Operand::Const),
        );
        operands
    }

    #[test]
    fn statements_written_as_text_are_what_prettyplease_writes() {
        let operands = sample_operands();
        let (mut as_text, mut through_prettyplease) = (0, 0);
        for node in Node::FUNCTIONS {
            for (i, &a) in operands.iter().enumerate() {
                for (j, &b) in operands.iter().enumerate() {
                    let c = operands[(i + 2 * j) % operands.len()];
                    for (index, slot) in [(0, 0), (17, 4), (9_876_543_210, 1_234_567_890)] {
                        let statement = Statement {
                            index,
                            node,
                            operands: [a, b, c],
                            slot,
                        };
                        let pretty = unparse_statement(&statement.tokens().unwrap()).unwrap();
                        let mut text = String::new();
                        statement.write_text(&mut text);
                        if text.lines().all(|line| line.len() <= MAX_TEXT_LINE) {
                            assert_eq!(text, pretty, "{statement:?}");
                            as_text += 1;
                        } else {
                            through_prettyplease += 1;
                        }
                        let mut written = String::new();
                        write_statement(&statement, &mut written).unwrap();
                        assert_eq!(written, pretty, "{statement:?}");
                    }
                }
            }
        }
        assert!(
            as_text > 1000 && through_prettyplease > 1000,
            "{as_text} {through_prettyplease}"
        );
    }

    /// A tree of about `size` nodes of every kind, its constants drawn from
    /// [`sample_operands`], from a fixed linear congruential sequence.
    fn sample_tree(size: usize, seed: u64) -> Tree {
        let constants: Vec<f64> = sample_operands()
            .into_iter()
            .filter_map(|o| match o {
                Operand::Const(c) => Some(c),
                _ => None,
            })
            .collect();
        let mut state = seed;
        let mut next = |n: usize| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as usize % n
        };
        let mut nodes = Vec::new();
        let mut open = 1;
        while open > 0 {
            let node = if nodes.len() + open < size {
                Node::FUNCTIONS[next(Node::FUNCTIONS.len())]
            } else if next(2) == 0 {
                Node::Input(Signal::ALL[next(Signal::COUNT)])
            } else {
                Node::Const(constants[next(constants.len())])
            };
            open = open + node.arity() - 1;
            nodes.push(node);
        }
        Tree::from_prefix(nodes).unwrap()
    }

    #[test]
    fn modules_are_what_prettyplease_writes_for_the_whole_step() {
        let opts = options("sample", -10.0, 10.0);
        for (size, seed) in [(1, 1), (2, 2), (40, 3), (300, 4), (300, 5)] {
            let tree = sample_tree(size, seed);
            let mut body = TokenStream::new();
            step_statements(&tree, |statement| {
                body.extend(statement.tokens()?);
                Ok(())
            })
            .unwrap();
            let whole = module(&tree, &opts, &body).unwrap();
            assert_eq!(emit(&tree, &opts).unwrap(), whole, "{tree}");
        }
    }

    #[test]
    fn constants_print_exactly() {
        let text = |c: f64| constant_tokens(c).unwrap().to_string();
        assert_eq!(text(27.0), "27.0");
        assert_eq!(text(-0.0), "- 0.0");
        assert_eq!(text(0.1), "0.1");
        assert_eq!(text(1e300), "1e300");
        assert_eq!(text(-5e-324), "- 5e-324");
        assert_eq!(text(f64::NEG_INFINITY), "f64 :: NEG_INFINITY");
        assert_eq!(
            text(f64::from_bits(0xfff8_0000_0000_0001)),
            "f64 :: from_bits (0xfff8000000000001)"
        );
    }
}
