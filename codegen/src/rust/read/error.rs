//! What the reader says when a module is not one the emitter writes: the
//! construct and its line.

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

pub(super) fn unsupported(line: usize, construct: String, detail: &str) -> ReadError {
    ReadError::Unsupported {
        line,
        construct,
        detail: detail.to_string(),
    }
}

/// A text that is not valid Rust, at `span`.
pub(super) fn syntax_error(span: proc_macro2::Span, message: String) -> ReadError {
    let start = span.start();
    ReadError::Syntax {
        line: start.line,
        column: start.column + 1,
        message,
    }
}
