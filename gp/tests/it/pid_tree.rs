//! `servogp pid --sexp`: the PID as a controller tree in velocity form
//! (docs/model.md §7.1), simulated by `servogp eval --raw`, against the PID
//! baseline of `servogp pid`.
//!
//! What holds, measured (servogp 0.1.0, learning trajectory):
//! - t_s = 0.57 s, ideal sensor: the control never reaches the clamp
//!   (max |u| = 8.09 of 10), and the two J agree to rounding, not bit for
//!   bit: 3.4406532731984364e-14 (PID) against 3.4406532733497784e-14
//!   (tree), a relative difference of 4.4e-11. The velocity form adds
//!   increments to the previous control where the PID sums its integral,
//!   so each control differs in its last bits; on a stable loop whose
//!   tracking error is about 2e-7 those few ulps of u move each error by
//!   about 1e-17, 5e-11 of itself, and J by twice that. The test allows
//!   1e-9, twenty times the measured difference and still far below
//!   anything a model change would leave.
//! - t_s = 0.57 s, `real-a`: unclamped too, but the quantized reading turns
//!   a rounding difference of the position into a whole quantum once it
//!   crosses a step, and the two loops part ways while chattering alike:
//!   both penalized, MSE 4.331e-9 (PID) and 4.414e-9 (tree, 1.9 % more),
//!   zero crossings 1447 and 1437. The J (MSE + the penalty 1e6) agree to
//!   1e-16 relative only because the penalty dominates; the test asserts the
//!   penalty, J within 1e-12 relative and the MSE within 5 %.
//! - t_s = 0.11 s: the gains are 27 times those of 0.57 s and the PID's
//!   control saturates (|u| = 10 in 54 cycles with the ideal sensor, 1352
//!   with `real-a`). There the tree is not the PID: its C is the clamped
//!   control, so it drops what the clamp cut off, where the PID's integral
//!   keeps it. With the ideal sensor both J sit at the rounding floor of the
//!   position (1.7648e-32 and 1.8051e-32, an RMS error of 1.3e-16), which is
//!   what the test asserts (both below 1e-30, unpenalized); with `real-a`
//!   the tree chatters far more (MSE 2.8e-4 against 4.2e-9), so only the
//!   clamping itself is asserted.

use std::path::Path;

use serde_json::Value;

use crate::common::{csv_rows, servogp, servogp_json, servogp_ok};

/// The PID's tree for `ts` and `sensor`, as `pid --sexp` prints it.
fn pid_sexp(ts: &str, sensor: &str, dir: &Path) -> String {
    let out = servogp_ok(&["pid", "--sexp", "--ts", ts, "--sensor", sensor], dir);
    let text = String::from_utf8(out.stdout).expect("UTF-8");
    assert_eq!(text.lines().count(), 1, "one expression: {text}");
    text.trim().to_string()
}

/// `servogp pid` and `servogp eval --raw` of its tree, each with a trace in `dir`.
fn both(ts: &str, sensor: &str, dir: &Path) -> (Value, Value) {
    let expr = pid_sexp(ts, sensor, dir);
    let pid_trace = format!("pid-{ts}-{sensor}.csv");
    let tree_trace = format!("tree-{ts}-{sensor}.csv");
    let pid = servogp_json(
        &[
            "pid", "--ts", ts, "--sensor", sensor, "--json", "--trace", &pid_trace,
        ],
        dir,
    );
    let tree = servogp_json(
        &[
            "eval",
            "--raw",
            "--json",
            "--sensor",
            sensor,
            "--trace",
            &tree_trace,
            "--expr",
            &expr,
        ],
        dir,
    );
    (pid, tree)
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

/// The largest |control| in a trace.
fn max_control(path: &Path) -> f64 {
    csv_rows(path)
        .iter()
        .map(|r| r["control"].parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_tree_is_the_pid_to_rounding_while_its_control_is_not_clamped() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();

    let (pid, tree) = both("0.57", "ideal", d);
    assert!(
        max_control(&d.join("pid-0.57-ideal.csv")) < 10.0,
        "never clamped"
    );
    let (jp, jt) = (f(&pid, "j"), f(&tree, "j"));
    assert!(relative(jp, jt) <= 1e-9, "J {jp:e} (PID) vs {jt:e} (tree)");
    assert_eq!(pid["zero_crossings"], tree["zero_crossings"]);
    assert_eq!(pid["penalized"], false);
    assert_eq!(tree["penalized"], false);

    let (pid, tree) = both("0.57", "real-a", d);
    assert!(
        max_control(&d.join("pid-0.57-real-a.csv")) < 10.0,
        "never clamped"
    );
    assert_eq!(pid["penalized"], true);
    assert_eq!(tree["penalized"], true);
    let (jp, jt) = (f(&pid, "j"), f(&tree, "j"));
    assert!(relative(jp, jt) <= 1e-12, "J {jp} (PID) vs {jt} (tree)");
    let (mp, mt) = (f(&pid, "mse"), f(&tree, "mse"));
    assert!(
        relative(mp, mt) <= 0.05,
        "MSE {mp:e} (PID) vs {mt:e} (tree)"
    );
}

#[test]
fn at_a_clamping_settling_time_the_tree_differs_and_both_stay_at_the_rounding_floor() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();

    let (pid, tree) = both("0.11", "ideal", d);
    assert_eq!(max_control(&d.join("pid-0.11-ideal.csv")), 10.0, "clamped");
    let (jp, jt) = (f(&pid, "j"), f(&tree, "j"));
    assert!(jp < 1e-30 && jt < 1e-30, "J {jp:e} (PID) vs {jt:e} (tree)");
    assert_eq!(pid["penalized"], false);
    assert_eq!(tree["penalized"], false);

    let (pid, tree) = both("0.11", "real-a", d);
    assert_eq!(max_control(&d.join("pid-0.11-real-a.csv")), 10.0, "clamped");
    assert_eq!(pid["penalized"], true);
    assert_eq!(tree["penalized"], true);
}

#[test]
fn the_tree_follows_the_servo_and_refuses_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The gains follow K and I: doubling the inertia doubles every constant.
    let v = servogp_json(
        &["pid", "--sexp", "--json", "--set", "servo.plant.inertia=2"],
        d,
    );
    let plain = servogp_json(&["pid", "--sexp", "--json"], d);
    assert_eq!(f(&v, "kp"), 2.0 * f(&plain, "kp"));
    let expr = v["expr"].as_str().unwrap();
    assert!(expr.starts_with("(+ C (+ (* 1329.639889196676 "), "{expr}");
    assert_eq!(
        plain["expr"].as_str().unwrap(),
        pid_sexp("0.57", "ideal", d)
    );

    let out = servogp(&["pid", "--sexp", "--sweep"], d);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--sexp") && stderr.contains("--sweep"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
}
