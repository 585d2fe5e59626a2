//! `gp.symmetry = "odd"` end to end (docs/model.md §12.2): a run's champion
//! is the applied tree, the odd part of the evolved one, and it tracks the
//! mirrored learning trajectory (`servo.trajectory.slope = -0.1`, which is
//! p_ref negated exactly: (−v)·t = −(v·t) in IEEE) with the same J.
//!
//! Bit for bit when the controller is simulated as written (`eval --raw`):
//! the applied tree is exactly odd (up to the sign of a zero output), and so
//! is everything else in the loop with the ideal sensor — the force K·u,
//! the Stribeck curve (its magnitude depends on v only through |v| and
//! (v/v_s)², times sgn(v)), the Karnopp band (|v| < α, |F| ≤ F_s), the
//! trapezoidal steps, the clamp to the symmetric range [−10, 10], the squared
//! errors and the sign-change count — since IEEE rounding to nearest is
//! symmetric (fl(−a ∘ −b) = −fl(a ∘ b) for + − and ·, fl(−a / b) = −fl(a / b)).
//! Zeros are the only values whose sign does not mirror (the band resets v to
//! +0 both ways), and no operation of the loop turns a zero's sign into a
//! nonzero difference. In the GP's canonical form (`eval` without `--raw`,
//! the fitness) the simplifier reassociates the sum of the two halves, so
//! there the mirrored J agrees only to rounding. With the real sensors it
//! does not agree at all: the encoder's floor is not odd (floor(−x) =
//! −ceil(x)), so a mirrored position reads one count differently.
//!
//! With `gp.symmetry = "none"` (the default) a typical champion tracks the
//! mirrored trajectory with another J, so the test above can fail.

use std::path::Path;

use serde_json::Value;

use crate::common::{deterministic_part, servogp, servogp_ok};

/// `servogp eval` of the champion in `run` on the learning trajectory with
/// `slope`: its JSON, and J as printed (the shortest decimal that reads
/// back as its bits, so equal texts are equal bits).
fn eval_champion(cwd: &Path, run: &str, slope: &str, extra: &[&str]) -> (Value, String) {
    let best = format!("{run}/best.sexp");
    let set = format!("servo.trajectory.slope={slope}");
    let args = [
        &["eval", "--expr-file", &best, "--json", "--set", &set][..],
        extra,
    ]
    .concat();
    let stdout = String::from_utf8(servogp_ok(&args, cwd).stdout).unwrap();
    let json: Value = serde_json::from_str(&stdout).expect("eval prints JSON");
    let j = stdout
        .split_once("\"j\":")
        .and_then(|(_, rest)| rest.split([',', '}']).next())
        .expect("eval prints j")
        .to_string();
    (json, j)
}

const EVOLVE: [&str; 9] = [
    "evolve",
    "--pop",
    "100",
    "--gens",
    "5",
    "--seed",
    "2",
    "--threads",
    "1",
];

#[test]
fn an_odd_champion_tracks_the_mirrored_trajectory_with_the_same_j() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    servogp_ok(
        &[&EVOLVE[..], &["--set", "gp.symmetry=odd", "--out", "odd"]].concat(),
        cwd,
    );
    let record: Value =
        serde_json::from_str(&std::fs::read_to_string(cwd.join("odd/run.json")).unwrap()).unwrap();
    assert_eq!(record["config"]["gp"]["symmetry"], "odd");
    let champion = std::fs::read_to_string(cwd.join("odd/best.sexp")).unwrap();
    assert_eq!(
        champion.trim_end(),
        record["best"]["expr"].as_str().unwrap()
    );
    assert!(champion.starts_with("(* 0.5 (- "), "{champion}");
    // The champion does something: far better than standing still (J = 0.08).
    assert!(record["best"]["j"].as_f64().unwrap() < 0.05, "{record}");

    // Its fitness is what `eval` reproduces from best.sexp.
    let (forward, _) = eval_champion(cwd, "odd", "0.1", &[]);
    assert_eq!(forward["j"], record["best"]["j"]);
    assert_eq!(forward["zero_crossings"], record["best"]["zero_crossings"]);

    // As written, mirrored J is the same bit for bit.
    let (raw, raw_j) = eval_champion(cwd, "odd", "0.1", &["--raw"]);
    let (raw_mirrored, raw_mirrored_j) = eval_champion(cwd, "odd", "-0.1", &["--raw"]);
    assert_eq!(raw_j, raw_mirrored_j);
    assert_eq!(raw["mse"], raw_mirrored["mse"]);
    assert_eq!(raw["zero_crossings"], raw_mirrored["zero_crossings"]);

    // In canonical form, to rounding (here the last few digits differ).
    let (mirrored, _) = eval_champion(cwd, "odd", "-0.1", &[]);
    let (j, jm) = (
        forward["j"].as_f64().unwrap(),
        mirrored["j"].as_f64().unwrap(),
    );
    assert!((j - jm).abs() <= 1e-9 * j, "J {j:e}, mirrored {jm:e}");

    // The encoder's floor is not odd: with real sensors the mirror differs.
    let (_, real) = eval_champion(cwd, "odd", "0.1", &["--raw", "--sensor", "real-a"]);
    let (_, real_mirrored) = eval_champion(cwd, "odd", "-0.1", &["--raw", "--sensor", "real-a"]);
    assert_ne!(real, real_mirrored);
}

#[test]
fn without_symmetry_the_mirrored_trajectory_gives_another_j() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    servogp_ok(&[&EVOLVE[..], &["--out", "plain"]].concat(), cwd);
    // The default is not written, so earlier records stay byte for byte.
    let text = std::fs::read_to_string(cwd.join("plain/run.json")).unwrap();
    assert!(!text.contains("symmetry"), "{text}");
    let (forward, _) = eval_champion(cwd, "plain", "0.1", &["--raw"]);
    let (mirrored, _) = eval_champion(cwd, "plain", "-0.1", &["--raw"]);
    let (j, jm) = (
        forward["j"].as_f64().unwrap(),
        mirrored["j"].as_f64().unwrap(),
    );
    assert!((j - jm).abs() > 1e-3 * j, "J {j:e}, mirrored {jm:e}");
}

#[test]
fn an_odd_run_resumes_and_continues_as_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let base = [
        "evolve",
        "--pop",
        "40",
        "--seed",
        "3",
        "--threads",
        "1",
        "--set",
        "gp.symmetry=odd",
    ];
    servogp_ok(&[&base[..], &["--gens", "6", "--out", "six"]].concat(), cwd);
    servogp_ok(
        &[&base[..], &["--gens", "3", "--out", "three"]].concat(),
        cwd,
    );
    servogp_ok(
        &[
            "evolve", "--resume", "three", "--gens", "6", "--out", "more",
        ],
        cwd,
    );
    assert_eq!(
        deterministic_part(&cwd.join("more")),
        deterministic_part(&cwd.join("six"))
    );
    assert_eq!(
        std::fs::read(cwd.join("more/best.sexp")).unwrap(),
        std::fs::read(cwd.join("six/best.sexp")).unwrap()
    );
}

#[test]
fn a_bad_symmetry_is_refused_naming_the_setting() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp(
        &[
            "evolve",
            "--pop",
            "10",
            "--gens",
            "1",
            "--set",
            "gp.symmetry=even",
        ],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("gp.symmetry") && err.contains("`none` or `odd`"),
        "{err}"
    );
}
