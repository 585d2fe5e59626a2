//! The step-body reader: the straight-line body of `step` back into a tree.
//!
//! The body is one `let` per function node, each value used exactly once,
//! then the clamp, `self.c = u;` and `u`. Values are collected in a flat
//! table and the prefix array is assembled from the root with an explicit
//! stack, so reading never recurses on the tree's depth.
//!
//! A syn tree of a million statements would take gigabytes, so the body is
//! taken out of the token stream before syn parses the module
//! ([`take_step_body`]) and parsed a statement at a time as it is read
//! ([`BodyStatements`]).

use std::collections::{HashMap, VecDeque};

use proc_macro2::{Delimiter, Group, Span, TokenStream, TokenTree};
use quote::{ToTokens, quote};
use syn::parse::{ParseStream, Parser};
use syn::{BinOp, Expr, FnArg, Lit, Pat, Stmt};

use super::error::{ReadError, syntax_error, unsupported};
use super::items::describe_item;
use super::shape::check_shape;
use super::syntax::{constant_value, describe_expr, doc_text, line_of, path_text};
use crate::lang::tree::{Node, Signal, Tree};
use crate::rust::emit::STEP_PARAMETERS;

/// The line of a statement of `step`, cheaply for the common ones.
fn stmt_line(stmt: &Stmt) -> usize {
    match stmt {
        Stmt::Local(local) => local.let_token.span.start().line,
        Stmt::Expr(Expr::Assign(assign), _) => assign.eq_token.spans[0].start().line,
        other => line_of(other),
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

/// Takes the body of `fn step` in `impl Controller` out of a module's
/// tokens, leaving an empty block with the same span in its place, so that
/// syn parses only the rest. Only the top level and the impl's top level are
/// walked, so no nesting depth matters; a module of another shape is left
/// whole (and `step`, if any, is read in place).
pub(super) fn take_step_body(tokens: TokenStream) -> (TokenStream, Option<Group>) {
    let mut body = None;
    let mut out: Vec<TokenTree> = Vec::new();
    for token in tokens {
        match token {
            TokenTree::Group(group)
                if body.is_none()
                    && is_block(&group)
                    && ends_with(&out, &["impl", "Controller"]) =>
            {
                let (members, taken) = take_from_impl(group);
                body = taken;
                out.push(TokenTree::Group(members));
            }
            other => out.push(other),
        }
    }
    (out.into_iter().collect(), body)
}

/// The impl's group with the body of its first `fn step (..) -> f64 { .. }`
/// emptied, and that body.
fn take_from_impl(group: Group) -> (Group, Option<Group>) {
    let span = group.span();
    // `stream` shares the group's tokens; with the group gone, it owns
    // them and its iterator moves them instead of copying.
    let stream = group.stream();
    drop(group);
    let mut body = None;
    let mut members: Vec<TokenTree> = Vec::new();
    for token in stream {
        match token {
            TokenTree::Group(block)
                if body.is_none() && is_block(&block) && ends_with_step_signature(&members) =>
            {
                let mut empty = Group::new(Delimiter::Brace, TokenStream::new());
                empty.set_span(block.span());
                members.push(TokenTree::Group(empty));
                body = Some(block);
            }
            other => members.push(other),
        }
    }
    let mut members = Group::new(Delimiter::Brace, members.into_iter().collect());
    members.set_span(span);
    (members, body)
}

fn is_block(group: &Group) -> bool {
    group.delimiter() == Delimiter::Brace
}

/// Whether `tokens` ends with the identifiers `idents`.
fn ends_with(tokens: &[TokenTree], idents: &[&str]) -> bool {
    tokens.len() >= idents.len()
        && tokens[tokens.len() - idents.len()..]
            .iter()
            .zip(idents)
            .all(|(token, ident)| matches!(token, TokenTree::Ident(i) if i == ident))
}

/// Whether `tokens` ends with `fn step (..) -> f64`.
fn ends_with_step_signature(tokens: &[TokenTree]) -> bool {
    let Some(head) = tokens.len().checked_sub(4) else {
        return false;
    };
    let punct =
        |token: &TokenTree, ch: char| matches!(token, TokenTree::Punct(p) if p.as_char() == ch);
    ends_with(&tokens[..head], &["fn", "step"])
        && matches!(&tokens[head], TokenTree::Group(g) if g.delimiter() == Delimiter::Parenthesis)
        && punct(&tokens[head + 1], '-')
        && punct(&tokens[head + 2], '>')
        && ends_with(tokens, &["f64"])
}

/// Bracket levels around a statement of `step`: the braces of the impl and of the body.
const STATEMENT_LEVELS: usize = 2;

/// The statements of `step`'s body, parsed one `;`-ended run of tokens at a
/// time (at a block's top level a `;` always ends a statement), each run
/// shape-checked first; or the statements syn parsed in place.
struct BodyStatements {
    tokens: Option<proc_macro2::token_stream::IntoIter>,
    /// The body's span, for errors at the end of a run.
    span: Span,
    parsed: VecDeque<Stmt>,
}

impl BodyStatements {
    fn new(step: &syn::ImplItemFn, body: Option<Group>) -> BodyStatements {
        match body {
            Some(group) => {
                let span = group.span();
                let stream = group.stream();
                drop(group);
                BodyStatements {
                    tokens: Some(stream.into_iter()),
                    span,
                    parsed: VecDeque::new(),
                }
            }
            None => BodyStatements {
                tokens: None,
                span: step.block.brace_token.span.join(),
                parsed: step.block.stmts.iter().cloned().collect(),
            },
        }
    }

    /// Parses runs until a statement is at hand or the body ends.
    fn fill(&mut self) -> Result<(), ReadError> {
        let Some(tokens) = self.tokens.as_mut() else {
            return Ok(());
        };
        while self.parsed.is_empty() {
            let mut run = Vec::new();
            for token in tokens.by_ref() {
                let end = matches!(&token, TokenTree::Punct(p) if p.as_char() == ';');
                run.push(token);
                if end {
                    break;
                }
            }
            if run.is_empty() {
                self.tokens = None;
                return Ok(());
            }
            let run: TokenStream = run.into_iter().collect();
            check_shape(&run, STATEMENT_LEVELS)?;
            // In a block of the body's span, so that an error at the end of
            // the run points at the body's closing brace, as for the whole body.
            let mut block = Group::new(Delimiter::Brace, run);
            block.set_span(self.span);
            let statements = (|input: ParseStream| {
                let content;
                syn::braced!(content in input);
                syn::Block::parse_within(&content)
            })
            .parse2(TokenTree::Group(block).into())
            .map_err(|e| syntax_error(e.span(), e.to_string()))?;
            self.parsed.extend(statements);
        }
        Ok(())
    }

    fn next(&mut self) -> Result<Option<Stmt>, ReadError> {
        self.fill()?;
        Ok(self.parsed.pop_front())
    }

    fn peek(&mut self) -> Result<Option<&Stmt>, ReadError> {
        self.fill()?;
        Ok(self.parsed.front())
    }
}

/// Reads `step` into the tree; `body` is its body if [`take_step_body`]
/// took it out (else the statements syn parsed in place are read).
pub(super) fn read_step(step: &syn::ImplItemFn, body: Option<Group>) -> Result<Tree, ReadError> {
    let line = step.sig.fn_token.span.start().line;
    let mut reader = StepReader {
        names: HashMap::new(),
        values: Vec::new(),
    };
    reader.signature(step, line)?;

    let mut stmts = BodyStatements::new(step, body);
    let mut phase = Phase::Computing;
    while let Some(stmt) = stmts.next()? {
        let line = stmt_line(&stmt);
        phase = match phase {
            Phase::Computing => match &stmt {
                Stmt::Local(local) => {
                    let (phase, consumed) = reader.local(local, stmts.peek()?)?;
                    if consumed == 2 {
                        stmts.next()?;
                    }
                    phase
                }
                other => return Err(statement_error(other)),
            },
            Phase::Clamped { root, output } => {
                let stores = matches!(&stmt, Stmt::Expr(Expr::Assign(assign), Some(_))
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
                if !matches!(&stmt, Stmt::Expr(expr, None) if is_name(expr, &output)) {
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
        let expected_shape = names.len() == STEP_PARAMETERS.len() && {
            let expected = quote!(pub fn step(&mut self, #(#names: f64),*) -> f64);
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
        for (ident, signal) in names.iter().zip(STEP_PARAMETERS) {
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
