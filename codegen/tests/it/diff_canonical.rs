//! The canonical diff: equality, the linear table and the nonlinear parts'
//! structure (its algorithm's cases are in `diff_structure`).

use codegen::compare::diff::diff;
use codegen::lang::tree::Signal;
use codegen::parse;
use codegen::simplify::{Canonical, LinearTerm};
use expect_test::expect;

fn term(signal: Signal, delay: u32, coef: f64) -> LinearTerm {
    LinearTerm {
        signal,
        delay,
        coef,
    }
}

fn champion() -> Canonical {
    Canonical {
        constant: 0.5,
        linear: vec![
            term(Signal::R, 0, 27.0),
            term(Signal::P, 0, -27.0),
            term(Signal::P, 1, 3.0),
            term(Signal::V, 0, -0.25),
        ],
        nonlinear: Some(parse("(I (- R P) (S (* 40 V)) (U (S A)))").unwrap()),
    }
}

#[test]
fn identical_forms_are_equal() {
    let d = diff(&champion(), &champion(), "a.rs", "b.rs");
    assert!(d.equal);
    assert!(d.nonlinear_equal);
    assert!(d.structure.is_none());
    let text = d.render();
    assert!(text.contains("the canonical forms are equal"), "{text}");
    assert!(
        text.contains("nonlinear part: identical (11 nodes)"),
        "{text}"
    );
    assert_eq!(text, d.to_string());
}

#[test]
fn a_changed_coefficient_shows_in_the_table() {
    let mut b = champion();
    b.linear[2].coef = 3.5;
    let d = diff(&champion(), &b, "run 1", "run 2");
    assert!(!d.equal);
    assert!(d.nonlinear_equal);
    let row = d
        .terms
        .iter()
        .find(|r| r.signal == Signal::P && r.delay == 1)
        .unwrap();
    assert_eq!(
        (row.a, row.b, row.difference()),
        (Some(3.0), Some(3.5), 0.5)
    );
    expect![[r#"
        A = run 1
        B = run 2
        the canonical forms differ

        linear part, u = Σ coef · z^-d signal (term `1` is the constant):
           term    A      B      B - A
           1       0.5    0.5    0
           R       27     27     0
           P       -27    -27    0
        ~  z^-1 P  3      3.5    0.5
           V       -0.25  -0.25  0

        nonlinear part: identical (11 nodes)
    "#]]
    .assert_eq(&d.render());
}

#[test]
fn terms_on_one_side_only_are_marked() {
    let mut b = champion();
    b.linear.remove(3); // V gone
    b.linear.push(term(Signal::A, 2, 1e-7)); // A z^-2 new
    b.constant = -0.0;
    let d = diff(&champion(), &b, "a", "b");
    assert!(!d.equal);
    let text = d.render();
    let line = |needle: &str| {
        text.lines()
            .find(|l| l.contains(needle))
            .unwrap_or_else(|| panic!("{needle} not in\n{text}"))
            .to_string()
    };
    assert!(line(" V ").starts_with('-'), "{text}");
    assert!(line(" V ").ends_with("0.25"), "{text}");
    assert!(line("z^-2 A").starts_with('+'), "{text}");
    assert!(line("z^-2 A").contains("1e-7"), "{text}");
    // The constant changed from 0.5 to -0.0.
    assert!(line("  1  ").starts_with('~'), "{text}");
}

#[test]
fn a_sign_of_zero_change_is_a_difference() {
    let mut a = champion();
    a.constant = 0.0;
    let mut b = champion();
    b.constant = -0.0;
    assert!(!diff(&a, &b, "a", "b").equal);
}

#[test]
fn a_changed_nonlinear_part_shows_as_a_changed_place() {
    let mut b = champion();
    b.nonlinear = Some(parse("(I (- R P) (S (* 41 V)) (U (S A)))").unwrap());
    let d = diff(&champion(), &b, "a.rs", "b.rs");
    assert!(!d.equal);
    assert!(!d.nonlinear_equal);
    let s = d
        .structure
        .as_ref()
        .expect("both sides have a nonlinear part");
    assert_eq!((s.in_place, s.changed, s.change_count), (10, (1, 1), 1));
    let text = d.render();
    let nonlinear = &text[text.find("nonlinear part").unwrap()..];
    expect![[r#"
        nonlinear part: A 11 nodes, B 11 nodes; in place 10, moved 0, changed 1 of A and 1 of B
        changed at 1 place (operand numbers from the root), most changed first:
          2.1.1  A  1 node  40
                 B  1 node  41
    "#]]
    .assert_eq(nonlinear);
    assert_eq!(d.header() + "\n" + &d.forms(), text);
}

#[test]
fn moved_subtrees_are_listed_with_their_marks() {
    let mut b = champion();
    b.nonlinear = Some(parse("(I (- R P) (U (S A)) (S (* 40 V)))").unwrap());
    let text = diff(&champion(), &b, "a", "b").render();
    let nonlinear = &text[text.find("nonlinear part").unwrap()..];
    expect![[r#"
        nonlinear part: A 11 nodes, B 11 nodes; in place 4, moved 7, changed 0 of A and 0 of B
        moved: 2 subtrees, largest first:
          #1  4 nodes  A 2  B 3  (S (* 40 V))
          #2  3 nodes  A 3  B 2  (U (S A))
    "#]]
    .assert_eq(nonlinear);
}

#[test]
fn a_nonlinear_part_on_one_side_only_is_shown_whole() {
    let mut a = champion();
    a.nonlinear = None;
    let d = diff(&a, &champion(), "linear.rs", "full.rs");
    assert!(!d.equal);
    assert_eq!(d.nonlinear_sizes, (0, 11));
    assert!(d.structure.is_none());
    assert!(
        d.render()
            .contains("nonlinear part: only in B (11 nodes): (I (- R P) (S (* 40 V)) (U (S A)))"),
        "{}",
        d.render()
    );
}
