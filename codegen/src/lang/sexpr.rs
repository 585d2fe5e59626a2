//! The textual form of controllers: s-expressions such as
//! `(+ (* 27 (- R P)) (U (S V)))`.
//!
//! The parser accepts any finite decimal literal as a constant (with an
//! optional sign, fraction and exponent) and reports errors with their line
//! and column. Parser and printer are iterative, so any nesting depth works,
//! and `parse(print(t)) == t` bit for bit.

use std::fmt::Write as _;

use crate::lang::tree::{Node, Signal, Tree};

/// Where in the input an error was found (1-based line and column, 0-based byte offset).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Position {
    pub offset: usize,
    pub line: usize,
    pub column: usize,
}

impl std::fmt::Display for Position {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

/// What went wrong while parsing an s-expression.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParseErrorKind {
    /// The input holds no expression at all.
    #[error("empty expression")]
    Empty,
    /// The input ended inside an unfinished list.
    #[error("unexpected end of input: `(` opened at {opened} is not closed")]
    Unclosed { opened: Position },
    /// A `)` with no matching `(`.
    #[error("unexpected `)`")]
    UnexpectedClose,
    /// `(` directly followed by `)` or another `(`.
    #[error("expected an operator after `(`, found {found}")]
    MissingOperator { found: String },
    /// A token that is neither an operator, a signal nor a number.
    #[error("unknown symbol `{symbol}`")]
    UnknownSymbol { symbol: String },
    /// An operator applied to the wrong number of arguments.
    #[error("`{op}` takes {expected} argument{}, found {found}", if *expected == 1 { "" } else { "s" })]
    Arity {
        op: String,
        expected: usize,
        found: usize,
    },
    /// A terminal written in parentheses, such as `(R)`.
    #[error("`{symbol}` is a terminal and takes no arguments; write it without parentheses")]
    TerminalInParens { symbol: String },
    /// A bare operator outside parentheses.
    #[error("operator `{op}` must be applied: write `({op} ...)`")]
    BareOperator { op: String },
    /// A numeric literal that is not finite (overflows to infinity) or malformed.
    #[error("number `{literal}` is not a finite decimal")]
    BadNumber { literal: String },
    /// A nonzero literal so small that it rounds to 0 (silently changing the tree).
    #[error("number `{literal}` is too small for an f64: it would round to 0")]
    Underflow { literal: String },
    /// Text after a complete expression.
    #[error("unexpected text after the end of the expression")]
    Trailing,
    /// A byte that cannot start a token.
    #[error("unexpected character {ch:?}")]
    BadChar { ch: char },
}

/// A parse error with its position.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{position}: {kind}")]
pub struct ParseError {
    pub position: Position,
    pub kind: ParseErrorKind,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok<'a> {
    Open,
    Close,
    Atom(&'a str),
}

struct Lexer<'a> {
    src: &'a str,
    at: usize,
}

/// The line and column of a byte offset, computed only when an error is
/// reported (tracking them per token would cost time on every token).
fn position_at(src: &str, offset: usize) -> Position {
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    Position {
        offset,
        line,
        column: before[line_start..].chars().count() + 1,
    }
}

impl<'a> Lexer<'a> {
    fn new(src: &'a str) -> Self {
        Lexer { src, at: 0 }
    }

    fn error(&self, offset: usize, kind: ParseErrorKind) -> ParseError {
        ParseError {
            position: position_at(self.src, offset),
            kind,
        }
    }

