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

use std::collections::HashMap;

use proc_macro2::{Delimiter, TokenStream, TokenTree};
use quote::{ToTokens, quote};
use syn::spanned::Spanned;
use syn::{BinOp, Expr, FnArg, ImplItem, Item, Lit, Pat, Stmt, UnOp};

use crate::lang::tree::{Node, Signal, Tree};
use crate::rust::emit;

/// An emitted module read back.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadModule {
    /// The tree `step` evaluates.
    pub tree: Tree,
    /// `CONTROL_MIN`.
    pub control_min: f64,
    /// `CONTROL_MAX`.
    pub control_max: f64,
    /// The module's `//!` lines (provenance and documentation), one per line,
    /// without the leading space.
    pub provenance_text: String,
}

/// Why a text is not an emitted module.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReadError {
    /// The text is not valid Rust.
    #[error("line {line}, column {column}: not valid Rust: {message}")]
    Syntax {
        line: usize,
        column: usize,
        message: String,
    },
    /// A construct the emitter never writes (a loop, another operator, a call
    /// to anything but `sin`, an extra item, an attribute, ...).
    #[error("line {line}: {construct} is outside the emitted subset: {detail}")]
    Unsupported {
        line: usize,
        construct: String,
        detail: String,
    },
    /// A required item or statement is absent.
    #[error("line {line}: missing {what}")]
    Missing { line: usize, what: String },
    /// An item or statement that must appear once appears again.
    #[error("line {line}: {what} appears again (first at line {first_line})")]
    Duplicate {
        line: usize,
        first_line: usize,
        what: String,
    },
    /// A name that is neither a parameter, `self.c`'s copy nor an earlier `let`.
    #[error("line {line}: unknown identifier `{name}`")]
    UnknownIdentifier { line: usize, name: String },
    /// A `let` that rebinds a name already in use (shadowing breaks the
    /// one-name-per-value form).
    #[error("line {line}: `let {name}` shadows the `{name}` defined at line {first_line}")]
    Shadowing {
        line: usize,
        first_line: usize,
        name: String,
    },
    /// A value used as an operand twice: the code is a DAG, not a tree.
    #[error(
        "line {line}: `{name}` is used a second time (first at line {first_line}); each value feeds exactly one node"
    )]
    ReusedValue {
        line: usize,
        first_line: usize,
        name: String,
    },
    /// A value computed but never used: not part of any tree.
    #[error("line {line}: `{name}` is never used")]
    UnusedValue { line: usize, name: String },
    /// `sin` or `f64::clamp` called with the wrong number of arguments.
    #[error("line {line}: `{function}` takes {expected} argument(s), found {found}")]
    Arity {
        line: usize,
        function: String,
        expected: usize,
        found: usize,
    },
    /// The delay state is inconsistent: a read without its write, slots out
    /// of prefix order, or a state array of the wrong length.
    #[error("line {line}: delay state: {detail}")]
    Delay { line: usize, detail: String },
}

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
fn check_shape(tokens: &TokenStream) -> Result<(), ReadError> {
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
            if stack.len() >= MAX_GROUP_DEPTH {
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

/// Reads an emitted module back into its tree and limits.
pub fn read_module(src: &str) -> Result<ReadModule, ReadError> {
    let syntax = |span: proc_macro2::Span, message: String| {
        let start = span.start();
        ReadError::Syntax {
            line: start.line,
            column: start.column + 1,
            message,
        }
    };
    // The lexer and the token stream's drop are iterative; syn's parser
    // recurses, so the shape is bounded before it sees the tokens.
    let tokens: TokenStream = src
        .parse()
        .map_err(|e: proc_macro2::LexError| syntax(e.span(), e.to_string()))?;
    check_shape(&tokens)?;
    let file: syn::File =
        syn::parse2(tokens).map_err(|e: syn::Error| syntax(e.span(), e.to_string()))?;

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
    let tree = read_step(step)?;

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
        provenance_text: provenance.join("\n"),
    })
}

fn unsupported(line: usize, construct: String, detail: &str) -> ReadError {
    ReadError::Unsupported {
        line,
        construct,
        detail: detail.to_string(),
    }
}

/// The first line of a syntax node. `Spanned::span` converts the node to
/// tokens, so big nodes use a keyword's span instead (see [`item_line`]).
fn line_of<T: Spanned>(node: &T) -> usize {
    node.span().start().line
}

/// The line of an item's keyword, without converting the item to tokens
/// (the `impl` holding a 10^5-statement `step` would be copied).
fn item_line(item: &Item) -> usize {
    match item {
        Item::Const(c) => c.const_token.span.start().line,
        Item::Struct(s) => s.struct_token.span.start().line,
        Item::Impl(i) => i.impl_token.span.start().line,
        Item::Fn(f) => f.sig.fn_token.span.start().line,
        other => line_of(other),
    }
}

/// The line of a statement of `step`, cheaply for the common ones.
fn stmt_line(stmt: &Stmt) -> usize {
    match stmt {
        Stmt::Local(local) => local.let_token.span.start().line,
        Stmt::Expr(Expr::Assign(assign), _) => assign.eq_token.spans[0].start().line,
        other => line_of(other),
    }
}

