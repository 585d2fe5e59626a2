//! The emitted Rust compiled and run: the modules in `emitted/` are
//! written by the emitter (bless with `UPDATE_EXPECT=1`), checked for
//! freshness, included here as ordinary modules, and compared with the
//! reference interpreter on random input sequences, bit for bit.
//!
//! The modules are also the emitter's snapshots: a change in the emitter
//! shows up in review as a diff of these files.

use codegen::rust::emit::{EmitOptions, NamedConstant, Provenance, emit};
use codegen::{Interpreter, Signals, Tree, parse};
use expect_test::{ExpectFile, expect_file};
use rand::SeedableRng;
use testkit::TestRng;
use testkit::inputs::{ordinary_value, special_values};

// rustfmt must leave the emitted files as prettyplease wrote them.
#[rustfmt::skip]
#[path = "emitted/linear.rs"]
mod linear;
#[rustfmt::skip]
#[path = "emitted/delays.rs"]
mod delays;
#[rustfmt::skip]
#[path = "emitted/nonlinear.rs"]
mod nonlinear;
#[rustfmt::skip]
#[path = "emitted/champion.rs"]
mod champion;

/// A fixed controller: its name, its tree and where its emitted file lives.
struct Fixture {
    name: &'static str,
    expr: &'static str,
    file: ExpectFile,
    provenance: Provenance,
}

fn tool() -> String {
    "servogp 0.1.0".to_string()
}

fn fixtures() -> Vec<Fixture> {
    vec![
        Fixture {
            // Linear only: a PD law with a negative and a fractional gain.
            name: "linear",
            expr: "(+ (* 27 (- R P)) (- (* -0.5 V) (* 0.125 C)))",
            file: expect_file!["emitted/linear.rs"],
            provenance: Provenance {
                tool: tool(),
                ..Provenance::default()
            },
        },
        Fixture {
            // Delays: nested, of a constant (0 at k = 0, then 5) and of C.
            name: "delays",
            expr: "(+ (* 12 (- R P)) (- (U (U (* 3 V))) (+ (* 0.25 (U C)) (U 5))))",
            file: expect_file!["emitted/delays.rs"],
            provenance: Provenance {
                configuration: Some("NA01".to_string()),
                seed: Some(7),
                generation: Some(42),
                j: Some(3.25e-5),
                tool: tool(),
                ..Provenance::default()
            },
        },
        Fixture {
            // I, S and protected division, a delay in a branch that is not
            // always taken, a division by R - R, -0.0 and extreme constants.
            name: "nonlinear",
            expr: "(I (- R P) (/ (S (* 40 (- R P))) (U V)) (+ (* -1e-7 A) (- (/ C (- R R)) (* 1e300 -0))))",
            file: expect_file!["emitted/nonlinear.rs"],
            provenance: Provenance {
                tool: tool(),
                ..Provenance::default()
            },
        },
        Fixture {
            // A champion-like law with full provenance.
            name: "champion",
            expr: "(+ (* 27 (- R P)) (- (U (S V)) (* 3 A)))",
            file: expect_file!["emitted/champion.rs"],
            provenance: Provenance {
                configuration: Some("F02".to_string()),
                seed: Some(1_234_567),
                generation: Some(311),
                j: Some(9.5e-6),
                original: Some("(+ (* 27 (- R P)) (- (U (S V)) (* 3 A)))".to_string()),
                simplified: Some("(+ (* 27 R) (* -27 P) (* -3 A) (U (S V)))".to_string()),
                linear: Some("u[k] = 27·R[k] − 27·P[k] − 3·A[k] + N[k]".to_string()),
                tool: tool(),
                purpose: vec!["- **Control period**: 0.001 s (`CONTROL_PERIOD_S`).".to_string()],
                constants: vec![NamedConstant {
                    name: "CONTROL_PERIOD_S".to_string(),
                    doc: "The control period in seconds.".to_string(),
                    value: 0.001,
                }],
            },
        },
    ]
}

fn options(fixture: &Fixture) -> EmitOptions {
    EmitOptions {
        name: fixture.name.to_string(),
        control_min: -10.0,
        control_max: 10.0,
        provenance: fixture.provenance.clone(),
    }
}

