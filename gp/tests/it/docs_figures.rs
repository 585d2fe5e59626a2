//! The README's figures (`docs/figures/*.png`) are fresh: `docs/figures/make.sh`,
//! run with this build's `servogp` into a temporary folder, writes the same
//! files byte for byte (the figures are deterministic: fonts compiled in,
//! one simulation per figure, PNG encoded at fixed settings). A change that
//! moves a pixel of them fails here until make.sh is run again.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn figures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/figures")
}

/// The `.png` files of `dir`, by name.
fn pngs(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".png"))
        .collect()
}

#[test]
fn docs_figures_are_what_make_sh_writes_now() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("figures");
    let run = Command::new("bash")
        .arg(figures_dir().join("make.sh"))
        .arg(&out)
        .env("SERVOGP", env!("CARGO_BIN_EXE_servogp"))
        .output()
        .expect("bash runs make.sh");
    assert!(
        run.status.success(),
        "docs/figures/make.sh failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let committed = pngs(&figures_dir());
    assert_eq!(
        pngs(&out),
        committed,
        "make.sh writes exactly the committed figures"
    );
    let stale: Vec<&String> = committed
        .iter()
        .filter(|name| {
            std::fs::read(figures_dir().join(name)).unwrap()
                != std::fs::read(out.join(name)).unwrap()
        })
        .collect();
    assert!(
        stale.is_empty(),
        "docs/figures is stale ({stale:?} differ from what this build draws): run docs/figures/make.sh and commit the result"
    );
}
