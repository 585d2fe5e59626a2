//! The folded tree as Graphviz DOT text, for anyone who wants to lay it out
//! with Graphviz (the figures themselves need none).
//!
//! The structure is the figure's: the main tree's boxes are nodes `n0 …`,
//! each shared definition `Sk` is a cluster of nodes `sk_0 …` under its
//! name, a reference is a dashed box joined to its definition by a dotted
//! edge (which does not constrain the layout), and a folded subtree is a
//! note saying what it hides. Constants keep every digit. Labels are
//! quoted with `"` and `\` escaped, so any controller label is valid DOT.

use std::fmt::Write as _;

use codegen::Canonical;
use codegen::lang::sexpr::format_constant;

use super::fold::{Folded, Shown};
use super::kind::Kind;
use super::layout::parents;

/// The DOT text of a raw tree.
pub fn raw(title: &str, folded: &Folded) -> String {
    let mut out = header(title);
    write_folded(&mut out, folded);
    out.push_str("}\n");
    out
}

/// The DOT text of a simplified form: the linear part as one box (the
/// difference equation) above the nonlinear remainder `N`, if any.
pub fn simplified(title: &str, canon: &Canonical, nonlinear: Option<&Folded>) -> String {
    let mut out = header(title);
    let equation = canon.difference_equation();
    let first_line = equation.lines().next().unwrap_or_default();
    let _ = writeln!(
        out,
        "  linear [label={}, shape=box, fillcolor=\"{}\"];",
        quote(first_line),
        hex(Kind::LinearTerm)
    );
    if let Some(folded) = nonlinear {
        write_folded(&mut out, folded);
        out.push_str("  linear -> n0 [label=\"N\", style=dashed];\n");
    }
    out.push_str("}\n");
    out
}

fn header(title: &str) -> String {
    format!(
        "digraph tree {{\n  graph [label={}, labelloc=t, fontname=\"sans-serif\"];\n  \
         node [fontname=\"monospace\", style=filled, color=\"#404040\"];\n  \
         edge [arrowhead=none, color=\"#8A8A8A\"];\n",
        quote(title)
    )
}

/// The main tree, then each definition as a cluster, then the dotted edges
/// from references to their definitions.
fn write_folded(out: &mut String, folded: &Folded) {
    write_tree(out, "n", &folded.main, "  ");
    for d in &folded.definitions {
        let _ = writeln!(out, "  subgraph cluster_s{} {{", d.number);
        let name = format!(
            "S{} ({} nodes, occurs {}×)",
            d.number, d.nodes, d.occurrences
        );
        let _ = writeln!(out, "    label={};", quote(&name));
        write_tree(out, &format!("s{}_", d.number), &d.boxes, "    ");
        out.push_str("  }\n");
    }
    let prefixes = std::iter::once("n".to_string())
        .chain(folded.definitions.iter().map(|d| format!("s{}_", d.number)));
    for (prefix, boxes) in prefixes.zip(folded.trees()) {
        for (i, shown) in boxes.iter().enumerate() {
            if let Shown::Shared { number, .. } = shown {
                let _ = writeln!(
                    out,
                    "  {prefix}{i} -> s{number}_0 [style=dotted, arrowhead=normal, constraint=false];"
                );
            }
        }
    }
}

/// The boxes of one tree as nodes `PREFIXi` and their edges.
fn write_tree(out: &mut String, prefix: &str, boxes: &[Shown], indent: &str) {
    for (i, shown) in boxes.iter().enumerate() {
        let label = match shown {
            Shown::Folded { nodes, levels } => format!("⋯ {nodes} nodes\n{levels} levels"),
            other => other.label(format_constant),
        };
        let kind = shown.kind();
        let _ = writeln!(
            out,
            "{indent}{prefix}{i} [label={}, shape={}, style=\"{}\", fillcolor=\"{}\"];",
            quote(&label),
            shape(kind),
            style(kind),
            hex(kind)
        );
    }
    let arities: Vec<usize> = boxes.iter().map(Shown::arity).collect();
    for (i, parent) in parents(&arities).into_iter().enumerate() {
        if let Some(p) = parent {
            let _ = writeln!(out, "{indent}{prefix}{p} -> {prefix}{i};");
        }
    }
}

fn shape(kind: Kind) -> &'static str {
    match kind {
        Kind::Function => "ellipse",
        Kind::Delay => "hexagon",
        Kind::Terminal | Kind::Constant | Kind::Shared | Kind::LinearTerm => "box",
        Kind::Folded => "note",
    }
}

fn style(kind: Kind) -> &'static str {
    match kind {
        Kind::Constant => "filled,rounded",
        Kind::Shared => "filled,dashed",
        _ => "filled",
    }
}

fn hex(kind: Kind) -> String {
    let c = kind.fill();
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// A DOT string literal: quoted, with `\`, `"` and line breaks escaped.
fn quote(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_quoted_and_escaped() {
        assert_eq!(quote(r#"a "b" \c"#), r#""a \"b\" \\c""#);
        assert_eq!(quote("x\ny"), r#""x\ny""#);
    }

    #[test]
    fn a_shared_subtree_is_a_cluster_its_references_point_at() {
        let x = "(* (- R P) (+ V 3.25))";
        let tree = codegen::parse(&format!("(+ {x} (S {x}))")).unwrap();
        let dot = raw("t \"q\"", &super::super::fold::fold(&tree, 12, 5));
        assert!(dot.starts_with("digraph tree {\n  graph [label=\"t \\\"q\\\"\""));
        assert!(dot.contains("subgraph cluster_s1 {"));
        assert!(dot.contains("n1 -> s1_0 [style=dotted"));
        assert!(dot.contains("label=\"3.25\""));
        assert_eq!(dot.matches('{').count(), dot.matches('}').count());
    }
}
