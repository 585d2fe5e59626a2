//! The architecture invariants of ARCHITECTURE.md, checked on the source:
//! the GP engine knows neither the simulator nor Cranelift, the simulator
//! knows no GP, `codegen` knows no servo, the rooms of each crate import
//! each other without a cycle, no module imports a module that imports
//! it, and all `unsafe` of the JIT is in `jit/native.rs`. A `use` that breaks one of them fails here, naming the file and path.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

use crate::module_graph::{
    ModPath, SourceFile, code_paths, find_cycle, identifiers, imports, mutual_imports, read_crate,
    room_graph,
};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

fn crate_src(name: &str) -> Vec<SourceFile> {
    read_crate(&workspace().join(name).join("src"))
}

fn show(m: &ModPath) -> String {
    if m.is_empty() {
        "crate".to_string()
    } else {
        m.join("::")
    }
}

/// The rooms (first-level modules) each file of room `room` imports, besides its own.
fn rooms_imported_by(files: &[SourceFile], room: &str) -> BTreeMap<PathBuf, BTreeSet<String>> {
    let graph = imports(files);
    files
        .iter()
        .filter(|f| f.module.first().is_some_and(|r| r == room))
        .map(|f| {
            let rooms = graph[&f.module]
                .iter()
                .filter_map(|m| m.first().cloned())
                .filter(|r| r != room)
                .collect();
            (f.file.clone(), rooms)
        })
        .collect()
}

/// Files of `room` whose code names a path starting with one of `forbidden`.
fn forbidden_paths(files: &[SourceFile], room: &str, forbidden: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for f in files
        .iter()
        .filter(|f| f.module.first().is_some_and(|r| r == room))
    {
        for path in code_paths(f) {
            if forbidden
                .iter()
                .any(|p| path == *p || path.starts_with(&format!("{p}::")))
            {
                found.push(format!("{}: {path}", f.file.display()));
            }
        }
    }
    found
}