/// The text of a `//!` or `///` line, without its leading space.
fn doc_text(attr: &syn::Attribute) -> Option<String> {
    if !attr.path().is_ident("doc") {
        return None;
    }
    let syn::Meta::NameValue(meta) = &attr.meta else {
        return None;
    };
    let Expr::Lit(syn::ExprLit {
        lit: Lit::Str(text),
        ..
    }) = &meta.value
    else {
        return None;
    };
    let text = text.value();
    Some(text.strip_prefix(' ').unwrap_or(&text).to_string())
}

/// A value found at a line.
#[derive(Clone, Copy, Debug)]
struct AtLine<T> {
    value: T,
    line: usize,
}

/// Tokens of an item (or impl member) to compare with the emitter's.
#[derive(Clone, Debug)]
struct ItemTokens {
    line: usize,
    tokens: TokenStream,
}

/// The top-level items, each checked to appear once.
#[derive(Default)]
struct ItemsSeen<'f> {
    name: Option<usize>,
    control_min: Option<AtLine<f64>>,
    control_max: Option<AtLine<f64>>,
    slots: Option<AtLine<usize>>,
    inherent_impl_line: Option<usize>,
    new: Option<ItemTokens>,
    reset: Option<ItemTokens>,
    delay_state: Option<ItemTokens>,
    previous_control: Option<ItemTokens>,
    step: Option<&'f syn::ImplItemFn>,
    step_line: Option<usize>,
    default_impl: Option<ItemTokens>,
    sin_hook: Option<ItemTokens>,
}

/// Fails if `first_line` is already set, else records `line`.
fn once(first_line: Option<usize>, line: usize, what: &str) -> Result<(), ReadError> {
    match first_line {
        Some(first_line) => Err(ReadError::Duplicate {
            line,
            first_line,
            what: what.to_string(),
        }),
        None => Ok(()),
    }
}

impl<'f> ItemsSeen<'f> {
    fn visit(&mut self, item: &'f Item) -> Result<(), ReadError> {
        let line = item_line(item);
        match item {
            Item::Const(c) => {
                let name = c.ident.to_string();
                let ty = c.ty.to_token_stream().to_string();
                let public = matches!(c.vis, syn::Visibility::Public(_));
                match name.as_str() {
                    "NAME" if public && ty == "& str" => {
                        once(self.name, line, "`NAME`")?;
                        if !matches!(
                            &*c.expr,
                            Expr::Lit(syn::ExprLit {
                                lit: Lit::Str(_),
                                ..
                            })
                        ) {
                            return Err(unsupported(
                                line,
                                "the value of `NAME`".to_string(),
                                "it is a string literal",
                            ));
                        }
                        self.name = Some(line);
                    }
                    "CONTROL_MIN" | "CONTROL_MAX" if public && ty == "f64" => {
                        let slot = if name == "CONTROL_MIN" {
                            &mut self.control_min
                        } else {
                            &mut self.control_max
                        };
                        once(slot.map(|s| s.line), line, &format!("`{name}`"))?;
                        let value = constant_value(&c.expr, line)?;
                        if !value.is_finite() {
                            return Err(unsupported(
                                line,
                                format!("`{name}` = {value}"),
                                "the control limits are finite",
                            ));
                        }
                        *slot = Some(AtLine { value, line });
                    }
                    _ => {
                        return Err(unsupported(
                            line,
                            format!("constant `{name}: {ty}`"),
                            "the emitted constants are `pub NAME: &str` and `pub CONTROL_MIN`/`CONTROL_MAX: f64`",
                        ));
                    }
                }
            }
            Item::Struct(s) if s.ident == "Controller" => {
                once(self.slots.map(|s| s.line), line, "`struct Controller`")?;
                let slots = struct_slots(s).ok_or_else(|| {
                    unsupported(
                        line,
                        "`struct Controller`".to_string(),
                        "its fields are `z: [f64; N]` and `c: f64`",
                    )
                })?;
                let found = ItemTokens {
                    line,
                    tokens: item.to_token_stream(),
                };
                check_same(
                    &found,
                    emit::controller_struct(slots),
                    "`struct Controller`",
                )?;
                self.slots = Some(AtLine { value: slots, line });
            }
            Item::Impl(imp) if imp.self_ty.to_token_stream().to_string() == "Controller" => {
                match &imp.trait_ {
                    None => {
                        once(self.inherent_impl_line, line, "`impl Controller`")?;
                        self.inherent_impl_line = Some(line);
                        if !imp.attrs.is_empty() || imp.unsafety.is_some() {
                            return Err(unsupported(
                                line,
                                "attribute or `unsafe` on `impl Controller`".to_string(),
                                "the impl is plain",
                            ));
                        }
                        for member in &imp.items {
                            self.visit_method(member)?;
                        }
                    }
                    Some((path, _)) if path.is_ident("Default") => {
                        once(
                            self.default_impl.as_ref().map(|d| d.line),
                            line,
                            "`impl Default for Controller`",
                        )?;
                        self.default_impl = Some(ItemTokens {
                            line,
                            tokens: item.to_token_stream(),
                        });
                    }
                    Some((path, _)) => {
                        return Err(unsupported(
                            line,
                            format!(
                                "`impl {} for Controller`",
                                path.to_token_stream().to_string().replace(' ', "")
                            ),
                            "only `Default` is implemented",
                        ));
                    }
                }
            }
            Item::Fn(f) if f.sig.ident == "sin" => {
                if let Some(first) = &self.sin_hook {
                    return Err(ReadError::Duplicate {
                        line,
                        first_line: first.line,
                        what: "a second `fn sin`".to_string(),
                    });
                }
                self.sin_hook = Some(ItemTokens {
                    line,
                    tokens: item.to_token_stream(),
                });
            }
            other => {
                return Err(unsupported(
                    line,
                    describe_item(other),
                    "an emitted module holds `NAME`, `CONTROL_MIN`, `CONTROL_MAX`, `struct Controller`, its impls and the `sin` hook",
                ));
            }
        }
        Ok(())
    }

