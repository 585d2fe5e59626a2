//! The token-shape guard: what keeps syn's recursive parser on a short leash.
//!
//! syn parses by recursive descent, so a hostile file (a million nested
//! brackets, a million unary minus signs) could overflow the stack before
//! any check of ours runs. The emitter writes a few nesting levels and short
//! statements, so the token stream is bounded here first, iteratively, and
//! anything beyond is rejected as outside the emitted subset.

use proc_macro2::{Delimiter, TokenStream, TokenTree};

use super::error::{ReadError, unsupported};

/// Deepest bracket nesting an emitted module may have (it has at most six).
const MAX_GROUP_DEPTH: usize = 16;
/// Most tokens between two `;` or `,` in one group, attributes not counted
/// (an emitted module has fewer than 60, whatever the tree's size).
const MAX_RUN_TOKENS: usize = 128;

/// Rejects token streams whose shape the emitter never writes and that
/// would make syn's recursive descent overflow the stack: groups nested more
/// than [`MAX_GROUP_DEPTH`] deep, or a run of more than [`MAX_RUN_TOKENS`]
/// tokens without `;` or `,` (such as a million unary minus signs). Bounded
/// depth times bounded run length bounds syn's recursion. Iterative.
/// `enclosing` is the number of bracket levels around `tokens` (0 for a
/// whole file).
pub(super) fn check_shape(tokens: &TokenStream, enclosing: usize) -> Result<(), ReadError> {
    let mut stack = vec![(tokens.clone().into_iter(), 0usize)];
    // `#` and `#!` open an attribute, parsed by syn in a loop: not counted.
    let mut in_attribute = false;
    while let Some((iter, run)) = stack.last_mut() {
        let Some(token) = iter.next() else {
            stack.pop();
            continue;
        };
        let line = token.span().start().line;
        let attribute = match &token {
            TokenTree::Punct(p) if matches!(p.as_char(), ';' | ',') => {
                *run = 0;
                in_attribute = false;
                continue;
            }
            TokenTree::Punct(p) if p.as_char() == '#' => true,
            TokenTree::Punct(p) if p.as_char() == '!' && in_attribute => true,
            TokenTree::Group(g) if g.delimiter() == Delimiter::Bracket && in_attribute => true,
            _ => false,
        };
        in_attribute = attribute && !matches!(token, TokenTree::Group(_));
        if !attribute {
            *run += 1;
            if *run > MAX_RUN_TOKENS {
                return Err(unsupported(
                    line,
                    format!("a run of more than {MAX_RUN_TOKENS} tokens without `;` or `,`"),
                    "emitted statements are short",
                ));
            }
        }
        if let TokenTree::Group(g) = token {
            if enclosing + stack.len() >= MAX_GROUP_DEPTH {
                return Err(unsupported(
                    line,
                    format!("nesting deeper than {MAX_GROUP_DEPTH} brackets"),
                    "emitted code is straight-line and nests only a few levels",
                ));
            }
            stack.push((g.stream().into_iter(), 0));
        }
    }
    Ok(())
}
