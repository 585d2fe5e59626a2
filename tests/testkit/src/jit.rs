//! The JIT against the reference interpreter, stepped in lockstep and
//! compared with `to_bits()`: single functions ([`assert_same_as_interpreter`],
//! outputs and delay state) and pair functions ([`assert_pair_matches`], each
//! lane against its own interpreter), and the compiler settings to try.

use codegen::jit::{JitController, JitOptLevel, JitOptions, JitRegalloc, PairController};
use codegen::open_loop::open_loop_column;
use codegen::{Controller, Interpreter, Signals, Tree, print};

/// Runs the interpreter and the JIT controller in lockstep over `inputs` and
/// asserts that every output and the delay state after every cycle agree
/// bit for bit. Then resets both and checks the first cycles again.
pub fn assert_same_as_interpreter(tree: &Tree, jit: &mut JitController<'_>, inputs: &[Signals]) {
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
    for (k, s) in inputs.iter().enumerate() {
        check(&mut interp, jit, k, s);
    }
    interp.reset();
    jit.reset();
    for (k, s) in inputs.iter().take(3).enumerate() {
        check(&mut interp, jit, k, s);
    }
}

/// Steps `pair` (compiled from `trees`, reading `traced` from its trace rows)
/// and two interpreters over the two loops' input sequences, twice with a
/// reset between, comparing bits. With traced subtrees, both loops must
/// share their R.
pub fn assert_pair_matches(
    pair: &mut PairController<'_>,
    trees: [&Tree; 2],
    inputs: &[Vec<Signals>; 2],
    traced: &[&Tree],
) {
    let reference: Vec<f64> = inputs[0].iter().map(|s| s.r).collect();
    let columns: Vec<Vec<f64>> = traced
        .iter()
        .map(|t| open_loop_column(t, &reference))
        .collect();
    let mut interps = trees.map(Interpreter::new);
    for round in 0..2 {
        for (k, (s0, s1)) in inputs[0].iter().zip(&inputs[1]).enumerate() {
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

/// Every optimization level with every register allocator.
pub const SETTINGS: [(JitOptLevel, JitRegalloc); 5] = [
    (JitOptLevel::None, JitRegalloc::Auto),
    (JitOptLevel::None, JitRegalloc::SinglePass),
    (JitOptLevel::None, JitRegalloc::Backtracking),
    (JitOptLevel::Speed, JitRegalloc::SinglePass),
    (JitOptLevel::Speed, JitRegalloc::Backtracking),
];

/// The JIT's options for one of the [`SETTINGS`], with the IR verifier on.
pub fn options((opt_level, regalloc): (JitOptLevel, JitRegalloc)) -> JitOptions {
    JitOptions {
        opt_level,
        regalloc,
        verify: true,
        ..JitOptions::default()
    }
}