    fn visit_method(&mut self, member: &'f ImplItem) -> Result<(), ReadError> {
        let ImplItem::Fn(method) = member else {
            return Err(unsupported(
                line_of(member),
                "an associated item that is not a method".to_string(),
                "`impl Controller` holds `new`, `reset`, `delay_state`, `previous_control` and `step`",
            ));
        };
        let line = method.sig.fn_token.span.start().line;
        let name = method.sig.ident.to_string();
        // Not for `step`: it may hold 10^5 statements.
        let tokens = || ItemTokens {
            line,
            tokens: member.to_token_stream(),
        };
        match name.as_str() {
            "new" => {
                once(self.new.as_ref().map(|m| m.line), line, "`fn new`")?;
                self.new = Some(tokens());
            }
            "reset" => {
                once(self.reset.as_ref().map(|m| m.line), line, "`fn reset`")?;
                self.reset = Some(tokens());
            }
            "delay_state" => {
                once(
                    self.delay_state.as_ref().map(|m| m.line),
                    line,
                    "`fn delay_state`",
                )?;
                self.delay_state = Some(tokens());
            }
            "previous_control" => {
                once(
                    self.previous_control.as_ref().map(|m| m.line),
                    line,
                    "`fn previous_control`",
                )?;
                self.previous_control = Some(tokens());
            }
            "step" => {
                once(self.step_line, line, "`fn step`")?;
                self.step_line = Some(line);
                self.step = Some(method);
            }
            _ => {
                return Err(unsupported(
                    line,
                    format!("method `{name}`"),
                    "`impl Controller` holds `new`, `reset`, `delay_state`, `previous_control` and `step`",
                ));
            }
        }
        Ok(())
    }
}

/// The `N` of `z: [f64; N]`, if the struct has the emitted field list.
fn struct_slots(s: &syn::ItemStruct) -> Option<usize> {
    let syn::Fields::Named(fields) = &s.fields else {
        return None;
    };
    let z = fields
        .named
        .iter()
        .find(|f| f.ident.as_ref().is_some_and(|i| i == "z"))?;
    let syn::Type::Array(array) = &z.ty else {
        return None;
    };
    let Expr::Lit(syn::ExprLit {
        lit: Lit::Int(n), ..
    }) = &array.len
    else {
        return None;
    };
    n.base10_parse().ok()
}

/// A short name for an item kind, for error messages.
fn describe_item(item: &Item) -> String {
    match item {
        Item::Fn(f) => format!("function `{}`", f.sig.ident),
        Item::Struct(s) => format!("struct `{}`", s.ident),
        Item::Enum(e) => format!("enum `{}`", e.ident),
        Item::Impl(i) => format!("`impl` block for `{}`", i.self_ty.to_token_stream()),
        Item::Use(_) => "`use` declaration".to_string(),
        Item::Static(s) => format!("static `{}`", s.ident),
        Item::Mod(m) => format!("module `{}`", m.ident),
        Item::Trait(t) => format!("trait `{}`", t.ident),
        Item::Type(t) => format!("type alias `{}`", t.ident),
        Item::Macro(m) => format!("macro invocation `{}!`", path_text(&m.mac.path)),
        Item::ExternCrate(_) => "`extern crate`".to_string(),
        Item::ForeignMod(_) => "`extern` block".to_string(),
        Item::Union(u) => format!("union `{}`", u.ident),
        _ => "item".to_string(),
    }
}

fn path_text(path: &syn::Path) -> String {
    path.to_token_stream().to_string().replace(' ', "")
}

/// Compares an item with the emitter's tokens for it, ignoring doc comments.
fn check_same(found: &ItemTokens, expected: TokenStream, what: &str) -> Result<(), ReadError> {
    if token_text_without_docs(found.tokens.clone()) == token_text_without_docs(expected) {
        Ok(())
    } else {
        Err(unsupported(
            found.line,
            what.to_string(),
            "it differs from the emitted form (only doc comments may change)",
        ))
    }
}