    /// The next token and its start offset, or `None` at the end.
    fn next(&mut self) -> Result<Option<(Tok<'a>, usize)>, ParseError> {
        let bytes = self.src.as_bytes();
        // Skip white space and `;` comments.
        while self.at < bytes.len() {
            match bytes[self.at] {
                b' ' | b'\t' | b'\r' | b'\n' => self.at += 1,
                b';' => {
                    while self.at < bytes.len() && bytes[self.at] != b'\n' {
                        self.at += 1;
                    }
                }
                _ => break,
            }
        }
        if self.at >= bytes.len() {
            return Ok(None);
        }
        let pos = self.at;
        let tok = match bytes[self.at] {
            b'(' => {
                self.at += 1;
                Tok::Open
            }
            b')' => {
                self.at += 1;
                Tok::Close
            }
            _ => {
                let rest = &self.src[pos..];
                let len = rest
                    .find(|c: char| c.is_whitespace() || c == '(' || c == ')' || c == ';')
                    .unwrap_or(rest.len());
                let atom = &rest[..len];
                if let Some((i, ch)) = atom.char_indices().find(|(_, c)| c.is_control()) {
                    return Err(self.error(pos + i, ParseErrorKind::BadChar { ch }));
                }
                self.at += len;
                Tok::Atom(atom)
            }
        };
        Ok(Some((tok, pos)))
    }
}

/// Classifies an atom: a function node, a terminal, or an error.
fn atom_node(atom: &str) -> Result<Node, ParseErrorKind> {
    if let Some(f) = Node::from_symbol(atom) {
        return Ok(f);
    }
    if let Some(s) = Signal::from_name(atom) {
        return Ok(Node::Input(s));
    }
    if looks_numeric(atom) {
        return parse_number(atom).map(Node::Const);
    }
    Err(ParseErrorKind::UnknownSymbol {
        symbol: atom.to_string(),
    })
}

fn looks_numeric(atom: &str) -> bool {
    let body = atom.strip_prefix(['-', '+']).unwrap_or(atom);
    body.starts_with(|c: char| c.is_ascii_digit() || c == '.')
}

/// A finite decimal literal: `[+-]digits[.digits][(e|E)[+-]digits]`.
fn parse_number(atom: &str) -> Result<f64, ParseErrorKind> {
    let bad = || ParseErrorKind::BadNumber {
        literal: atom.to_string(),
    };
    let b = atom.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let int_start = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let mut digits = i - int_start;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let frac_start = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        digits += i - frac_start;
    }
    if digits == 0 {
        return Err(bad());
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            i += 1;
        }
        let exp_start = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == exp_start {
            return Err(bad());
        }
    }
    if i != b.len() {
        return Err(bad());
    }
    let v: f64 = atom.parse().map_err(|_| bad())?;
    let mantissa = &b[..b
        .iter()
        .position(|&c| c == b'e' || c == b'E')
        .unwrap_or(b.len())];
    if v == 0.0 && mantissa.iter().any(|&c| matches!(c, b'1'..=b'9')) {
        return Err(ParseErrorKind::Underflow {
            literal: atom.to_string(),
        });
    }
    if v.is_finite() { Ok(v) } else { Err(bad()) }
}