fn check_room_imports(crate_name: &str, room: &str, allowed: &[&str], forbidden: &[&str]) {
    let files = crate_src(crate_name);
    assert!(
        files
            .iter()
            .any(|f| f.module.first().is_some_and(|r| r == room)),
        "{crate_name} has no room {room}"
    );
    let mut wrong = Vec::new();
    for (file, rooms) in rooms_imported_by(&files, room) {
        for r in rooms.iter().filter(|r| !allowed.contains(&r.as_str())) {
            wrong.push(format!("{}: imports crate::{r}", file.display()));
        }
    }
    wrong.extend(forbidden_paths(&files, room, forbidden));
    assert!(
        wrong.is_empty(),
        "{crate_name}/src/{room} may import only {allowed:?} of its crate and none of {forbidden:?}:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_gp_engine_knows_neither_the_simulator_nor_cranelift() {
    check_room_imports(
        "gp",
        "engine",
        &["json_float", "median"],
        &[
            "cranelift_codegen",
            "cranelift_jit",
            "codegen::jit",
            "codegen::open_loop",
            "codegen::rust",
        ],
    );
}

#[test]
fn the_simulator_knows_no_gp_and_no_compiler() {
    check_room_imports(
        "gp",
        "sim",
        &["json_float"],
        &[
            "cranelift_codegen",
            "cranelift_jit",
            "codegen::jit",
            "codegen::simplify",
            "codegen::rust",
        ],
    );
}

#[test]
fn codegen_knows_no_servo() {
    // Structurally codegen cannot depend on gp (gp depends on it); what is
    // left to check is that its code names no servo concept.
    let servo_words = [
        "servo",
        "plant",
        "friction",
        "stribeck",
        "sensor",
        "trajectory",
        "scenario",
    ];
    let mut found = Vec::new();
    for f in crate_src("codegen") {
        for id in identifiers(&f) {
            let lower = id.to_lowercase();
            if servo_words.iter().any(|w| lower.contains(w)) {
                found.push(format!("{}: {id}", f.file.display()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "codegen's code names servo concepts:\n{}",
        found.join("\n")
    );
    let manifest =
        fs::read_to_string(workspace().join("codegen/Cargo.toml")).expect("codegen's manifest");
    assert!(!manifest.contains("gp."), "codegen depends on gp");
}

#[test]
fn the_rooms_of_each_crate_import_each_other_without_a_cycle() {
    for name in ["gp", "codegen"] {
        let rooms = room_graph(&imports(&crate_src(name)));
        assert!(rooms.len() >= 5, "{name}: too few rooms found: {rooms:?}");
        if let Some(cycle) = find_cycle(&rooms) {
            panic!(
                "{name}: the rooms import each other in a cycle: {}",
                cycle.join(" -> ")
            );
        }
    }
}

#[test]
fn no_module_imports_a_module_that_imports_it() {
    for name in ["gp", "codegen", "tests/testkit"] {
        let pairs = mutual_imports(&imports(&crate_src(name)));
        let shown: Vec<String> = pairs
            .iter()
            .map(|(a, b)| format!("{} <-> {}", show(a), show(b)))
            .collect();
        assert!(
            shown.is_empty(),
            "{name}: modules that import each other:\n{}",
            shown.join("\n")
        );
    }
}

#[test]
fn at_most_six_loose_source_files_in_gp() {
    let loose: Vec<String> = fs::read_dir(workspace().join("gp/src"))
        .expect("gp/src")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.is_file())
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .filter(|n| n.ends_with(".rs") && n != "lib.rs" && n != "main.rs")
        .collect();
    assert!(
        loose.len() <= 6,
        "gp/src has {} loose files: {loose:?}",
        loose.len()
    );
}

/// The files of `crate_name` whose code (not comments or strings) says `unsafe`.
fn files_with_unsafe(crate_name: &str) -> BTreeSet<String> {
    crate_src(crate_name)
        .iter()
        .filter(|f| identifiers(f).iter().any(|id| id == "unsafe"))
        .map(|f| f.file.to_string_lossy().replace('\\', "/"))
        .collect()
}

#[test]
fn all_unsafe_of_the_jit_lives_in_native_rs() {
    let files = files_with_unsafe("codegen");
    assert!(
        files.contains("jit/native.rs"),
        "the check sees native.rs's `unsafe`: {files:?}"
    );
    // The one other `unsafe` of the crate: the SSE2 intrinsics of the sine port.
    let allowed = BTreeSet::from(["jit/native.rs".to_string(), "lang/sine.rs".to_string()]);
    let stray: Vec<&String> = files.difference(&allowed).collect();
    assert!(
        stray.is_empty(),
        "`unsafe` outside jit/native.rs: {stray:?}"
    );
}

/// The checks themselves find what they look for, on a small crate written here.
#[test]
fn the_checks_find_a_cycle_a_mutual_import_and_a_forbidden_path() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let src = dir.path().join("src");
    let write = |file: &str, text: &str| {
        let path = src.join(file);
        fs::create_dir_all(path.parent().expect("a parent")).expect("mkdir");
        fs::write(path, text).expect("write");
    };
    write("lib.rs", "mod engine; mod sim;");
    write(
        "engine/mod.rs",
        "mod breed; pub use breed::Child; pub struct Individual;",
    );
    write(
        "engine/breed.rs",
        "use super::Individual; use crate::sim::{self, plant::Plant}; pub struct Child;",
    );
    write("sim/mod.rs", "pub mod plant;");
    write(
        "sim/plant.rs",
        "pub struct Plant; fn f() { crate::engine::Individual; codegen::jit::compile(); }\n#[cfg(test)] mod tests { use crate::engine::breed; }",
    );
    let files = read_crate(&src);
    let graph = imports(&files);
    let module = |s: &str| s.split("::").map(String::from).collect::<ModPath>();
    assert_eq!(
        graph[&module("engine::breed")],
        [module("engine"), module("sim"), module("sim::plant")]
            .into_iter()
            .collect()
    );
    assert_eq!(
        mutual_imports(&graph),
        vec![(module("engine"), module("engine::breed"))]
    );
    let cycle = find_cycle(&room_graph(&graph)).expect("engine -> sim -> engine");
    assert_eq!(cycle.first(), cycle.last());
    assert_eq!(
        forbidden_paths(&files, "sim", &["codegen::jit"]),
        vec![format!(
            "{}: codegen::jit::compile",
            Path::new("sim/plant.rs").display()
        )]
    );
    // The inline test module's import is not counted.
    assert!(!graph[&module("sim::plant")].contains(&module("engine::breed")));
}
