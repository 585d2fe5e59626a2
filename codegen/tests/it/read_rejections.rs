//! The reader rejects text outside the emitted subset, and its message names
//! the construct and the line where it is.

use codegen::parse;
use codegen::rust::emit::{EmitOptions, Provenance, emit};
use codegen::rust::read::{ReadError, read_module};

/// A module using every kind of statement: arithmetic, `I`, a delay, `sin`,
/// protected division and `C`.
fn base() -> String {
    let tree = parse("(+ (* 27 (- R P)) (I (U (S V)) (/ C 2) A))").unwrap();
    let options = EmitOptions {
        name: "base".to_string(),
        control_min: -10.0,
        control_max: 10.0,
        provenance: Provenance {
            tool: "servogp test".to_string(),
            ..Provenance::default()
        },
    };
    emit(&tree, &options).unwrap()
}

/// The 1-based line of the first line containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no line contains {needle:?} in\n{text}"))
        + 1
}

/// Replaces `old` (which must occur) with `new`.
fn edit(old: &str, new: &str) -> String {
    let text = base();
    assert!(text.contains(old), "{old:?} not in\n{text}");
    text.replacen(old, new, 1)
}

/// Reads `text`, expecting an error at the line holding `at` whose message
/// contains every fragment.
fn rejects(text: &str, at: &str, fragments: &[&str]) -> ReadError {
    let err = read_module(text).expect_err("the text should be rejected");
    let message = err.to_string();
    let line = line_of(text, at);
    assert!(
        message.starts_with(&format!("line {line}")),
        "expected line {line} ({at:?}) in {message:?}"
    );
    for fragment in fragments {
        assert!(
            message.contains(fragment),
            "{fragment:?} not in {message:?}"
        );
    }
    err
}

#[test]
fn the_base_module_reads() {
    let module = read_module(&base()).unwrap();
    assert_eq!(
        module.tree.to_string(),
        "(+ (* 27 (- R P)) (I (U (S V)) (/ C 2) A))"
    );
}

#[test]
fn a_loop_is_rejected() {
    let text = edit(
        "let c = self.c;",
        "let c = self.c;\n        for _i in 0..3 {}",
    );
    rejects(
        &text,
        "for _i",
        &["`for` loop", "outside the emitted subset"],
    );
}

#[test]
fn another_operator_is_rejected() {
    let text = edit("let sub_3 = r - p;", "let sub_3 = r % p;");
    rejects(&text, "r % p", &["operator `%`"]);
}

#[test]
fn a_call_other_than_sin_is_rejected() {
    let text = edit("sin(v)", "cos(v)");
    rejects(&text, "cos(v)", &["call to `cos`"]);
}

#[test]
fn sin_with_two_arguments_is_an_arity_error() {
    let text = edit("sin(v)", "sin(v, p)");
    let err = rejects(&text, "sin(v, p)", &["`sin` takes 1 argument(s), found 2"]);
    assert!(matches!(err, ReadError::Arity { .. }));
}

#[test]
fn an_unknown_identifier_is_rejected() {
    let text = edit("let sub_3 = r - p;", "let sub_3 = r - q;");
    let err = rejects(&text, "r - q", &["unknown identifier `q`"]);
    assert!(matches!(err, ReadError::UnknownIdentifier { .. }));
}

#[test]
fn shadowing_is_rejected() {
    let text = edit(
        "let mul_1 = 27.0 * sub_3;",
        "let sub_3 = r - p;\n        let mul_1 = 27.0 * sub_3;",
    );
    let second = line_of(&text, "let mul_1") - 1;
    let err = read_module(&text).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "line {second}: `let sub_3` shadows the `sub_3` defined at line {}",
            line_of(&text, "let sub_3")
        )
    );
}

#[test]
fn a_value_used_twice_is_rejected() {
    let text = edit("let add_0 = mul_1 + if_6;", "let add_0 = mul_1 + mul_1;");
    rejects(&text, "mul_1 + mul_1", &["`mul_1` is used a second time"]);
}

#[test]
fn an_unused_value_is_rejected() {
    let text = edit(
        "let c = self.c;",
        "let c = self.c;\n        let extra = r + p;",
    );
    rejects(&text, "let extra", &["`extra` is never used"]);
}

#[test]
fn a_method_call_is_rejected() {
    let text = edit("sin(v)", "v.sin()");
    rejects(&text, "v.sin()", &["method call `.sin()`"]);
}

#[test]
fn a_macro_statement_is_rejected() {
    let text = edit(
        "let c = self.c;",
        "let c = self.c;\n        println!(\"cycle\");",
    );
    rejects(&text, "println!", &["macro invocation `println!`"]);
}