/// Parses one s-expression into a tree.
pub fn parse(src: &str) -> Result<Tree, ParseError> {
    struct Frame {
        op: Node,
        op_text: String,
        opened: usize,
        found: usize,
    }
    let mut lex = Lexer::new(src);
    let mut nodes: Vec<Node> = Vec::new();
    let mut stack: Vec<Frame> = Vec::new();
    let err = |offset: usize, kind| {
        Err(ParseError {
            position: position_at(src, offset),
            kind,
        })
    };
    loop {
        let Some((tok, pos)) = lex.next()? else {
            if let Some(f) = stack.last() {
                return err(
                    src.len(),
                    ParseErrorKind::Unclosed {
                        opened: position_at(src, f.opened),
                    },
                );
            }
            if nodes.is_empty() {
                return err(src.len(), ParseErrorKind::Empty);
            }
            break;
        };
        if stack.is_empty() && !nodes.is_empty() {
            return err(pos, ParseErrorKind::Trailing);
        }
        match tok {
            Tok::Open => {
                let Some((op_tok, op_pos)) = lex.next()? else {
                    return err(
                        src.len(),
                        ParseErrorKind::Unclosed {
                            opened: position_at(src, pos),
                        },
                    );
                };
                let atom = match op_tok {
                    Tok::Atom(a) => a,
                    Tok::Open => {
                        return err(
                            op_pos,
                            ParseErrorKind::MissingOperator {
                                found: "`(`".into(),
                            },
                        );
                    }
                    Tok::Close => {
                        return err(
                            op_pos,
                            ParseErrorKind::MissingOperator {
                                found: "`)`".into(),
                            },
                        );
                    }
                };
                let node = atom_node(atom).map_err(|kind| lex.error(op_pos, kind))?;
                if node.is_terminal() {
                    return err(
                        op_pos,
                        ParseErrorKind::TerminalInParens {
                            symbol: atom.to_string(),
                        },
                    );
                }
                if let Some(parent) = stack.last_mut() {
                    parent.found += 1;
                    if parent.found > parent.op.arity() {
                        return err(
                            pos,
                            arity_error_of(&parent.op_text, parent.op, parent.found),
                        );
                    }
                }
                nodes.push(node);
                stack.push(Frame {
                    op: node,
                    op_text: atom.to_string(),
                    opened: pos,
                    found: 0,
                });
            }
            Tok::Close => {
                let Some(f) = stack.pop() else {
                    return err(pos, ParseErrorKind::UnexpectedClose);
                };
                if f.found != f.op.arity() {
                    return err(f.opened, arity_error_of(&f.op_text, f.op, f.found));
                }
            }
            Tok::Atom(atom) => {
                let node = atom_node(atom).map_err(|kind| lex.error(pos, kind))?;
                if !node.is_terminal() {
                    return err(
                        pos,
                        ParseErrorKind::BareOperator {
                            op: atom.to_string(),
                        },
                    );
                }
                if let Some(parent) = stack.last_mut() {
                    parent.found += 1;
                    if parent.found > parent.op.arity() {
                        return err(
                            pos,
                            arity_error_of(&parent.op_text, parent.op, parent.found),
                        );
                    }
                }
                nodes.push(node);
            }
        }
    }
    Ok(Tree::from_prefix(nodes).expect("parser builds complete prefix trees"))
}

/// The arity error for an operator frame that has `found` arguments.
fn arity_error_of(op: &str, op_node: Node, found: usize) -> ParseErrorKind {
    ParseErrorKind::Arity {
        op: op.to_string(),
        expected: op_node.arity(),
        found,
    }
}

/// Formats a constant so that parsing gives back the same bits: integers
/// plainly, others in Rust's shortest round-trip form.
pub fn format_constant(c: f64) -> String {
    if c == c.trunc() && c.abs() < 1e15 {
        if c == 0.0 && c.is_sign_negative() {
            // `-0` parses back to -0.0, keeping the sign bit.
            return "-0".to_string();
        }
        format!("{}", c as i64)
    } else if (1e-5..1e15).contains(&c.abs()) {
        format!("{c}")
    } else {
        format!("{c:e}")
    }
}

/// Prints a tree as an s-expression on one line.
pub fn print(tree: &Tree) -> String {
    let mut out = String::with_capacity(tree.len() * 3);
    // Stack of children still to print for each open list.
    let mut open: Vec<usize> = Vec::new();
    for n in tree.nodes() {
        if let Some(top) = open.last_mut() {
            *top -= 1;
            out.push(' ');
        }
        match n {
            Node::Const(c) => out.push_str(&format_constant(*c)),
            Node::Input(s) => out.push_str(s.name()),
            f => {
                let _ = write!(out, "({}", f.symbol().expect("function node"));
            }
        }
        if n.arity() > 0 {
            open.push(n.arity());
        } else {
            while matches!(open.last(), Some(0)) {
                open.pop();
                out.push(')');
            }
        }
    }
    out
}

impl std::fmt::Display for Tree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&print(self))
    }
}