/// The token text of `tokens` with every `#[doc = ..]` attribute and every
/// trailing comma removed, walked with an explicit stack so nesting depth does not matter.
fn token_text_without_docs(tokens: TokenStream) -> String {
    type Level = (
        std::iter::Peekable<proc_macro2::token_stream::IntoIter>,
        &'static str,
    );
    let mut out = String::new();
    let mut stack: Vec<Level> = vec![(tokens.into_iter().peekable(), "")];
    while let Some((iter, _)) = stack.last_mut() {
        let Some(token) = iter.next() else {
            if let Some((_, close)) = stack.pop() {
                out.push_str(close);
                out.push(' ');
            }
            continue;
        };
        match token {
            TokenTree::Punct(p)
                if p.as_char() == '#'
                    && matches!(iter.peek(), Some(TokenTree::Group(g)) if is_doc_group(g)) =>
            {
                iter.next();
            }
            // prettyplease adds a trailing comma when it breaks a list.
            TokenTree::Punct(p) if p.as_char() == ',' && iter.peek().is_none() => {}
            TokenTree::Group(g) => {
                let (open, close) = match g.delimiter() {
                    Delimiter::Parenthesis => ("(", ")"),
                    Delimiter::Brace => ("{", "}"),
                    Delimiter::Bracket => ("[", "]"),
                    Delimiter::None => ("", ""),
                };
                out.push_str(open);
                out.push(' ');
                stack.push((g.stream().into_iter().peekable(), close));
            }
            other => {
                out.push_str(&other.to_string());
                out.push(' ');
            }
        }
    }
    out
}

fn is_doc_group(g: &proc_macro2::Group) -> bool {
    g.delimiter() == Delimiter::Bracket
        && matches!(g.stream().into_iter().next(), Some(TokenTree::Ident(i)) if i == "doc")
}

/// The value of a constant expression the emitter writes: a float literal,
/// its negation, `f64::INFINITY`, `f64::NEG_INFINITY` or `f64::from_bits(..)` of a NaN.
fn constant_value(expr: &Expr, line: usize) -> Result<f64, ReadError> {
    match expr {
        Expr::Lit(lit) => literal_value(&lit.lit, line),
        Expr::Unary(syn::ExprUnary {
            op: UnOp::Neg(_),
            expr: inner,
            ..
        }) => match &**inner {
            Expr::Lit(lit) => Ok(-literal_value(&lit.lit, line)?),
            _ => Err(unsupported(
                line,
                format!("negation `-{}`", inner.to_token_stream()),
                "only literals are negated",
            )),
        },
        Expr::Path(p) if path_text(&p.path) == "f64::INFINITY" => Ok(f64::INFINITY),
        Expr::Path(p) if path_text(&p.path) == "f64::NEG_INFINITY" => Ok(f64::NEG_INFINITY),
        Expr::Call(call) if matches!(&*call.func, Expr::Path(p) if path_text(&p.path) == "f64::from_bits") =>
        {
            let bits = match call.args.first() {
                Some(Expr::Lit(syn::ExprLit {
                    lit: Lit::Int(bits),
                    ..
                })) if call.args.len() == 1 => bits.base10_parse::<u64>().ok(),
                _ => None,
            };
            match bits.map(f64::from_bits) {
                Some(nan) if nan.is_nan() => Ok(nan),
                _ => Err(unsupported(
                    line,
                    "`f64::from_bits(..)`".to_string(),
                    "it is emitted only for a NaN constant, with one integer literal",
                )),
            }
        }
        other => Err(unsupported(
            line,
            describe_expr(other),
            "a constant is a float literal, its negation, `f64::INFINITY`, `f64::NEG_INFINITY` or `f64::from_bits(..)`",
        )),
    }
}

fn literal_value(lit: &Lit, line: usize) -> Result<f64, ReadError> {
    match lit {
        Lit::Float(f) if matches!(f.suffix(), "" | "f64") => f.base10_parse::<f64>().map_err(|e| {
            unsupported(
                line,
                format!("float literal `{f}`"),
                &format!("it does not parse: {e}"),
            )
        }),
        Lit::Float(f) => Err(unsupported(
            line,
            format!("float literal `{}`", f.token()),
            "constants are `f64`",
        )),
        Lit::Int(i) => Err(unsupported(
            line,
            format!("integer literal `{}`", i.token()),
            "constants are written as `f64` literals such as `27.0`",
        )),
        other => Err(unsupported(
            line,
            format!("literal `{}`", other.to_token_stream()),
            "constants are `f64` literals",
        )),
    }
}