#[test]
fn an_extra_item_is_rejected() {
    let text = format!("{}\nfn helper() {{}}\n", base());
    rejects(&text, "fn helper", &["function `helper`"]);
}

#[test]
fn the_sin_hook_must_be_the_emitted_one_and_only_once() {
    // std's sine is not the interpreter's: the reader refuses it.
    let text = edit("libm::sin(x)", "x.sin()");
    rejects(
        &text,
        "fn sin",
        &["the `sin` hook", "differs from the emitted form"],
    );
    let text = format!(
        "{}\nfn sin(x: f64) -> f64 {{\n    libm::sin(x)\n}}\n",
        base()
    );
    let second = text.rfind("fn sin").unwrap();
    let line = text[..second].matches('\n').count() + 1;
    let err = read_module(&text).expect_err("a second hook").to_string();
    assert!(
        err.starts_with(&format!("line {line}")),
        "line {line}: {err}"
    );
    assert!(err.contains("a second `fn sin`"), "{err}");
}

#[test]
fn a_use_declaration_is_rejected() {
    let text = edit(
        "/// The controller's name.",
        "use core::f64;\n\n/// The controller's name.",
    );
    rejects(&text, "use core::f64;", &["`use` declaration"]);
}

#[test]
fn a_missing_step_is_reported_at_the_impl() {
    let text = base();
    let start = text.find("    /// Runs one control cycle").unwrap();
    let end =
        text[start..].find("        u\n    }\n").unwrap() + start + "        u\n    }\n".len();
    let text = format!("{}{}", &text[..start], &text[end..]);
    rejects(&text, "impl Controller {", &["missing `pub fn step`"]);
}

#[test]
fn an_integer_literal_is_rejected() {
    let text = edit("27.0 * sub_3", "27 * sub_3");
    rejects(&text, "27 * sub_3", &["integer literal `27`"]);
}

#[test]
fn a_delay_read_without_its_write_is_rejected() {
    let text = edit("self.z[0] = sin_8;", "self.z[1] = sin_8;");
    rejects(
        &text,
        "let delay_7",
        &["delay state", "not followed by `self.z[0] = ..;`"],
    );
}

#[test]
fn a_state_array_of_the_wrong_length_is_rejected() {
    let text = edit("z: [f64; 1]", "z: [f64; 2]");
    rejects(
        &text,
        "pub struct Controller",
        &["`z` has 2 slot(s)", "1 `U` node(s)"],
    );
}

#[test]
fn a_type_annotation_is_rejected() {
    let text = edit("let sub_3 = r - p;", "let sub_3: f64 = r - p;");
    rejects(&text, "let sub_3: f64", &["type annotation"]);
}

#[test]
fn a_wrong_protected_division_is_rejected() {
    let text = edit("{ c / 2.0 }", "{ c / 3.0 }");
    rejects(&text, "c / 3.0", &["protected division"]);
}

#[test]
fn an_if_of_another_shape_is_rejected() {
    let text = edit("if delay_7 > 0.0", "if delay_7 >= 0.0");
    rejects(&text, "if delay_7 >= 0.0", &["`if` expression"]);
}

#[test]
fn an_edited_reset_is_rejected() {
    let text = edit("*self = Self::new();", "self.c = 0.0;");
    rejects(
        &text,
        "pub fn reset",
        &["`pub fn reset`", "differs from the emitted form"],
    );
}

#[test]
fn a_statement_after_the_result_is_rejected() {
    let text = edit(
        "        u\n    }\n",
        "        u;\n        self.c = 1.0;\n        u\n    }\n",
    );
    rejects(
        &text,
        "        u;",
        &["the result `u` as the last expression"],
    );
}

#[test]
fn invalid_rust_is_a_syntax_error_with_line_and_column() {
    let text = edit("let sub_3 = r - p;", "let sub_3 = r - p");
    let err = read_module(&text).unwrap_err();
    let ReadError::Syntax { line, column, .. } = &err else {
        panic!("expected a syntax error, got {err}");
    };
    // The missing `;` is noticed at the next statement.
    assert_eq!(*line, line_of(&text, "let sub_3") + 1, "{err}");
    assert!(*column > 1, "{err}");
    assert!(err.to_string().contains("not valid Rust"), "{err}");
}

#[test]
fn docs_may_change_but_not_code() {
    // Doc comments are not part of the subset's meaning.
    let text = edit(
        "/// Returns to the state before the first cycle.",
        "/// Starts over.",
    );
    assert!(read_module(&text).is_ok());
}
