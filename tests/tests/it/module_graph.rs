//! A crate's modules and the modules each one imports, read from its source.
//!
//! Each file is read as Rust tokens (comments dropped, so prose may name
//! anything) and every module path it mentions is resolved to the file
//! module it names: `use crate::sim::plant::Plant`, `super::Scenario`, a
//! child module named without `self::`, groups like `crate::sim::{a, b}`.
//! Inline modules (`mod tests { … }`) and `tests.rs` files are skipped: test
//! code may reach anywhere. `architecture.rs` states the rules over this graph.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use proc_macro2::{Delimiter, TokenStream, TokenTree};

/// A module path inside a crate, `[]` being the crate root.
pub type ModPath = Vec<String>;

/// One source file of a crate: its module path and its tokens.
#[derive(Debug)]
pub struct SourceFile {
    /// The file, relative to the crate's `src/`.
    pub file: PathBuf,
    /// Its module path (`sim/plant.rs` → `["sim", "plant"]`, `sim/mod.rs` → `["sim"]`).
    pub module: ModPath,
    /// Its tokens, comments dropped.
    pub tokens: TokenStream,
}

/// Every `.rs` file below `src`, parsed into tokens.
pub fn read_crate(src: &Path) -> Vec<SourceFile> {
    let mut files = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let mut entries: Vec<_> = fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("a directory entry").path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs")
                && path.file_name().is_some_and(|n| n != "tests.rs")
            {
                // `tests.rs` files are unit tests (`#[cfg(test)] mod tests;`), which may reach anywhere.
                let text =
                    fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                let tokens = TokenStream::from_str(&text)
                    .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
                let file = path.strip_prefix(src).expect("below src").to_path_buf();
                files.push(SourceFile {
                    module: module_of(&file),
                    file,
                    tokens,
                });
            }
        }
    }
    files.sort_by(|a, b| a.file.cmp(&b.file));
    files
}

fn module_of(file: &Path) -> ModPath {
    let mut parts: ModPath = file
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The module paths each file mentions, resolved against the crate's modules
/// (the longest prefix that is a file module), without the file itself.
pub fn imports(files: &[SourceFile]) -> BTreeMap<ModPath, BTreeSet<ModPath>> {
    let known: BTreeSet<ModPath> = files.iter().map(|f| f.module.clone()).collect();
    let mut graph = BTreeMap::new();
    for f in files {
        let mut paths = Vec::new();
        collect_paths(f.tokens.clone(), &[], &mut paths);
        let mut targets = BTreeSet::new();
        for path in paths {
            if let Some(absolute) = absolute(&f.module, is_dir_module(&f.file), &path, &known)
                && let Some(target) = longest_known(&absolute, &known)
                && target != f.module
            {
                targets.insert(target);
            }
        }
        graph.insert(f.module.clone(), targets);
    }
    graph
}

fn is_dir_module(file: &Path) -> bool {
    matches!(
        file.file_name().and_then(|n| n.to_str()),
        Some("mod.rs" | "lib.rs" | "main.rs")
    )
}

/// Resolves a path as written in `module` to a path from the crate root, or
/// `None` if it names nothing of this crate.
fn absolute(
    module: &ModPath,
    dir_module: bool,
    path: &[String],
    known: &BTreeSet<ModPath>,
) -> Option<ModPath> {
    let (first, rest) = path.split_first()?;
    // The module that `self` names, and its parent for `super`.
    let here = module.clone();
    let mut out = match first.as_str() {
        "crate" => Vec::new(),
        "self" => here,
        "super" => {
            let mut m = here;
            m.pop()?;
            m
        }
        name => {
            // A child module named without `self::` (only a directory module has children).
            let mut child = here;
            child.push(name.to_string());
            if dir_module && known.contains(&child) {
                return Some(child.into_iter().chain(rest.iter().cloned()).collect());
            }
            return None;
        }
    };
    let mut rest = rest.iter().peekable();
    while rest.peek().is_some_and(|s| *s == "super") {
        out.pop()?;
        rest.next();
    }
    out.extend(rest.cloned());
    Some(out)
}

fn longest_known(path: &ModPath, known: &BTreeSet<ModPath>) -> Option<ModPath> {
    (1..=path.len())
        .rev()
        .map(|n| path[..n].to_vec())
        .find(|p| known.contains(p))
}

/// Every `a::b::c` path in `tokens` (with `use` groups expanded), prefixed by `prefix`.
fn collect_paths(tokens: TokenStream, prefix: &[String], out: &mut Vec<Vec<String>>) {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    let mut i = 0;
    while i < tokens.len() {
        match &tokens[i] {
            // An inline module (`mod tests { … }`) is test or private code: skipped.
            _ if is_inline_module(&tokens, i) => i += 3,
            TokenTree::Ident(id) if is_path_start(&tokens, i) => {
                let mut path = prefix.to_vec();
                path.push(id.to_string());
                let mut j = i + 1;
                loop {
                    if !is_colon2(&tokens, j) {
                        break;
                    }
                    match tokens.get(j + 2) {
                        Some(TokenTree::Ident(next)) => {
                            path.push(next.to_string());
                            j += 3;
                        }
                        Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
                            // A `use` group: every member is a path below `path`.
                            for member in split_commas(g.stream()) {
                                collect_paths(member, &path, out);
                            }
                            j += 3;
                            break;
                        }
                        _ => break,
                    }
                }
                out.push(path);
                i = j;
            }
            TokenTree::Group(g) => {
                collect_paths(g.stream(), &[], out);
                i += 1;
            }
            _ => i += 1,
        }
    }
    // A `use` group member may be a lone name (`{a, b as c}`): it is a path too.
    if !prefix.is_empty()
        && let Some(TokenTree::Ident(id)) = tokens.first()
        && !is_colon2(&tokens, 1)
    {
        let mut path = prefix.to_vec();
        path.push(id.to_string());
        out.push(path);
    }
}

