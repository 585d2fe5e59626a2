//! Shared helpers for the JIT tests: a seeded random tree generator, random
//! input traces full of IEEE corner cases, and a lockstep comparison of the
//! JIT against the reference interpreter with `to_bits()`.

#![allow(dead_code, reason = "each test binary uses a different subset")]

use codegen::jit::{JitController, JitOptLevel, JitOptions, JitRegalloc, PairController};
use codegen::open_loop::open_loop_column;
use codegen::{Controller, Interpreter, Node, Signal, Signals, Tree, print};
use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

pub type TestRng = Xoshiro256PlusPlus;

/// NaNs with different signs and payloads, quiet and signalling, so that
/// any swap of operands or any re-quieting shows up in the bits.
pub const NANS: [u64; 6] = [
    0x7ff8_0000_0000_0000, // Rust's f64::NAN
    0xfff8_0000_0000_0000, // the x86 default NaN
    0x7ff8_0000_0000_0001,
    0xfff8_dead_beef_0001,
    0x7ff0_0000_0000_0001, // signalling
    0xfff4_0000_0000_0000, // signalling, negative
];

/// Values that stress IEEE arithmetic: infinities, signed zeros,
/// subnormals, huge and extreme magnitudes.
pub fn special_values() -> Vec<f64> {
    let mut values: Vec<f64> = NANS.iter().map(|&b| f64::from_bits(b)).collect();
    values.extend([
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        5e-324,
        -5e-324,
        2.2e-308,
        -1.5e-310,
        f64::MIN_POSITIVE,
        1e300,
        -1e300,
        f64::MAX,
        f64::MIN,
        1.0,
        -1.0,
        0.5,
    ]);
    values
}

/// One random input value: mostly ordinary numbers, often a corner case.
pub fn random_value(rng: &mut TestRng, specials: &[f64]) -> f64 {
    match rng.random_range(0..10) {
        0..=4 => rng.random_range(-5.0..5.0),
        5 => rng.random_range(-3i32..=3) as f64,
        6 => rng.random_range(-1e6..1e6),
        _ => specials[rng.random_range(0..specials.len())],
    }
}

/// A trace of `cycles` random input vectors.
pub fn random_trace(rng: &mut TestRng, cycles: usize) -> Vec<Signals> {
    let specials = special_values();
    (0..cycles)
        .map(|_| Signals {
            r: random_value(rng, &specials),
            c: random_value(rng, &specials),
            p: random_value(rng, &specials),
            v: random_value(rng, &specials),
            a: random_value(rng, &specials),
        })
        .collect()
}

/// A random constant: integers 1..=100 like the GP's, and non-integers of
/// every kind (fractions, signed zeros, subnormals, huge values).
pub fn random_constant(rng: &mut TestRng) -> f64 {
    match rng.random_range(0..10) {
        0..=5 => rng.random_range(1..=100) as f64,
        6 => rng.random_range(-10.0..10.0),
        7 => [0.0, -0.0, 5e-324, -2.5e-310][rng.random_range(0..4)],
        8 => [1e300, -1e300, 1e-300, 1.5e308][rng.random_range(0..4)],
        _ => rng.random_range(-1e3..1e3),
    }
}

/// A random terminal: one of R C P V A or a constant.
pub fn random_terminal(rng: &mut TestRng) -> Node {
    if rng.random_bool(0.5) {
        Node::Input(Signal::ALL[rng.random_range(0..5)])
    } else {
        Node::Const(random_constant(rng))
    }
}

/// A random tree of at most about `max_nodes` nodes over all seven
/// functions, built iteratively in prefix order. Half the trees branch
/// freely (and often stay small), half are filled up to their target size.
pub fn random_tree(rng: &mut TestRng, max_nodes: usize) -> Tree {
    let target = rng.random_range(1..=max_nodes.max(1));
    let function_probability = if rng.random_bool(0.5) { 0.6 } else { 0.9 };
    let mut nodes = Vec::with_capacity(target + 3);
    // Subtrees still to be generated.
    let mut open = 1usize;
    while open > 0 {
        let room = nodes.len() + open < target;
        let node = if room && rng.random_bool(function_probability) {
            Node::FUNCTIONS[rng.random_range(0..Node::FUNCTIONS.len())]
        } else {
            random_terminal(rng)
        };
        open = open - 1 + node.arity();
        nodes.push(node);
    }
    Tree::from_prefix(nodes).expect("generator builds complete prefix trees")
}