impl std::str::FromStr for Tree {
    type Err = ParseError;
    fn from_str(s: &str) -> Result<Tree, ParseError> {
        parse(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(src: &str) -> ParseError {
        parse(src).expect_err(src)
    }

    #[test]
    fn round_trips_through_the_printer() {
        for src in [
            "R",
            "27",
            "(+ (* 27 (- R P)) (U (S V)))",
            "(I (- A C) (/ R 0.5) (U (U -3)))",
            "(* 1e-300 (+ 0.1 -0))",
            "(+ 123456789012345680000 1.7976931348623157e308)",
        ] {
            let tree = parse(src).unwrap();
            let printed = print(&tree);
            let again = parse(&printed).unwrap();
            assert_eq!(tree, again, "{src} -> {printed}");
            assert_eq!(print(&again), printed);
        }
        assert_eq!(
            print(&parse("( +  R\n\t P ) ; comment").unwrap()),
            "(+ R P)"
        );
    }

    #[test]
    fn constants_keep_their_bits() {
        for c in [
            0.1,
            -0.0,
            1e-7,
            5e-324,
            1.5e300,
            -42.0,
            1.0 / 3.0,
            123456.789,
        ] {
            let tree = Tree::leaf(Node::Const(c));
            let back = parse(&print(&tree)).unwrap();
            assert!(
                back.root().same(&Node::Const(c)),
                "{c:e} printed as {}",
                print(&tree)
            );
        }
    }

    #[test]
    fn errors_name_their_position() {
        let e = err("(+ R X)");
        assert_eq!(e.kind, ParseErrorKind::UnknownSymbol { symbol: "X".into() });
        assert_eq!((e.position.line, e.position.column), (1, 6));

        let e = err("(+ R\n   (S P V))");
        assert!(
            matches!(e.kind, ParseErrorKind::Arity { expected: 1, .. }),
            "{e}"
        );
        assert_eq!((e.position.line, e.position.column), (2, 9));

        let e = err("(- R)");
        assert!(
            matches!(
                e.kind,
                ParseErrorKind::Arity {
                    expected: 2,
                    found: 1,
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(e.position.column, 1);

        assert!(matches!(
            err("(+ R (S P)").kind,
            ParseErrorKind::Unclosed { .. }
        ));
        assert!(matches!(err("R)").kind, ParseErrorKind::Trailing));
        assert!(matches!(err(")").kind, ParseErrorKind::UnexpectedClose));
        assert!(matches!(err("").kind, ParseErrorKind::Empty));
        assert!(matches!(
            err("  ; only a comment").kind,
            ParseErrorKind::Empty
        ));
        assert!(matches!(
            err("()").kind,
            ParseErrorKind::MissingOperator { .. }
        ));
        assert!(matches!(
            err("(R)").kind,
            ParseErrorKind::TerminalInParens { .. }
        ));
        assert!(matches!(err("+").kind, ParseErrorKind::BareOperator { .. }));
        assert!(matches!(
            err("1e999").kind,
            ParseErrorKind::BadNumber { .. }
        ));
        assert!(matches!(
            err("(* P 1e-400)").kind,
            ParseErrorKind::Underflow { .. }
        ));
        assert!(matches!(
            err("1.2.3").kind,
            ParseErrorKind::BadNumber { .. }
        ));
        assert!(matches!(
            err("(+ R nan)").kind,
            ParseErrorKind::UnknownSymbol { .. }
        ));
        assert!(matches!(
            err("(+ R \u{1}P)").kind,
            ParseErrorKind::BadChar { .. }
        ));
        assert_eq!(
            err("(+ R X)").to_string(),
            "line 1, column 6: unknown symbol `X`"
        );
    }

    #[test]
    fn deep_nesting_parses_and_prints_without_recursion() {
        let depth = 1_000_000;
        let src = format!("{}R{}", "(S ".repeat(depth), ")".repeat(depth));
        let tree = parse(&src).unwrap();
        assert_eq!(tree.len(), depth + 1);
        assert_eq!(print(&tree), src);
    }
}