/// Whether `mod NAME { … }` starts at `i`.
fn is_inline_module(tokens: &[TokenTree], i: usize) -> bool {
    matches!(
        (tokens.get(i), tokens.get(i + 1), tokens.get(i + 2)),
        (Some(TokenTree::Ident(m)), Some(TokenTree::Ident(_)), Some(TokenTree::Group(g)))
            if m == "mod" && g.delimiter() == Delimiter::Brace
    )
}

/// Whether an identifier at `i` starts a path: it is followed by `::` and not preceded by `::`.
fn is_path_start(tokens: &[TokenTree], i: usize) -> bool {
    let preceded = i >= 2 && is_colon2(tokens, i - 2);
    !preceded && is_colon2(tokens, i + 1)
}

fn is_colon2(tokens: &[TokenTree], i: usize) -> bool {
    matches!(
        (tokens.get(i), tokens.get(i + 1)),
        (Some(TokenTree::Punct(a)), Some(TokenTree::Punct(b)))
            if a.as_char() == ':' && b.as_char() == ':'
    )
}

fn split_commas(stream: TokenStream) -> Vec<TokenStream> {
    let mut parts = vec![Vec::new()];
    for t in stream {
        match &t {
            TokenTree::Punct(p) if p.as_char() == ',' => parts.push(Vec::new()),
            _ => parts.last_mut().expect("one part").push(t),
        }
    }
    parts
        .into_iter()
        .filter(|p| !p.is_empty())
        .map(|p| p.into_iter().collect())
        .collect()
}

/// The pairs of file modules that import each other.
pub fn mutual_imports(graph: &BTreeMap<ModPath, BTreeSet<ModPath>>) -> Vec<(ModPath, ModPath)> {
    let mut pairs = Vec::new();
    for (a, targets) in graph {
        for b in targets {
            if a < b && graph.get(b).is_some_and(|t| t.contains(a)) {
                pairs.push((a.clone(), b.clone()));
            }
        }
    }
    pairs
}

/// The first-level rooms' graph (a file's imports lifted to `path[0]`), without self-edges and the root.
pub fn room_graph(
    graph: &BTreeMap<ModPath, BTreeSet<ModPath>>,
) -> BTreeMap<String, BTreeSet<String>> {
    let mut rooms: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (from, targets) in graph {
        let Some(room) = from.first() else { continue };
        let entry = rooms.entry(room.clone()).or_default();
        for t in targets {
            if let Some(to) = t.first()
                && to != room
            {
                entry.insert(to.clone());
            }
        }
    }
    rooms
}

/// A cycle in a graph of rooms, if there is one.
pub fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    // Iterative depth-first search with colours: 1 on the stack, 2 done.
    let mut colour: BTreeMap<&str, u8> = BTreeMap::new();
    for start in graph.keys() {
        if colour.contains_key(start.as_str()) {
            continue;
        }
        let mut stack: Vec<(&str, Vec<&str>)> =
            vec![(start, graph[start].iter().map(String::as_str).collect())];
        colour.insert(start, 1);
        while let Some((node, pending)) = stack.last_mut() {
            let node = *node;
            match pending.pop() {
                Some(next) => match colour.get(next) {
                    Some(1) => {
                        let mut cycle: Vec<String> = stack
                            .iter()
                            .map(|(n, _)| n.to_string())
                            .skip_while(|n| n != next)
                            .collect();
                        cycle.push(next.to_string());
                        return Some(cycle);
                    }
                    Some(_) => {}
                    None => {
                        colour.insert(next, 1);
                        let children = graph
                            .get(next)
                            .map(|s| s.iter().map(String::as_str).collect())
                            .unwrap_or_default();
                        stack.push((next, children));
                    }
                },
                None => {
                    colour.insert(node, 2);
                    stack.pop();
                }
            }
        }
    }
    None
}

/// Every identifier path of the file's own code (inline modules skipped), as `a::b::c` text.
pub fn code_paths(f: &SourceFile) -> Vec<String> {
    let mut paths = Vec::new();
    collect_paths(f.tokens.clone(), &[], &mut paths);
    paths.into_iter().map(|p| p.join("::")).collect()
}

/// Every identifier of the file's own code (inline modules skipped).
pub fn identifiers(f: &SourceFile) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![f.tokens.clone()];
    while let Some(stream) = stack.pop() {
        let tokens: Vec<TokenTree> = stream.into_iter().collect();
        let mut i = 0;
        while i < tokens.len() {
            match &tokens[i] {
                _ if is_inline_module(&tokens, i) => {
                    i += 3;
                    continue;
                }
                TokenTree::Ident(id) => out.push(id.to_string()),
                TokenTree::Group(g) => stack.push(g.stream()),
                _ => {}
            }
            i += 1;
        }
    }
    out
}
