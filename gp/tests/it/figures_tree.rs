//! `servogp tree` through the real binary: the six files it promises, node
//! kinds counted in the SVGs (boxes carry `series-node-KIND` classes), a
//! repeated subtree drawn once and referenced, folding at the depth limit,
//! valid-looking DOT, a tree a million levels deep, and clear errors.

use std::path::Path;
use std::time::{Duration, Instant};

use serde_json::Value;

use crate::common::{json_of, servogp, servogp_ok};

const FORMS: [&str; 2] = ["tree-raw", "tree-simplified"];

/// Runs `servogp tree --json ARGS --out DIR/out` and returns the report.
fn tree_json(args: &[&str], dir: &Path) -> Value {
    let out = dir.join("out");
    let out = out.to_str().expect("temporary paths are UTF-8");
    let mut all = vec!["tree", "--json", "--out", out];
    all.extend_from_slice(args);
    json_of(&servogp_ok(&all, dir))
}

/// How many elements of the SVG carry the class `series-CLASS`.
fn count_class(svg_path: &Path, class: &str) -> usize {
    let text = std::fs::read_to_string(svg_path).expect("the SVG is readable");
    let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
    let wanted = format!("series-{class}");
    doc.descendants()
        .filter(|n| {
            n.attribute("class")
                .is_some_and(|c| c.split_whitespace().any(|w| w == wanted))
        })
        .count()
}

fn svg(dir: &Path, form: &str) -> std::path::PathBuf {
    dir.join("out").join(format!("{form}.svg"))
}

fn read_dot(dir: &Path, form: &str) -> String {
    std::fs::read_to_string(dir.join("out").join(format!("{form}.dot"))).expect("the DOT file")
}

#[test]
fn tree_writes_every_file_and_draws_each_node_of_a_small_tree() {
    let dir = tempfile::tempdir().unwrap();
    let report = tree_json(&["--expr", "(- (* 600 (- R P)) (* 40 V))"], dir.path());
    for form in FORMS {
        for ext in ["svg", "png", "dot"] {
            let path = dir.path().join("out").join(format!("{form}.{ext}"));
            let meta = std::fs::metadata(&path).unwrap_or_else(|_| panic!("{path:?} written"));
            assert!(meta.len() > 0, "{path:?} is empty");
        }
        let dot = read_dot(dir.path(), form);
        assert!(dot.starts_with("digraph"), "{form}.dot: {dot}");
        assert_eq!(dot.matches('{').count(), dot.matches('}').count());
        assert!(dot.trim_end().ends_with('}'));
    }
    let raw = &report["raw"];
    assert_eq!(
        (raw["nodes"].as_u64(), raw["depth"].as_u64()),
        (Some(9), Some(4))
    );
    assert_eq!(
        (raw["shared"].as_u64(), raw["folded"].as_u64()),
        (Some(0), Some(0))
    );
    assert!(raw["svg"].as_str().unwrap().ends_with("tree-raw.svg"));
    // Counted by hand: R P V, 600 40, and - * - *.
    let raw_svg = svg(dir.path(), "tree-raw");
    assert_eq!(count_class(&raw_svg, "node-terminal"), 3);
    assert_eq!(count_class(&raw_svg, "node-constant"), 2);
    assert_eq!(count_class(&raw_svg, "node-function"), 4);
    assert_eq!(count_class(&raw_svg, "node-shared"), 0);
    // Simplified it is affine: 600·R − 600·P − 40·V as three terms, no tree.
    let simplified_svg = svg(dir.path(), "tree-simplified");
    assert_eq!(count_class(&simplified_svg, "linear-term"), 3);
    assert_eq!(count_class(&simplified_svg, "node-function"), 0);
    assert_eq!(report["linear_terms"].as_u64(), Some(3));
    assert!(read_dot(dir.path(), "tree-simplified").contains("600·R[k]"));
}

