//! The Rust emitter: turns a controller tree into a standalone Rust module.
//!
//! A champion found by the GP is worth keeping as ordinary source code that
//! can be reviewed, committed and compiled into firmware without the rest of
//! servogp. The module emitted here depends on `core` only (plus a documented
//! `sin` hook when the tree uses `S`), and its `step` is straight-line code
//! with one `let` per function node in the reference interpreter's evaluation
//! order, so it computes bit-identical values and any tree size works without
//! nesting. The text goes `quote!` → `syn::File` → `prettyplease::unparse`,
//! so the output depends only on locked crate versions, never on rustfmt.
//! [`crate::rust::read`] reads such a module back into the tree.

use std::collections::HashMap;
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
    /// The emitter produced tokens that do not parse as a Rust file (a bug in
    /// the emitter, reported instead of panicking).
    #[error("internal emitter error: {0}")]
    Internal(String),
}

/// Emits the Rust module for `tree` (see the module docs for its shape).
pub fn emit(tree: &Tree, opts: &EmitOptions) -> Result<String, EmitError> {
    check_name(&opts.name)?;
    check_limits(opts.control_min, opts.control_max)?;

    let mut constants = ConstantTokens::default();
    let body = step_body(tree, &mut constants)?;
    let uses_sin = tree.nodes().iter().any(|n| matches!(n, Node::Sin));
    let slots = tree.delay_count();

    let inner_attrs = preamble(tree, opts, uses_sin)
        .into_iter()
        .map(|line| quote!(#![doc = #line]));
    let allows = lint_allows();
    let name = opts.name.as_str();
    let min = constants.get(opts.control_min)?;
    let max = constants.get(opts.control_max)?;
    let controller_struct = controller_struct(slots);
    let new_fn = new_fn(slots);
    let reset_fn = reset_fn();
    let accessors = accessors();
    let default_impl = default_impl();
    let sin_hook = if uses_sin { sin_hook() } else { quote!() };
    let step_fn = step_fn(tree, body);

    let tokens = quote! {
        #(#inner_attrs)*
        #allows

        /// The controller's name.
        pub const NAME: &str = #name;
        /// Lower limit of the applied control.
        pub const CONTROL_MIN: f64 = #min;
        /// Upper limit of the applied control.
        pub const CONTROL_MAX: f64 = #max;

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

/// Constant tokens, cached by bit pattern: GP trees repeat few constants, and
/// literals in exponent form go through `Literal::from_str`.
#[derive(Default)]
struct ConstantTokens {
    cache: HashMap<u64, TokenStream>,
}

impl ConstantTokens {
    fn get(&mut self, c: f64) -> Result<TokenStream, EmitError> {
        if let Some(tokens) = self.cache.get(&c.to_bits()) {
            return Ok(tokens.clone());
        }
        let tokens = constant_tokens(c)?;
        self.cache.insert(c.to_bits(), tokens.clone());
        Ok(tokens)
    }
}

/// An expression that evaluates to exactly `c`, sign bit and NaN payload
/// included: a float literal (negated when the sign bit is set, so `-0.0`
/// keeps its sign), `f64::INFINITY`/`f64::NEG_INFINITY`, or
/// `f64::from_bits(..)` for NaN.
pub(crate) fn constant_tokens(c: f64) -> Result<TokenStream, EmitError> {
    if c.is_nan() {
        let bits = parse_literal(&format!("0x{:016x}", c.to_bits()))?;
        return Ok(quote!(f64::from_bits(#bits)));
    }
    if c == f64::INFINITY {
        return Ok(quote!(f64::INFINITY));
    }
    if c == f64::NEG_INFINITY {
        return Ok(quote!(f64::NEG_INFINITY));
    }
    let magnitude = c.abs();
    // `Display` is the shortest text that parses back to the same value; past
    // these bounds it gets long, and the exponent form is also exact.
    let literal = if magnitude == 0.0 || (1e-5..1e16).contains(&magnitude) {
        Literal::f64_unsuffixed(magnitude)
    } else {
        parse_literal(&format!("{magnitude:e}"))?
    };
    Ok(if c.is_sign_negative() {
        quote!(-#literal)
    } else {
        quote!(#literal)
    })
}

fn parse_literal(text: &str) -> Result<Literal, EmitError> {
    Literal::from_str(text).map_err(|e| EmitError::Internal(format!("literal `{text}`: {e}")))
}

/// The statements of `step` that compute the tree's value, and the operand
/// holding the root's value.
struct StepBody {
    statements: Vec<TokenStream>,
    root: TokenStream,
}

/// One `let` per function node, in the interpreter's order ([`walk::try_fold`]:
/// the prefix array read backwards, children handed over first child first).
fn step_body(tree: &Tree, constants: &mut ConstantTokens) -> Result<StepBody, EmitError> {
    let mut slot = tree.delay_count();
    let mut statements = Vec::new();
    let root = walk::try_fold(tree.nodes(), |index, node, mut operands| {
        Ok(match node {
            Node::Const(c) => constants.get(c)?,
            Node::Input(signal) => {
                let variable = Ident::new(signal_variable(signal), Span::call_site());
                quote!(#variable)
            }
            function => {
                let name = format_ident!("{}_{}", temporary_prefix(function), index);
                let statement = match function {
                    Node::Add | Node::Sub | Node::Mul | Node::Div => {
                        let a = operands.child();
                        let b = operands.child();
                        let op = Binary::of(function).expect("a binary node");
                        let value = binary(op, &a, &b);
                        quote!(let #name = #value;)
                    }
                    Node::If => {
                        let a = operands.child();
                        let b = operands.child();
                        let c = operands.child();
                        let value = if_positive(&a, &b, &c);
                        quote!(let #name = #value;)
                    }
                    Node::Sin => {
                        let a = operands.child();
                        quote!(let #name = sin(#a);)
                    }
                    _ => {
                        // Node::Delay: slots are numbered in prefix order, so
                        // walking backwards hands them out from the top.
                        slot -= 1;
                        let a = operands.child();
                        let j = Literal::usize_unsuffixed(slot);
                        let comment = format!(" z^-1 (U node {index}): slot {slot}");
                        quote! {
                            #[comment = #comment]
                            let #name = self.z[#j];
                            self.z[#j] = #a;
                        }
                    }
                };
                statements.push(statement);
                quote!(#name)
            }
        })
    })?;
    Ok(StepBody { statements, root })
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

/// `pub fn step(..)`: the tree's statements, then the clamp.
fn step_fn(tree: &Tree, body: StepBody) -> TokenStream {
    let used = tree.signals_used();
    let parameters = STEP_PARAMETERS.map(|signal| parameter(signal, used.contains(&signal)));
    let c_alias = if used.contains(&Signal::C) {
        quote!(let c = self.c;)
    } else {
        quote!()
    };
    let StepBody { statements, root } = body;
    quote! {
        /// Runs one control cycle: evaluates the tree on the reference `r`,
        /// the position `p`, the velocity `v`, the acceleration `a` and the
        /// previous applied control `C`, clamps the result to
        /// `[CONTROL_MIN, CONTROL_MAX]`, remembers it as the next cycle's `C`
        /// and returns it. A NaN result stays NaN (`f64::clamp` passes NaN
        /// through); ±∞ become the limits.
        pub fn step(&mut self, #(#parameters: f64),*) -> f64 {
            #c_alias
            #(#statements)*
            #[comment = " clamp (a NaN stays NaN)"]
            let u = f64::clamp(#root, CONTROL_MIN, CONTROL_MAX);
            self.c = u;
            u
        }
    }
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
/// comparisons, constants close to π, ...).
fn lint_allows() -> TokenStream {
    quote! {
        #![allow(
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
    block("Expression (what `step` evaluates):", &expression);
    if let Some(original) = prov.original.as_deref()
        && original.trim() != expression
    {
        block("Original expression:", original);
    }
    if let Some(simplified) = prov.simplified.as_deref() {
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