fn tree(fixture: &Fixture) -> Tree {
    parse(fixture.expr).unwrap()
}

#[test]
fn emitted_files_are_fresh() {
    for fixture in fixtures() {
        let text = emit(&tree(&fixture), &options(&fixture)).unwrap();
        fixture.file.assert_eq(&text);
    }
}

#[test]
fn emitted_files_read_back_to_their_trees() {
    for fixture in fixtures() {
        let text = emit(&tree(&fixture), &options(&fixture)).unwrap();
        let module = codegen::rust::read::read_module(&text).unwrap();
        assert_eq!(module.tree, tree(&fixture), "{}", fixture.name);
        assert_eq!((module.control_min, module.control_max), (-10.0, 10.0));
    }
}

/// The interface every emitted module offers, so one loop tests them all.
trait Emitted {
    fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64;
    fn reset(&mut self);
    fn delay_state(&self) -> &[f64];
    fn previous_control(&self) -> f64;
}

macro_rules! emitted {
    ($module:ident) => {
        impl Emitted for $module::Controller {
            fn step(&mut self, r: f64, p: f64, v: f64, a: f64) -> f64 {
                $module::Controller::step(self, r, p, v, a)
            }
            fn reset(&mut self) {
                $module::Controller::reset(self)
            }
            fn delay_state(&self) -> &[f64] {
                $module::Controller::delay_state(self)
            }
            fn previous_control(&self) -> f64 {
                $module::Controller::previous_control(self)
            }
        }
    };
}
emitted!(linear);
emitted!(delays);
emitted!(nonlinear);
emitted!(champion);

