//! Small readers of syn nodes that the item and step layers share: lines,
//! doc text, paths, the constant expressions the emitter writes, and short
//! names of constructs for error messages.

use quote::ToTokens;
use syn::spanned::Spanned;
use syn::{Expr, Lit, UnOp};

use super::error::{ReadError, unsupported};

/// The first line of a syntax node. `Spanned::span` converts the node to
/// tokens, so big nodes use a keyword's span instead (see `items::item_line`).
pub(super) fn line_of<T: Spanned>(node: &T) -> usize {
    node.span().start().line
}

/// The text of a `//!` or `///` line, without its leading space.
pub(super) fn doc_text(attr: &syn::Attribute) -> Option<String> {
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

pub(super) fn path_text(path: &syn::Path) -> String {
    path.to_token_stream().to_string().replace(' ', "")
}

/// The value of a constant expression the emitter writes: a float literal,
/// its negation, `f64::INFINITY`, `f64::NEG_INFINITY` or `f64::from_bits(..)` of a NaN.
pub(super) fn constant_value(expr: &Expr, line: usize) -> Result<f64, ReadError> {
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
pub(super) fn describe_expr(expr: &Expr) -> String {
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
