//! Records the git commit `servogp` is built from, for the provenance of
//! every `run.json` (`gp::runs::provenance::build_commit`): the environment
//! variable `SERVOGP_COMMIT` is the commit, with `-dirty` when the sources
//! that make the binary differ from it, and is left unset outside a git
//! checkout (a source archive) or without git.
//!
//! It reruns when a source changes (which rebuilds the crate anyway) and
//! when HEAD or its branch moves, so a commit rebuilds `gp` once. The index
//! is not watched: `git status` rewrites it, and would rebuild every time.

use std::path::{Path, PathBuf};
use std::process::Command;

/// What makes the binary, relative to the workspace root.
const SOURCES: [&str; 6] = [
    "gp/src",
    "gp/Cargo.toml",
    "codegen/src",
    "codegen/Cargo.toml",
    "Cargo.toml",
    "Cargo.lock",
];

/// `git args` in `root`, its trimmed output if it succeeded.
fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    Some(String::from_utf8(out.stdout).ok()?.trim().to_string())
}

/// A git path (`git rev-parse --git-path`), absolute.
fn git_path(root: &Path, path: &str) -> Option<PathBuf> {
    let p = PathBuf::from(git(root, &["rev-parse", "--git-path", path])?);
    Some(if p.is_absolute() { p } else { root.join(p) })
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = manifest.parent().unwrap_or(&manifest).to_path_buf();
    for source in SOURCES {
        let path = root.join(source);
        // A missing path would make cargo rerun this script on every build.
        if path.exists() {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
    let Some(head) = git(&root, &["rev-parse", "HEAD"]).filter(|h| !h.is_empty()) else {
        return;
    };
    let branch = git(&root, &["rev-parse", "--symbolic-full-name", "HEAD"]);
    let watched = ["HEAD", "packed-refs"]
        .into_iter()
        .map(str::to_string)
        .chain(branch.filter(|b| b.starts_with("refs/")));
    for name in watched {
        if let Some(path) = git_path(&root, &name).filter(|p| p.exists()) {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
    let mut status = vec!["status", "--porcelain", "--untracked-files=normal", "--"];
    status.extend(SOURCES);
    let dirty = git(&root, &status).is_some_and(|s| !s.is_empty());
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=SERVOGP_COMMIT={head}{suffix}");
}
