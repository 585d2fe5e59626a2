//! The item scanner: the top-level items of an emitted module, each found
//! once and compared with the emitter's own tokens for it.
//!
//! Everything in an emitted module but the body of `step` is fixed by the
//! delay-slot count and whether the tree uses `S`, so each such item is
//! checked against what [`crate::rust::emit`] writes for it (doc comments
//! aside); `step` itself is handed to [`super::step`].

use proc_macro2::{Delimiter, TokenStream, TokenTree};
use quote::ToTokens;
use syn::{Expr, ImplItem, Item, Lit};

use super::error::{ReadError, unsupported};
use super::syntax::{constant_value, line_of, path_text};
use crate::rust::emit;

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

/// A value found at a line.
#[derive(Clone, Copy, Debug)]
pub(super) struct AtLine<T> {
    pub(super) value: T,
    pub(super) line: usize,
}

/// Tokens of an item (or impl member) to compare with the emitter's.
#[derive(Clone, Debug)]
pub(super) struct ItemTokens {
    pub(super) line: usize,
    pub(super) tokens: TokenStream,
}

/// The top-level items, each checked to appear once.
#[derive(Default)]
pub(super) struct ItemsSeen<'f> {
    pub(super) name: Option<usize>,
    pub(super) control_min: Option<AtLine<f64>>,
    pub(super) control_max: Option<AtLine<f64>>,
    /// The constants of what the controller was made for
    /// ([`emit::NamedConstant`]), in order.
    pub(super) constants: Vec<(String, AtLine<f64>)>,
    pub(super) slots: Option<AtLine<usize>>,
    pub(super) inherent_impl_line: Option<usize>,
    pub(super) new: Option<ItemTokens>,
    pub(super) reset: Option<ItemTokens>,
    pub(super) delay_state: Option<ItemTokens>,
    pub(super) previous_control: Option<ItemTokens>,
    pub(super) step: Option<&'f syn::ImplItemFn>,
    pub(super) step_line: Option<usize>,
    pub(super) default_impl: Option<ItemTokens>,
    pub(super) sin_hook: Option<ItemTokens>,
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
    /// Records one top-level item, or rejects it.
    pub(super) fn visit(&mut self, item: &'f Item) -> Result<(), ReadError> {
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
                        let value = finite_value(c, &name, line)?;
                        *slot = Some(AtLine { value, line });
                    }
                    _ if public && ty == "f64" && emit::is_constant_name(&name) => {
                        let first = self
                            .constants
                            .iter()
                            .find(|(other, _)| *other == name)
                            .map(|(_, at)| at.line);
                        once(first, line, &format!("`{name}`"))?;
                        let value = finite_value(c, &name, line)?;
                        self.constants.push((name, AtLine { value, line }));
                    }
                    _ => {
                        return Err(unsupported(
                            line,
                            format!("constant `{name}: {ty}`"),
                            "the emitted constants are `pub NAME: &str` and upper-case `pub …: f64` \
                             (`CONTROL_MIN`, `CONTROL_MAX` and those of what the controller was made for)",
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

/// The value of the `f64` constant `c` called `name`, which the emitter
/// writes only finite.
fn finite_value(c: &syn::ItemConst, name: &str, line: usize) -> Result<f64, ReadError> {
    let value = constant_value(&c.expr, line)?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(unsupported(
            line,
            format!("`{name}` = {value}"),
            "the emitted constants, the control limits among them, are finite",
        ))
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
pub(super) fn describe_item(item: &Item) -> String {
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

/// Compares an item with the emitter's tokens for it, ignoring doc comments.
pub(super) fn check_same(
    found: &ItemTokens,
    expected: TokenStream,
    what: &str,
) -> Result<(), ReadError> {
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