/// A short name for an expression kind, for error messages.
fn describe_expr(expr: &Expr) -> String {
    match expr {
        Expr::ForLoop(_) => "`for` loop".to_string(),
        Expr::While(_) => "`while` loop".to_string(),
        Expr::Loop(_) => "`loop`".to_string(),
        Expr::Match(_) => "`match` expression".to_string(),
        Expr::If(_) => "`if` expression".to_string(),
        Expr::Block(_) => "block".to_string(),
        Expr::Unsafe(_) => "`unsafe` block".to_string(),
        Expr::Closure(_) => "closure".to_string(),
        Expr::Return(_) => "`return`".to_string(),
        Expr::Break(_) => "`break`".to_string(),
        Expr::Continue(_) => "`continue`".to_string(),
        Expr::Call(call) => match &*call.func {
            Expr::Path(p) => format!("call to `{}`", path_text(&p.path)),
            _ => "call".to_string(),
        },
        Expr::MethodCall(m) => format!("method call `.{}()`", m.method),
        Expr::Macro(m) => format!("macro invocation `{}!`", path_text(&m.mac.path)),
        Expr::Binary(b) => format!("operator `{}`", b.op.to_token_stream()),
        Expr::Unary(u) => format!("unary operator `{}`", u.op.to_token_stream()),
        Expr::Cast(_) => "`as` cast".to_string(),
        Expr::Paren(_) => "parenthesized expression".to_string(),
        Expr::Index(_) => "indexing".to_string(),
        Expr::Field(f) => format!("field access `{}`", f.to_token_stream()),
        Expr::Assign(_) => "assignment".to_string(),
        Expr::Lit(l) => format!("literal `{}`", l.to_token_stream()),
        Expr::Path(p) => format!("path `{}`", path_text(&p.path)),
        Expr::Reference(_) => "reference".to_string(),
        Expr::Tuple(_) => "tuple".to_string(),
        Expr::Array(_) => "array".to_string(),
        Expr::Struct(_) => "struct literal".to_string(),
        Expr::Range(_) => "range".to_string(),
        Expr::Try(_) => "`?` operator".to_string(),
        Expr::Let(_) => "`let` condition".to_string(),
        _ => "expression".to_string(),
    }
}

/// An operand: a value computed by an earlier `let`, or a leaf.
#[derive(Clone, Copy, Debug)]
enum Operand {
    Value(usize),
    Leaf(Node),
}

impl Operand {
    fn same(&self, other: &Operand) -> bool {
        match (self, other) {
            (Operand::Value(a), Operand::Value(b)) => a == b,
            (Operand::Leaf(a), Operand::Leaf(b)) => a.same(b),
            _ => false,
        }
    }
}

/// A function node computed by one `let`.
#[derive(Debug)]
struct Value {
    name: String,
    node: Node,
    children: Vec<Operand>,
    line: usize,
    /// The line where it is used as an operand.
    used_at: Option<usize>,
    /// The delay slot of a `U` node.
    slot: Option<usize>,
}

/// What a name in `step` stands for.
#[derive(Clone, Copy, Debug)]
enum Binding {
    Signal(Signal),
    Value(usize),
    Output,
}

/// Names a `let` may not take: they would shadow what the body refers to.
const RESERVED: [&str; 7] = [
    "sin",
    "f64",
    "CONTROL_MIN",
    "CONTROL_MAX",
    "NAME",
    "Controller",
    "Self",
];

/// Reads the body of `step` into the tree.
struct StepReader {
    names: HashMap<String, (Binding, usize)>,
    values: Vec<Value>,
}

/// Where the body is, relative to its fixed tail.
enum Phase {
    Computing,
    /// After `let u = f64::clamp(..);`: expects `self.c = u;`.
    Clamped {
        root: Operand,
        output: String,
    },
    /// After `self.c = u;`: expects the tail expression `u`.
    Stored {
        root: Operand,
        output: String,
    },
    Done {
        root: Operand,
    },
}

fn read_step(step: &syn::ImplItemFn) -> Result<Tree, ReadError> {
    let line = step.sig.fn_token.span.start().line;
    let mut reader = StepReader {
        names: HashMap::new(),
        values: Vec::new(),
    };
    reader.signature(step, line)?;

    let stmts = &step.block.stmts;
    let mut phase = Phase::Computing;
    let mut i = 0;
    while i < stmts.len() {
        let stmt = &stmts[i];
        let line = stmt_line(stmt);
        phase = match phase {
            Phase::Computing => match stmt {
                Stmt::Local(local) => {
                    let next = stmts.get(i + 1);
                    let (phase, consumed) = reader.local(local, next)?;
                    i += consumed - 1;
                    phase
                }
                other => return Err(statement_error(other)),
            },
            Phase::Clamped { root, output } => {
                let stores = matches!(stmt, Stmt::Expr(Expr::Assign(assign), Some(_))
                    if is_self_field(&assign.left, "c") && is_name(&assign.right, &output));
                if !stores {
                    return Err(ReadError::Missing {
                        line,
                        what: format!("`self.c = {output};` after the clamp"),
                    });
                }
                Phase::Stored { root, output }
            }
            Phase::Stored { root, output } => {
                if !matches!(stmt, Stmt::Expr(expr, None) if is_name(expr, &output)) {
                    return Err(ReadError::Missing {
                        line,
                        what: format!("the result `{output}` as the last expression of `step`"),
                    });
                }
                Phase::Done { root }
            }
            Phase::Done { .. } => {
                return Err(unsupported(
                    line,
                    "statement after the result".to_string(),
                    "`step` ends with its result",
                ));
            }
        };
        i += 1;
    }
    let Phase::Done { root } = phase else {
        return Err(ReadError::Missing {
            line: step.block.brace_token.span.close().end().line,
            what: "the tail of `step`: `let u = f64::clamp(.., CONTROL_MIN, CONTROL_MAX); self.c = u; u`".to_string(),
        });
    };
    reader.tree(root)
}

