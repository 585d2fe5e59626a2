//! The odd part of a tree (`codegen::lang::symmetry`, docs/model.md §12.2)
//! is odd by construction: run by the reference interpreter on −x it gives
//! −(its output on x), cycle by cycle and bit for bit, on random trees with
//! delay nodes and corner-case inputs (infinities, NaNs, signed zeros,
//! subnormals). The only exceptions are the two the transform cannot avoid:
//! a zero output is a zero both ways but not always of the opposite sign
//! (`a − a` is +0 in either order) and a NaN output is a NaN both ways.

use codegen::lang::symmetry::odd_part;
use codegen::{Interpreter, Signals, print};
use rand::{RngExt, SeedableRng};
use testkit::TestRng;
use testkit::inputs::corner_inputs;
use testkit::trees::{GpMethod, gp_tree, random_tree};

/// Every input signal negated.
fn negated(s: &Signals) -> Signals {
    Signals {
        r: -s.r,
        c: -s.c,
        p: -s.p,
        v: -s.v,
        a: -s.a,
    }
}

/// Whether `mirrored` is `−u` bit for bit, up to the exceptions above.
fn is_negation(u: f64, mirrored: f64) -> bool {
    if u.is_nan() {
        mirrored.is_nan()
    } else if u == 0.0 {
        mirrored == 0.0
    } else {
        mirrored.to_bits() == (-u).to_bits()
    }
}

#[test]
fn the_odd_part_is_odd_bit_for_bit() {
    let mut rng = TestRng::seed_from_u64(15);
    let mut with_delays = 0;
    let mut nonzero_outputs = 0;
    for case in 0..900 {
        let depth = rng.random_range(2..=6);
        let g = match case % 3 {
            0 => random_tree(&mut rng, 60),
            1 => gp_tree(&mut rng, depth + 1, GpMethod::Grow),
            _ => gp_tree(&mut rng, depth, GpMethod::Full),
        };
        with_delays += usize::from(g.delay_count() > 0);
        let odd = odd_part(&g);
        let inputs = corner_inputs(&mut rng, 40);
        let mut on_x = Interpreter::new(&odd);
        let mut on_minus_x = Interpreter::new(&odd);
        for (k, x) in inputs.iter().enumerate() {
            let u = on_x.eval(x);
            let mirrored = on_minus_x.eval(&negated(x));
            nonzero_outputs += usize::from(u.is_finite() && u != 0.0);
            assert!(
                is_negation(u, mirrored),
                "g = {}, cycle {k}: u(x) = {u:e}, u(-x) = {mirrored:e}",
                print(&g)
            );
        }
    }
    // The sample holds what it must: delays, and outputs that are not 0 or NaN.
    assert!(with_delays > 300, "only {with_delays} trees with delays");
    assert!(
        nonzero_outputs > 5_000,
        "only {nonzero_outputs} nonzero outputs"
    );
}

/// The check can fail: a tree that is not odd, run as written, is caught.
#[test]
fn an_asymmetric_tree_is_caught() {
    let g = codegen::parse("(+ (* 3 R) (U 5))").unwrap();
    let x = Signals {
        r: 1.5,
        ..Signals::default()
    };
    let mut on_x = Interpreter::new(&g);
    let mut on_minus_x = Interpreter::new(&g);
    let seen: Vec<bool> = (0..2)
        .map(|_| is_negation(on_x.eval(&x), on_minus_x.eval(&negated(&x))))
        .collect();
    // k = 0: (U 5) is still 0, so 3R is odd; k = 1: the constant 5 breaks it.
    assert_eq!(seen, [true, false]);
}