/// Runs the interpreter and the JIT controller in lockstep over `trace` and
/// asserts that every output and the delay state after every cycle agree
/// bit for bit. Then resets both and checks the first cycles again.
pub fn assert_same_as_interpreter(tree: &Tree, jit: &mut JitController<'_>, trace: &[Signals]) {
    let mut interp = Interpreter::new(tree);
    assert_eq!(
        jit.delay_slots(),
        interp.delay_slots(),
        "delay slots of {}",
        print(tree)
    );
    let check = |interp: &mut Interpreter, jit: &mut JitController<'_>, k: usize, s: &Signals| {
        let want = interp.step(s);
        let got = jit.step(s);
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "output at k = {k}: JIT {got:e} ({:#018x}) vs interpreter {want:e} ({:#018x})\n tree {}\n inputs {s:?}",
            got.to_bits(),
            want.to_bits(),
            print(tree),
        );
        let same_state = jit
            .state()
            .iter()
            .zip(interp.state())
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(
            same_state,
            "delay state after k = {k}: JIT {:?} vs interpreter {:?}\n tree {}",
            jit.state(),
            interp.state(),
            print(tree)
        );
    };
    for (k, s) in trace.iter().enumerate() {
        check(&mut interp, jit, k, s);
    }
    interp.reset();
    jit.reset();
    for (k, s) in trace.iter().take(3).enumerate() {
        check(&mut interp, jit, k, s);
    }
}

/// Steps `pair` (compiled from `a` and `b`, reading `traced` from its trace
/// rows) and two interpreters over the two loops' traces, twice with a reset
/// between, comparing bits. With traces, both loops must share their R.
pub fn assert_pair_matches(
    pair: &mut PairController<'_>,
    trees: [&Tree; 2],
    traces: &[Vec<Signals>; 2],
    traced: &[&Tree],
) {
    let reference: Vec<f64> = traces[0].iter().map(|s| s.r).collect();
    let columns: Vec<Vec<f64>> = traced
        .iter()
        .map(|t| open_loop_column(t, &reference))
        .collect();
    let mut interps = trees.map(Interpreter::new);
    for round in 0..2 {
        for (k, (s0, s1)) in traces[0].iter().zip(&traces[1]).enumerate() {
            let row: Vec<f64> = columns.iter().map(|c| c[k]).collect();
            let got = pair.step([s0, s1], &row);
            for (lane, signals) in [s0, s1].into_iter().enumerate() {
                let want = interps[lane].step(signals);
                assert_eq!(
                    got[lane].to_bits(),
                    want.to_bits(),
                    "lane {lane}, round {round}, k = {k}: {:e} vs interpreter {want:e}\n a {}\n b {}",
                    got[lane],
                    print(trees[0]),
                    print(trees[1]),
                );
            }
        }
        pair.reset();
        interps.iter_mut().for_each(|it| it.reset());
    }
}

/// `tree` with each signal turned into R with probability `p`, so that it
/// holds subtrees of R alone.
pub fn mostly_reference(rng: &mut TestRng, tree: &Tree, p: f64) -> Tree {
    let nodes = tree
        .nodes()
        .iter()
        .map(|n| match n {
            Node::Input(_) if rng.random_bool(p) => Node::Input(Signal::R),
            n => *n,
        })
        .collect();
    Tree::from_prefix(nodes).unwrap()
}

/// Every optimization level with every register allocator.
pub const SETTINGS: [(JitOptLevel, JitRegalloc); 5] = [
    (JitOptLevel::None, JitRegalloc::Auto),
    (JitOptLevel::None, JitRegalloc::SinglePass),
    (JitOptLevel::None, JitRegalloc::Backtracking),
    (JitOptLevel::Speed, JitRegalloc::SinglePass),
    (JitOptLevel::Speed, JitRegalloc::Backtracking),
];

pub fn options((opt_level, regalloc): (JitOptLevel, JitRegalloc)) -> JitOptions {
    JitOptions {
        opt_level,
        regalloc,
        verify: true,
        ..JitOptions::default()
    }
}