/// The error for a statement that cannot appear while the tree is computed.
fn statement_error(stmt: &Stmt) -> ReadError {
    let line = line_of(stmt);
    match stmt {
        Stmt::Item(item) => unsupported(
            line,
            format!("{} inside `step`", describe_item(item)),
            "`step` is straight-line code",
        ),
        Stmt::Macro(m) => unsupported(
            line,
            format!("macro invocation `{}!`", path_text(&m.mac.path)),
            "`step` is straight-line code without macros",
        ),
        Stmt::Expr(Expr::Assign(_), _) => unsupported(
            line,
            "assignment".to_string(),
            "`self.z[j] = ..` follows its `let .. = self.z[j];`, and `self.c = ..` follows the clamp",
        ),
        Stmt::Expr(expr, _) => unsupported(
            line,
            describe_expr(expr),
            "`step` is a sequence of `let` statements",
        ),
        Stmt::Local(_) => unsupported(line, "`let`".to_string(), "unexpected `let`"),
    }
}

fn is_self_field(expr: &Expr, field: &str) -> bool {
    matches!(expr, Expr::Field(f)
        if matches!(&*f.base, Expr::Path(p) if p.path.is_ident("self"))
            && matches!(&f.member, syn::Member::Named(m) if m == field))
}

fn is_name(expr: &Expr, name: &str) -> bool {
    matches!(expr, Expr::Path(p) if p.qself.is_none() && p.path.is_ident(name))
}

/// `self.z[j]`: the slot index.
fn delay_slot(expr: &Expr) -> Option<usize> {
    let Expr::Index(index) = expr else {
        return None;
    };
    if !is_self_field(&index.expr, "z") {
        return None;
    }
    match &*index.index {
        Expr::Lit(syn::ExprLit {
            lit: Lit::Int(j), ..
        }) if j.suffix().is_empty() => j.base10_parse().ok(),
        _ => None,
    }
}

/// `0.0` exactly (a positive zero literal).
fn is_zero_literal(expr: &Expr) -> bool {
    matches!(expr, Expr::Lit(syn::ExprLit { lit: Lit::Float(f), .. })
        if matches!(f.suffix(), "" | "f64")
            && f.base10_parse::<f64>().is_ok_and(|z| z.to_bits() == 0))
}

/// The single expression of a block `{ e }`.
fn block_expr(block: &syn::Block) -> Option<&Expr> {
    match block.stmts.as_slice() {
        [Stmt::Expr(expr, None)] => Some(expr),
        _ => None,
    }
}

/// The `else { e }` branch of an `if`.
fn else_expr(expr_if: &syn::ExprIf) -> Option<&Expr> {
    match expr_if.else_branch.as_ref().map(|(_, e)| &**e) {
        Some(Expr::Block(block)) if block.attrs.is_empty() && block.label.is_none() => {
            block_expr(&block.block)
        }
        _ => None,
    }
}

