//! Data-driven simplifier cases: `simplify_cases/*.txt` hold blocks of
//! `input:` / `expected:` lines (`#` starts a comment). Every case is checked
//! three ways: the printed canonical form matches `expected`, simplifying
//! again changes nothing, and the simplified tree behaves like the input on
//! a fixed input sequence (which includes exact zeros, so protected division
//! and `x/x` are exercised) from the first cycle on.
//!
//! With `UPDATE_EXPECT=1` (the variable that blesses every snapshot, see
//! `testkit::update_expect`) the runner rewrites the expectations in place
//! and prints a unified diff instead of failing on a mismatch.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use codegen::{Interpreter, Signal, parse, simplify};
use rand::SeedableRng;
use testkit::TestRng;
use testkit::classify::close;
use testkit::inputs::finite_inputs;

/// One case, with the line numbers of its parts (1-based).
struct Case {
    input: String,
    input_line: usize,
    expected: Option<(String, usize)>,
}

fn case_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/it/simplify_cases");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "txt"))
        .collect();
    files.sort();
    files
}

/// Splits a case file into cases; a malformed file is a test failure naming the line.
fn parse_cases(path: &Path, text: &str) -> Vec<Case> {
    let mut cases: Vec<Case> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        if let Some(rest) = trimmed.strip_prefix("input:") {
            cases.push(Case {
                input: rest.trim().to_string(),
                input_line: n,
                expected: None,
            });
        } else if let Some(rest) = trimmed.strip_prefix("expected:") {
            let case = cases.last_mut().unwrap_or_else(|| {
                panic!("{}:{n}: `expected:` before any `input:`", path.display())
            });
            assert!(
                case.expected.is_none(),
                "{}:{n}: second `expected:` for one input",
                path.display()
            );
            case.expected = Some((rest.trim().to_string(), n));
        } else {
            panic!(
                "{}:{n}: expected `input:`, `expected:`, a comment or a blank line, found {trimmed:?}",
                path.display()
            );
        }
    }
    cases
}

#[test]
fn simplifier_cases() {
    let bless = testkit::update_expect();
    let inputs = finite_inputs(&mut TestRng::seed_from_u64(0x2545_f491_4f6c_dd1d), 64);
    assert!(
        Signal::ALL
            .iter()
            .all(|&signal| inputs.iter().any(|s| s.get(signal) == 0.0)),
        "every signal must be exactly 0 in some cycle"
    );
    let mut failures = String::new();
    let mut total = 0usize;
    for path in case_files() {
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let cases = parse_cases(&path, &text);
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut insertions: Vec<(usize, String)> = Vec::new();
        for case in &cases {
            total += 1;
            let at = format!("{}:{}", path.display(), case.input_line);
            let tree = match parse(&case.input) {
                Ok(t) => t,
                Err(e) => {
                    let _ = writeln!(failures, "{at}: input does not parse: {e}");
                    continue;
                }
            };
            let canon = simplify(&tree);
            let got = canon.to_string();
            match &case.expected {
                Some((want, line)) if *want != got => {
                    if bless {
                        lines[line - 1] = format!("expected: {got}");
                    } else {
                        let _ = writeln!(
                            failures,
                            "{at}: {}\n  expected: {want}\n  got:      {got}",
                            case.input
                        );
                    }
                }
                Some(_) => {}
                None if bless => insertions.push((case.input_line, format!("expected: {got}"))),
                None => {
                    let _ = writeln!(failures, "{at}: no `expected:` line (bless to add one)");
                }
            }
            let again = simplify(&canon.to_tree());
            if again != canon || again.to_string() != got {
                let _ = writeln!(failures, "{at}: not idempotent: {got} → {again}");
            }
            let simple = canon.to_tree();
            let (mut a, mut b) = (Interpreter::new(&tree), Interpreter::new(&simple));
            for (k, s) in inputs.iter().enumerate() {
                let (ya, yb) = (a.eval(s), b.eval(s));
                if !close(ya, yb) {
                    let _ = writeln!(
                        failures,
                        "{at}: behaviour differs at k = {k}: original {ya}, simplified {yb}"
                    );
                    break;
                }
            }
        }
        if bless {
            for (after, line) in insertions.into_iter().rev() {
                lines.insert(after, line);
            }
            let mut new_text = lines.join("\n");
            new_text.push('\n');
            if new_text != text {
                let diff = similar::TextDiff::from_lines(&text, &new_text);
                let name = path.display().to_string();
                // Straight to the stream: the test harness captures `println!`.
                let shown = format!("{}", diff.unified_diff().header(&name, &name));
                let _ = std::io::stderr().write_all(shown.as_bytes());
                std::fs::write(&path, &new_text)
                    .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
            }
        }
    }
    assert!(
        total >= 40,
        "only {total} simplifier cases; the suite needs at least 40"
    );
    assert!(failures.is_empty(), "simplifier case failures:\n{failures}");
}
