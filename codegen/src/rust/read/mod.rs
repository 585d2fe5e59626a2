//! The reader of emitted modules: recovers the expression tree from the Rust
//! text written by [`crate::rust::emit`].
//!
//! A committed controller file is the artefact people review and compile; the
//! reader closes the loop so tools can check it (`read_module(emit(t)) == t`),
//! diff it, or re-run it in the interpreter. It accepts exactly the subset the
//! emitter writes: the constants, the state struct, `new`/`reset`/`Default`,
//! the `sin` hook and a straight-line `step` body, one `let` per function
//! node, every value used once. Anything else is rejected with an error that
//! names the construct and its line. Straight-line code is flat, so reading
//! never recurses on the tree's depth.
//!
//! Three layers, one file each: `shape.rs` bounds the token stream before
//! syn (whose parser recurses) sees it, `items.rs` checks the top-level items
//! against the emitter's own tokens, and `step.rs` reads the body of `step`
//! into the tree; `syntax.rs` holds the small readers of syn nodes they
//! share. This room knows the emitter's output and the language; it knows
//! nothing of the JIT, the simplifier or the servo.

mod error;
mod items;
mod shape;
mod step;
mod syntax;

use proc_macro2::TokenStream;
use quote::ToTokens;

use crate::lang::tree::{Node, Tree};
use crate::rust::emit;
pub use error::ReadError;
use error::{syntax_error, unsupported};
use items::{ItemTokens, ItemsSeen, check_same};
use shape::check_shape;
use step::{read_step, take_step_body};
use syntax::{doc_text, line_of};

/// An emitted module read back.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadModule {
    /// The tree `step` evaluates.
    pub tree: Tree,
    /// `CONTROL_MIN`.
    pub control_min: f64,
    /// `CONTROL_MAX`.
    pub control_max: f64,
    /// The other `pub const …: f64` (what the controller was made for,
    /// e.g. its control period), by name, in the module's order.
    pub constants: Vec<(String, f64)>,
    /// The module's `//!` lines (provenance and documentation), one per line,
    /// without the leading space.
    pub provenance_text: String,
}

/// Reads an emitted module back into its tree and limits.
pub fn read_module(src: &str) -> Result<ReadModule, ReadError> {
    // The lexer and the token stream's drop are iterative; syn's parser
    // recurses, so the shape is bounded before it sees the tokens. The body
    // of `step` is parsed apart, a statement at a time (`step.rs`).
    let tokens: TokenStream = src
        .parse()
        .map_err(|e: proc_macro2::LexError| syntax_error(e.span(), e.to_string()))?;
    let (tokens, step_body) = take_step_body(tokens);
    check_shape(&tokens, 0)?;
    let file: syn::File =
        syn::parse2(tokens).map_err(|e: syn::Error| syntax_error(e.span(), e.to_string()))?;

    let mut provenance = Vec::new();
    for attr in &file.attrs {
        if let Some(text) = doc_text(attr) {
            provenance.push(text);
        } else if !attr.path().is_ident("allow") {
            return Err(unsupported(
                line_of(attr),
                format!("attribute `#![{}]`", attr.meta.to_token_stream()),
                "only `//!` docs and `#![allow(..)]` are emitted",
            ));
        }
    }

    let mut items = ItemsSeen::default();
    for item in &file.items {
        items.visit(item)?;
    }
    let end_line = src.lines().count().max(1);
    let step = items.step.ok_or_else(|| ReadError::Missing {
        line: items.inherent_impl_line.unwrap_or(end_line),
        what: "`pub fn step` in `impl Controller`".to_string(),
    })?;
    let tree = read_step(step, step_body)?;

    let slots = items.slots.ok_or_else(|| ReadError::Missing {
        line: end_line,
        what: "`pub struct Controller`".to_string(),
    })?;
    if slots.value != tree.delay_count() {
        return Err(ReadError::Delay {
            line: slots.line,
            detail: format!(
                "`z` has {} slot(s) but `step` has {} `U` node(s)",
                slots.value,
                tree.delay_count()
            ),
        });
    }
    // The two accessors are compared as one token sequence, in emitted order.
    let accessors = match (&items.delay_state, &items.previous_control) {
        (Some(first), Some(second)) => Some(ItemTokens {
            line: first.line,
            tokens: first
                .tokens
                .clone()
                .into_iter()
                .chain(second.tokens.clone())
                .collect(),
        }),
        _ => None,
    };
    for (what, found, expected) in [
        ("`pub const fn new`", &items.new, emit::new_fn(slots.value)),
        ("`pub fn reset`", &items.reset, emit::reset_fn()),
        (
            "`pub const fn delay_state` and `pub const fn previous_control`",
            &accessors,
            emit::accessors(),
        ),
        (
            "`impl Default for Controller`",
            &items.default_impl,
            emit::default_impl(),
        ),
    ] {
        let Some(item) = found else {
            return Err(ReadError::Missing {
                line: items.inherent_impl_line.unwrap_or(end_line),
                what: what.to_string(),
            });
        };
        check_same(item, expected, what)?;
    }
    let uses_sin = tree.nodes().iter().any(|n| matches!(n, Node::Sin));
    match (uses_sin, &items.sin_hook) {
        (false, Some(hook)) => {
            return Err(unsupported(
                hook.line,
                "function `sin`".to_string(),
                "the `sin` hook is emitted only when `step` calls `sin`",
            ));
        }
        (true, None) => {
            return Err(ReadError::Missing {
                line: end_line,
                what: "the `sin` hook (`fn sin`), which `step` calls".to_string(),
            });
        }
        (true, Some(hook)) => check_same(hook, emit::sin_hook(), "the `sin` hook")?,
        (false, None) => {}
    }
    let control_min = items.control_min.ok_or_else(|| ReadError::Missing {
        line: end_line,
        what: "`pub const CONTROL_MIN: f64`".to_string(),
    })?;
    let control_max = items.control_max.ok_or_else(|| ReadError::Missing {
        line: end_line,
        what: "`pub const CONTROL_MAX: f64`".to_string(),
    })?;
    Ok(ReadModule {
        tree,
        control_min: control_min.value,
        control_max: control_max.value,
        constants: items
            .constants
            .into_iter()
            .map(|(name, at)| (name, at.value))
            .collect(),
        provenance_text: provenance.join("\n"),
    })
}