impl StepReader {
    /// Checks the signature and binds the four parameters.
    fn signature(&mut self, step: &syn::ImplItemFn, line: usize) -> Result<(), ReadError> {
        let sig = &step.sig;
        let mut names = Vec::new();
        for arg in sig.inputs.iter().skip(1) {
            match arg {
                FnArg::Typed(typed) => match &*typed.pat {
                    Pat::Ident(pat) => names.push(pat.ident.clone()),
                    _ => names.clear(),
                },
                FnArg::Receiver(_) => names.clear(),
            }
        }
        let expected_shape = names.len() == 4 && {
            let [r, p, v, a] = [&names[0], &names[1], &names[2], &names[3]];
            let expected =
                quote!(pub fn step(&mut self, #r: f64, #p: f64, #v: f64, #a: f64) -> f64);
            let vis = &step.vis;
            quote!(#vis #sig).to_string() == expected.to_string()
        };
        if !expected_shape || step.attrs.iter().any(|a| doc_text(a).is_none()) {
            return Err(unsupported(
                line,
                format!("signature `{}`", sig.to_token_stream()),
                "`step` is `pub fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64`, without attributes",
            ));
        }
        for (ident, signal) in names
            .iter()
            .zip([Signal::R, Signal::P, Signal::V, Signal::A])
        {
            self.bind(&ident.to_string(), Binding::Signal(signal), line)?;
        }
        Ok(())
    }

    fn bind(&mut self, name: &str, binding: Binding, line: usize) -> Result<(), ReadError> {
        if RESERVED.contains(&name) {
            return Err(unsupported(
                line,
                format!("`let {name}`"),
                "the name is reserved for what `step` refers to",
            ));
        }
        if let Some((_, first_line)) = self.names.get(name) {
            return Err(ReadError::Shadowing {
                line,
                first_line: *first_line,
                name: name.to_string(),
            });
        }
        self.names.insert(name.to_string(), (binding, line));
        Ok(())
    }

    /// Resolves an operand of the statement at `line` without marking a value used.
    fn operand(&self, expr: &Expr, line: usize) -> Result<Operand, ReadError> {
        if let Expr::Path(p) = expr
            && p.qself.is_none()
            && let Some(ident) = p.path.get_ident()
        {
            let name = ident.to_string();
            return match self.names.get(&name) {
                Some((Binding::Signal(signal), _)) => Ok(Operand::Leaf(Node::Input(*signal))),
                Some((Binding::Value(index), _)) => Ok(Operand::Value(*index)),
                Some((Binding::Output, _)) => Err(unsupported(
                    line,
                    format!("use of the result `{name}`"),
                    "the clamped result is not an operand",
                )),
                None => Err(ReadError::UnknownIdentifier { line, name }),
            };
        }
        constant_value(expr, line).map(|c| Operand::Leaf(Node::Const(c)))
    }

    /// Marks an operand's value as used at `line`.
    fn take(&mut self, operand: Operand, line: usize) -> Result<Operand, ReadError> {
        if let Operand::Value(index) = operand {
            let value = &mut self.values[index];
            if let Some(first_line) = value.used_at {
                return Err(ReadError::ReusedValue {
                    line,
                    first_line,
                    name: value.name.clone(),
                });
            }
            value.used_at = Some(line);
        }
        Ok(operand)
    }

    fn operands(&mut self, exprs: &[&Expr], line: usize) -> Result<Vec<Operand>, ReadError> {
        let mut out = Vec::with_capacity(exprs.len());
        for expr in exprs {
            let operand = self.operand(expr, line)?;
            out.push(self.take(operand, line)?);
        }
        Ok(out)
    }

    fn define(
        &mut self,
        name: &str,
        node: Node,
        children: Vec<Operand>,
        line: usize,
    ) -> Result<usize, ReadError> {
        let index = self.values.len();
        self.bind(name, Binding::Value(index), line)?;
        self.values.push(Value {
            name: name.to_string(),
            node,
            children,
            line,
            used_at: None,
            slot: None,
        });
        Ok(index)
    }

    /// One `let` (plus, for a delay, the `self.z[j] = ..;` that must follow).
    /// Returns the next phase and the number of statements consumed.
    fn local(
        &mut self,
        local: &syn::Local,
        next: Option<&Stmt>,
    ) -> Result<(Phase, usize), ReadError> {
        let line = local.let_token.span.start().line;
        if !local.attrs.is_empty() {
            return Err(unsupported(
                line,
                "attribute on a `let`".to_string(),
                "statements carry no attributes",
            ));
        }
        let name = match &local.pat {
            Pat::Ident(p) if p.by_ref.is_none() && p.mutability.is_none() && p.subpat.is_none() => {
                p.ident.to_string()
            }
            Pat::Type(_) => {
                return Err(unsupported(
                    line,
                    "type annotation on a `let`".to_string(),
                    "every value is an `f64` and carries no annotation",
                ));
            }
            other => {
                return Err(unsupported(
                    line,
                    format!("pattern `{}`", other.to_token_stream()),
                    "a `let` binds one plain name",
                ));
            }
        };
        let Some(init) = &local.init else {
            return Err(unsupported(
                line,
                format!("`let {name};` without a value"),
                "every `let` computes one node",
            ));
        };
        if init.diverge.is_some() {
            return Err(unsupported(
                line,
                "`let .. else`".to_string(),
                "every `let` computes one node",
            ));
        }
        let expr = &*init.expr;
        match expr {
            Expr::Binary(binary) => {
                let node = match binary.op {
                    BinOp::Add(_) => Node::Add,
                    BinOp::Sub(_) => Node::Sub,
                    BinOp::Mul(_) => Node::Mul,
                    _ => {
                        return Err(unsupported(
                            line,
                            describe_expr(expr),
                            "the binary operators are `+`, `-`, `*` and `/` inside the protected-division `if`",
                        ));
                    }
                };
                let children = self.operands(&[&binary.left, &binary.right], line)?;
                self.define(&name, node, children, line)?;
            }
            Expr::If(expr_if) => {
                let (node, children) = self.if_node(expr_if, line)?;
                self.define(&name, node, children, line)?;
            }
            Expr::Call(call) if is_name(&call.func, "sin") => {
                if call.args.len() != 1 {
                    return Err(ReadError::Arity {
                        line,
                        function: "sin".to_string(),
                        expected: 1,
                        found: call.args.len(),
                    });
                }
                let children = self.operands(&[&call.args[0]], line)?;
                self.define(&name, Node::Sin, children, line)?;
            }
            Expr::Call(call) if matches!(&*call.func, Expr::Path(p) if path_text(&p.path) == "f64::clamp") =>
            {
                let args: Vec<&Expr> = call.args.iter().collect();
                let [value, min, max] = args.as_slice() else {
                    return Err(ReadError::Arity {
                        line,
                        function: "f64::clamp".to_string(),
                        expected: 3,
                        found: args.len(),
                    });
                };
                if !is_name(min, "CONTROL_MIN") || !is_name(max, "CONTROL_MAX") {
                    return Err(unsupported(
                        line,
                        format!(
                            "`f64::clamp` to [{}, {}]",
                            min.to_token_stream(),
                            max.to_token_stream()
                        ),
                        "the clamp limits are `CONTROL_MIN` and `CONTROL_MAX`",
                    ));
                }
                let root = self.operands(&[value], line)?[0];
                self.bind(&name, Binding::Output, line)?;
                return Ok((Phase::Clamped { root, output: name }, 1));
            }
            Expr::Field(_) if is_self_field(expr, "c") => {
                if let Some((_, first_line)) = self
                    .names
                    .values()
                    .find(|(b, _)| matches!(b, Binding::Signal(Signal::C)))
                {
                    return Err(ReadError::Duplicate {
                        line,
                        first_line: *first_line,
                        what: "the copy of `self.c`".to_string(),
                    });
                }
                self.bind(&name, Binding::Signal(Signal::C), line)?;
            }
            Expr::Index(_) if delay_slot(expr).is_some() => {
                let slot = delay_slot(expr).unwrap_or_default();
                let index = self.define(&name, Node::Delay, Vec::new(), line)?;
                self.values[index].slot = Some(slot);
                let (write, write_line) = match next {
                    Some(Stmt::Expr(Expr::Assign(assign), Some(_)))
                        if delay_slot(&assign.left) == Some(slot) =>
                    {
                        (&assign.right, assign.eq_token.spans[0].start().line)
                    }
                    _ => {
                        return Err(ReadError::Delay {
                            line,
                            detail: format!(
                                "`let {name} = self.z[{slot}];` is not followed by `self.z[{slot}] = ..;`"
                            ),
                        });
                    }
                };
                let child = self.operand(write, write_line)?;
                if child.same(&Operand::Value(index)) {
                    return Err(ReadError::Delay {
                        line: write_line,
                        detail: format!("`{name}` is written back into its own slot"),
                    });
                }
                let child = self.take(child, write_line)?;
                self.values[index].children.push(child);
                return Ok((Phase::Computing, 2));
            }
            other => {
                return Err(unsupported(
                    line,
                    describe_expr(other),
                    "a `let` computes `a + b`, `a - b`, `a * b`, a protected division, `I`, `sin(a)`, a delay, or the clamp",
                ));
            }
        }
        Ok((Phase::Computing, 1))
    }

    /// `if b == 0.0 { 0.0 } else { a / b }` or `if a > 0.0 { b } else { c }`.
    fn if_node(
        &mut self,
        expr_if: &syn::ExprIf,
        line: usize,
    ) -> Result<(Node, Vec<Operand>), ReadError> {
        let shape_error = || {
            unsupported(
                line,
                "`if` expression".to_string(),
                "the emitted forms are `if b == 0.0 { 0.0 } else { a / b }` and `if a > 0.0 { b } else { c }`",
            )
        };
        let Expr::Binary(cond) = &*expr_if.cond else {
            return Err(shape_error());
        };
        if !is_zero_literal(&cond.right) {
            return Err(shape_error());
        }
        let then = block_expr(&expr_if.then_branch).ok_or_else(shape_error)?;
        let otherwise = else_expr(expr_if).ok_or_else(shape_error)?;
        match cond.op {
            BinOp::Eq(_) => {
                let Expr::Binary(division) = otherwise else {
                    return Err(shape_error());
                };
                if !matches!(division.op, BinOp::Div(_)) || !is_zero_literal(then) {
                    return Err(shape_error());
                }
                let divisor = self.operand(&cond.left, line)?;
                if !self.operand(&division.right, line)?.same(&divisor) {
                    return Err(unsupported(
                        line,
                        "protected division".to_string(),
                        "the divisor tested against 0.0 is the one divided by",
                    ));
                }
                let children = self.operands(&[&division.left, &division.right], line)?;
                Ok((Node::Div, children))
            }
            BinOp::Gt(_) => {
                let children = self.operands(&[&cond.left, then, otherwise], line)?;
                Ok((Node::If, children))
            }
            _ => Err(shape_error()),
        }
    }

    /// Assembles the prefix array from the root (iteratively) and checks
    /// that every value is used and that delay slots follow prefix order.
    fn tree(&self, root: Operand) -> Result<Tree, ReadError> {
        if let Some(unused) = self.values.iter().find(|v| v.used_at.is_none()) {
            return Err(ReadError::UnusedValue {
                line: unused.line,
                name: unused.name.clone(),
            });
        }
        let mut nodes = Vec::with_capacity(self.values.len() * 2 + 1);
        let mut next_slot = 0usize;
        let mut stack = vec![root];
        while let Some(operand) = stack.pop() {
            match operand {
                Operand::Leaf(node) => nodes.push(node),
                Operand::Value(index) => {
                    let value = &self.values[index];
                    if let Some(slot) = value.slot {
                        if slot != next_slot {
                            return Err(ReadError::Delay {
                                line: value.line,
                                detail: format!(
                                    "`{}` is `U` node number {next_slot} in prefix order but uses slot {slot}",
                                    value.name
                                ),
                            });
                        }
                        next_slot += 1;
                    }
                    nodes.push(value.node);
                    stack.extend(value.children.iter().rev().copied());
                }
            }
        }
        Tree::from_prefix(nodes).map_err(|e| ReadError::Missing {
            line: self.values.first().map(|v| v.line).unwrap_or(1),
            what: format!("a complete tree ({e})"),
        })
    }
}