#[test]
fn tree_draws_a_repeated_subtree_once_and_refers_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let x = "(* (- R P) (+ V 3))";
    let expr = format!("(+ (S {x}) (U {x}))");
    let report = tree_json(&["--expr", &expr], dir.path());
    let raw = &report["raw"];
    assert_eq!(raw["shared"].as_u64(), Some(1));
    assert_eq!(raw["references"].as_u64(), Some(2));
    let raw_svg = svg(dir.path(), "tree-raw");
    assert_eq!(count_class(&raw_svg, "node-shared"), 2);
    // The definition is drawn once: R P V, not twice.
    assert_eq!(count_class(&raw_svg, "node-terminal"), 3);
    assert!(read_dot(dir.path(), "tree-raw").contains("subgraph cluster_s1 {"));
    // Above the threshold of 7 nodes nothing is shared.
    let report = tree_json(&["--expr", &expr, "--share-min", "8"], dir.path());
    assert_eq!(report["raw"]["shared"].as_u64(), Some(0));
    assert_eq!(count_class(&raw_svg, "node-terminal"), 6);
}

#[test]
fn tree_folds_what_lies_below_the_depth_limit() {
    let dir = tempfile::tempdir().unwrap();
    let expr = format!("(+ {}R{} 1)", "(S ".repeat(20), ")".repeat(20));
    let report = tree_json(&["--expr", &expr, "--max-depth", "5"], dir.path());
    let raw = &report["raw"];
    // Depths 1–4 drawn (+, 1 and three S); the S chain from depth 5 folded.
    assert_eq!(raw["folded"].as_u64(), Some(1));
    assert_eq!(raw["folded_nodes"].as_u64(), Some(23 - 5));
    assert_eq!(raw["boxes"].as_u64(), Some(6));
    assert_eq!(count_class(&svg(dir.path(), "tree-raw"), "node-folded"), 1);
    assert!(read_dot(dir.path(), "tree-raw").contains("⋯ 18 nodes"));
}

#[test]
fn tree_of_a_million_levels_finishes_in_seconds() {
    let dir = tempfile::tempdir().unwrap();
    let n = 1_000_000;
    let mut expr = String::with_capacity(4 * n + 1);
    for _ in 0..n {
        expr.push_str("(U ");
    }
    expr.push('R');
    expr.extend(std::iter::repeat_n(')', n));
    let file = dir.path().join("deep.sexp");
    std::fs::write(&file, expr).unwrap();
    let started = Instant::now();
    let report = tree_json(&["--expr-file", file.to_str().unwrap()], dir.path());
    let elapsed = started.elapsed();
    let raw = &report["raw"];
    assert_eq!(raw["nodes"].as_u64(), Some(1_000_001));
    assert_eq!(raw["depth"].as_u64(), Some(1_000_001));
    assert_eq!(raw["boxes"].as_u64(), Some(12));
    assert_eq!(raw["folded"].as_u64(), Some(1));
    // Simplified it is one linear term, R delayed a million cycles.
    assert_eq!(report["linear_terms"].as_u64(), Some(1));
    assert!(read_dot(dir.path(), "tree-simplified").contains("R[k-1000000]"));
    // About 2 s on one core; the bound leaves room for a busy machine.
    assert!(elapsed < Duration::from_secs(30), "took {elapsed:?}");
}

#[test]
fn tree_rejects_bad_input_with_a_message_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["--expr", "(+ R"], "--expr"),
        (&["--expr", "(+ R Q)"], "--expr"),
        (&["--expr-file", "missing.sexp"], "missing.sexp"),
        (&["--expr", "R", "--max-depth", "0"], "--max-depth"),
        (&["--expr", "R", "--share-min", "1"], "--share-min"),
    ];
    for (args, named) in cases {
        let mut all = vec!["tree", "--out", out];
        all.extend_from_slice(args);
        let result = servogp(&all, dir.path());
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(!result.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(named), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    // Nothing was written, not even the folder.
    assert!(!dir.path().join("out").exists());
}