/// Equal bit patterns, except that any NaN matches any NaN: Rust does not
/// specify the payload of a NaN produced by arithmetic, and a payload never
/// changes a non-NaN result.
fn same_value(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Runs `emitted` and the interpreter side by side; returns the cycles compared.
fn compare(name: &str, expr: &str, emitted: &mut dyn Emitted, min: f64, max: f64) -> usize {
    let tree = parse(expr).unwrap();
    let mut interp = Interpreter::new(&tree);
    let mut rng = TestRng::seed_from_u64(0x5e4f_0000 + expr.len() as u64);
    let specials = special_values();
    let mut cycles = 0;
    let mut nans = 0;
    for sequence in 0..40 {
        codegen::Controller::reset(&mut interp);
        emitted.reset();
        let mut c = 0.0;
        // Calm sequences keep the state finite for long; wild ones hit NaN and ±∞.
        let calm = sequence % 4 != 3;
        for k in 0..250 {
            let mut draw = || {
                let x = ordinary_value(&mut rng, &specials);
                if calm && !x.is_finite() { 0.25 } else { x }
            };
            let (r, p, v, a) = (draw(), draw(), draw(), draw());
            let expected = interp.eval(&Signals { r, c, p, v, a }).clamp(min, max);
            let got = emitted.step(r, p, v, a);
            assert!(
                same_value(got, expected),
                "{name}, input sequence {sequence}, cycle {k}: emitted {got:e} ({:#x}), interpreter {expected:e} ({:#x}) on r={r:e} p={p:e} v={v:e} a={a:e} c={c:e}",
                got.to_bits(),
                expected.to_bits()
            );
            assert!(same_value(emitted.previous_control(), expected));
            let state = emitted.delay_state();
            assert_eq!(state.len(), interp.state().len(), "{name}: delay slots");
            for (slot, (x, y)) in state.iter().zip(interp.state()).enumerate() {
                assert!(
                    same_value(*x, *y),
                    "{name}, input sequence {sequence}, cycle {k}: delay slot {slot} is {x:e}, interpreter {y:e}"
                );
            }
            nans += usize::from(got.is_nan());
            c = expected;
            cycles += 1;
        }
    }
    assert!(
        nans < cycles,
        "{name}: every output was NaN, the test compares nothing"
    );
    cycles
}

#[test]
fn emitted_modules_match_the_interpreter_bit_for_bit() {
    let fixtures = fixtures();
    let expr = |name: &str| fixtures.iter().find(|f| f.name == name).unwrap().expr;
    let limits = |min: f64, max: f64| {
        assert_eq!((min, max), (-10.0, 10.0));
        (min, max)
    };
    let (min, max) = limits(linear::CONTROL_MIN, linear::CONTROL_MAX);
    let mut total = 0;
    total += compare(
        "linear",
        expr(linear::NAME),
        &mut linear::Controller::new(),
        min,
        max,
    );
    let (min, max) = limits(delays::CONTROL_MIN, delays::CONTROL_MAX);
    total += compare(
        "delays",
        expr(delays::NAME),
        &mut delays::Controller::default(),
        min,
        max,
    );
    let (min, max) = limits(nonlinear::CONTROL_MIN, nonlinear::CONTROL_MAX);
    total += compare(
        "nonlinear",
        expr(nonlinear::NAME),
        &mut nonlinear::Controller::new(),
        min,
        max,
    );
    let (min, max) = limits(champion::CONTROL_MIN, champion::CONTROL_MAX);
    total += compare(
        "champion",
        expr(champion::NAME),
        &mut champion::Controller::new(),
        min,
        max,
    );
    assert_eq!(total, 4 * 40 * 250);
}

#[test]
fn delays_start_at_zero_and_reset_restores_the_start() {
    // (U 5) is 0 at k = 0 and 5 afterwards; the other terms are 0 on zero inputs.
    let mut controller = delays::Controller::new();
    assert_eq!(
        controller.step(0.0, 0.0, 0.0, 0.0).to_bits(),
        0.0f64.to_bits()
    );
    assert_eq!(controller.step(0.0, 0.0, 0.0, 0.0), -5.0);
    controller.reset();
    assert_eq!(
        controller.step(0.0, 0.0, 0.0, 0.0).to_bits(),
        0.0f64.to_bits()
    );
    // The clamp holds the limits and passes NaN through.
    let mut linear = linear::Controller::new();
    assert_eq!(linear.step(1e9, 0.0, 0.0, 0.0), linear::CONTROL_MAX);
    assert_eq!(linear.step(-1e9, 0.0, 0.0, 0.0), linear::CONTROL_MIN);
    assert!(linear.step(f64::NAN, 0.0, 0.0, 0.0).is_nan());
}

#[test]
fn protected_division_by_signed_zero_and_nan_matches_the_interpreter() {
    // `nonlinear` divides by (U V) while R > P and by R - R otherwise: V = ±0
    // and NaN one cycle earlier, and R = ±∞, reach both divisions.
    let fixtures = fixtures();
    let fixture = fixtures.iter().find(|f| f.name == nonlinear::NAME).unwrap();
    let mut interp = Interpreter::new(&tree(fixture));
    let mut emitted = nonlinear::Controller::new();
    let nan = f64::from_bits(0x7ff8_0000_0000_0001);
    let inputs = [
        (1.0, 0.0, -0.0),
        (1.0, 0.0, 0.0),
        (1.0, 0.0, nan),
        (1.0, 0.0, 2.0),
        (-1.0, 0.0, 0.0),
        (f64::INFINITY, 0.0, 0.0),
        (f64::NEG_INFINITY, 0.0, -0.0),
        (1.0, 0.0, 1.0),
    ];
    let mut c = 0.0;
    let mut outputs = Vec::new();
    for (k, &(r, p, v)) in inputs.iter().enumerate() {
        let expected = interp
            .eval(&Signals { r, c, p, v, a: 0.0 })
            .clamp(nonlinear::CONTROL_MIN, nonlinear::CONTROL_MAX);
        let got = emitted.step(r, p, v, 0.0);
        assert!(
            same_value(got, expected),
            "cycle {k}: emitted {got:e}, interpreter {expected:e}"
        );
        outputs.push(got);
        c = expected;
    }
    // A divisor of −0 (cycle 1) and of +0 (cycle 2) gives +0 exactly; a NaN
    // divisor (cycle 3) gives NaN.
    assert_eq!(outputs[1].to_bits(), 0.0f64.to_bits());
    assert_eq!(outputs[2].to_bits(), 0.0f64.to_bits());
    assert!(outputs[3].is_nan());
}
