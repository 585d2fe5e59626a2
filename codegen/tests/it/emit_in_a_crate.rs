//! An emitted module in a user's crate: included as a private module of a
//! binary that calls only `new` and `step`, it compiles without a warning
//! (rustc with `-D warnings`), and without its `allow(dead_code)` it would
//! not (so the check can fail).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use codegen::parse;
use codegen::rust::emit::{EmitOptions, NamedConstant, Provenance, emit};

const MAIN: &str = "mod ctrl;

fn main() {
    let mut c = ctrl::Controller::new();
    println!(\"{}\", c.step(0.1, 0.0, 0.0, 0.0));
}
";

/// A fresh folder of this process under the system's temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("servogp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// rustc's verdict on `module` as `ctrl.rs` of a binary crate (analysis only).
fn check(dir: &Path, module: &str) -> Output {
    std::fs::write(dir.join("ctrl.rs"), module).unwrap();
    std::fs::write(dir.join("main.rs"), MAIN).unwrap();
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    Command::new(rustc)
        .args([
            "--edition",
            "2021",
            "--crate-type",
            "bin",
            "--emit=metadata",
        ])
        .args(["-D", "warnings", "-o"])
        .arg(dir.join("main.rmeta"))
        .arg(dir.join("main.rs"))
        .output()
        .expect("rustc runs")
}

#[test]
fn a_crate_that_calls_only_new_and_step_gets_no_warning() {
    let tree = parse("(+ (* 27 (- R P)) (U (* 3 V)))").unwrap();
    let opts = EmitOptions {
        name: "user".to_string(),
        control_min: -10.0,
        control_max: 10.0,
        provenance: Provenance {
            tool: "servogp 0.1.0".to_string(),
            constants: vec![NamedConstant {
                name: "CONTROL_PERIOD_S".to_string(),
                doc: "The control period in seconds.".to_string(),
                value: 0.001,
            }],
            ..Provenance::default()
        },
    };
    let text = emit(&tree, &opts).unwrap();
    let dir = scratch("emit-crate");
    let out = check(&dir, &text);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let bare = text.replacen("    dead_code,\n", "", 1);
    assert_ne!(bare, text, "the module allows dead_code");
    let out = check(&dir, &bare);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "without the allowance rustc warns");
    for unused in [
        "NAME",
        "CONTROL_PERIOD_S",
        "delay_state",
        "previous_control",
    ] {
        assert!(stderr.contains(unused), "{unused}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
