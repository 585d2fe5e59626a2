//! Hand-written JIT cases: the corners of the language's semantics
//! (protected division, NaN conditions, unit delays, strict evaluation),
//! NaN propagation order and constant folding, the absence of fused
//! multiply-adds, deep and large trees, and the error paths.

use codegen::jit::{
    JitBatch, JitError, JitOptLevel, JitOptions, JitRegalloc, compile_one, disassemble,
};
use codegen::{Controller, Interpreter, Node, Signal, Signals, Tree, parse};
use rand::SeedableRng;
use testkit::TestRng;
use testkit::inputs::{NANS, corner_inputs};
use testkit::jit::{SETTINGS, assert_same_as_interpreter, options};

fn sig(r: f64, c: f64, p: f64, v: f64, a: f64) -> Signals {
    Signals { r, c, p, v, a }
}

/// The JIT's outputs (as bits) for `expr` over `inputs`, checked against
/// the interpreter at both optimization levels.
fn run(expr: &str, inputs: &[Signals]) -> Vec<u64> {
    let tree = parse(expr).unwrap();
    run_tree(&tree, inputs)
}

fn run_tree(tree: &Tree, inputs: &[Signals]) -> Vec<u64> {
    let mut outputs = Vec::new();
    for level in SETTINGS {
        let batch = JitBatch::compile_with(&[tree], &options(level)).unwrap();
        assert_same_as_interpreter(tree, &mut batch.function(0).controller(), inputs);
        let mut jit = batch.function(0).controller();
        let bits: Vec<u64> = inputs.iter().map(|s| jit.step(s).to_bits()).collect();
        if outputs.is_empty() {
            outputs = bits;
        } else {
            assert_eq!(
                outputs,
                bits,
                "opt levels disagree on {expr}",
                expr = codegen::print(tree)
            );
        }
    }
    outputs
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn protected_division_by_signed_zero_is_positive_zero() {
    let inputs = [
        sig(1.0, 0.0, 0.0, 0.0, 0.0),
        sig(-1.0, 0.0, -0.0, 0.0, 0.0),
        sig(f64::NAN, 0.0, 0.0, 0.0, 0.0),
        sig(f64::INFINITY, 0.0, -0.0, 0.0, 0.0),
        sig(6.0, 0.0, 2.0, 0.0, 0.0),
        sig(0.0, 0.0, f64::NAN, 0.0, 0.0),
    ];
    let out = run("(/ R P)", &inputs);
    assert_eq!(out[..5], bits(&[0.0, 0.0, 0.0, 0.0, 3.0]));
    assert!(f64::from_bits(out[5]).is_nan());
    // Constant divisors, folded or not.
    assert_eq!(run("(/ R 0)", &inputs[..1]), bits(&[0.0]));
    assert_eq!(run("(/ R (- 1 1))", &inputs[..1]), bits(&[0.0]));
    assert_eq!(run("(/ 1 (* -1 0))", &inputs[..1]), bits(&[0.0]));
    assert_eq!(run("(/ 0 0)", &inputs[..1]), bits(&[0.0]));
}

#[test]
fn nan_condition_takes_the_else_branch() {
    let inputs = [
        sig(f64::NAN, 1.0, 2.0, 0.0, 0.0),
        sig(1.0, 1.0, 2.0, 0.0, 0.0),
        sig(0.0, 1.0, 2.0, 0.0, 0.0),
        sig(-0.0, 1.0, 2.0, 0.0, 0.0),
        sig(5e-324, 1.0, 2.0, 0.0, 0.0),
        sig(f64::from_bits(NANS[1]), 1.0, 2.0, 0.0, 0.0),
    ];
    assert_eq!(
        run("(I R C P)", &inputs),
        bits(&[2.0, 1.0, 2.0, 2.0, 1.0, 2.0])
    );
    // A NaN-valued branch is passed through unchanged.
    let nan = f64::from_bits(NANS[3]);
    assert_eq!(
        run("(I R C P)", &[sig(1.0, nan, 0.0, 0.0, 0.0)]),
        vec![NANS[3]]
    );
}

#[test]
fn unit_delay_is_zero_first_then_the_previous_value() {
    let inputs: Vec<Signals> = (1..=5).map(|k| sig(k as f64, 0.0, 0.0, 0.0, 0.0)).collect();
    assert_eq!(run("(U R)", &inputs), bits(&[0.0, 1.0, 2.0, 3.0, 4.0]));
    assert_eq!(run("(U 5)", &inputs), bits(&[0.0, 5.0, 5.0, 5.0, 5.0]));
    assert_eq!(run("(U (U R))", &inputs), bits(&[0.0, 0.0, 1.0, 2.0, 3.0]));
    assert_eq!(
        run("(+ (U R) (U (U R)))", &inputs),
        bits(&[0.0, 1.0, 3.0, 5.0, 7.0])
    );
    assert_eq!(
        run("(U (+ R (U R)))", &inputs),
        bits(&[0.0, 1.0, 3.0, 5.0, 7.0])
    );
}

#[test]
fn untaken_branches_still_update_their_delays() {
    let inputs = [
        sig(1.0, 0.0, -1.0, 0.0, 0.0),
        sig(2.0, 0.0, -1.0, 0.0, 0.0),
        sig(3.0, 0.0, 1.0, 0.0, 0.0),
        sig(4.0, 0.0, -1.0, 0.0, 0.0),
        sig(5.0, 0.0, 1.0, 0.0, 0.0),
    ];
    assert_eq!(
        run("(I P (U R) 0)", &inputs),
        bits(&[0.0, 0.0, 2.0, 0.0, 4.0])
    );
    assert_eq!(
        run("(I P 0 (U R))", &inputs),
        bits(&[0.0, 1.0, 0.0, 3.0, 0.0])
    );
    // The condition itself can be delayed, and both branches hold delays.
    assert_eq!(
        run("(I (U P) (U R) (U (U R)))", &inputs),
        bits(&[0.0, 0.0, 1.0, 3.0, 3.0])
    );
}

#[test]
fn delay_state_follows_prefix_order_and_resets() {
    let tree = parse("(+ (U R) (* (U P) (U (U C))))").unwrap();
    let batch = compile_one(&tree).unwrap();
    let mut jit = batch.function(0).controller();
    assert_eq!(jit.delay_slots(), 4);
    jit.step(&sig(1.0, 3.0, 2.0, 0.0, 0.0));
    // Slots in prefix order: (U R), (U P), (U (U C)), (U C).
    assert_eq!(jit.state(), &[1.0, 2.0, 0.0, 3.0]);
    jit.reset();
    assert_eq!(jit.state(), &[0.0; 4]);
}

#[test]
fn nan_operands_propagate_like_the_interpreter() {
    // x86 returns the NaN of the first operand when both are NaN, so the
    // operand order of every binary operation is visible in the bits.
    for op in ["+", "-", "*", "/"] {
        for (a, b) in [(0, 1), (1, 0), (2, 3), (3, 2), (4, 1), (1, 5)] {
            let inputs = [sig(
                f64::from_bits(NANS[a]),
                f64::from_bits(NANS[b]),
                0.0,
                0.0,
                0.0,
            )];
            run(&format!("({op} R C)"), &inputs);
            run(&format!("({op} C R)"), &inputs);
            run(&format!("({op} (U R) (U C))"), &[inputs[0], inputs[0]]);
            run(&format!("({op} R (- 0 (S C)))"), &inputs);
        }
    }
    // One operand computed (the x86 default NaN from inf - inf), one loaded.
    let inputs = [sig(f64::from_bits(NANS[2]), 0.0, 0.0, 0.0, f64::INFINITY)];
    let first = run("(+ R (- A A))", &inputs);
    let second = run("(+ (- A A) R)", &inputs);
    assert_eq!(first, vec![NANS[2]]);
    assert_eq!(second, vec![0xfff8_0000_0000_0000]);
}

#[test]
fn constant_folding_never_changes_nan_bits() {
    // inf - inf, 0 * inf and inf / inf are NaN: Cranelift must leave them to
    // the hardware, which gives the same default NaN as the interpreter.
    let inputs = [sig(f64::from_bits(NANS[2]), 0.0, 0.0, 0.0, 0.0)];
    for expr in [
        "(- (* 1e300 1e300) (* 1e300 1e300))",
        "(* 0 (* 1e300 1e300))",
        "(/ (* 1e300 1e300) (* 1e300 1e300))",
        "(+ (- (* 1e300 1e300) (* 1e300 1e300)) R)",
        "(+ R (- (* 1e300 1e300) (* 1e300 1e300)))",
        "(S (* 1e300 1e300))",
        "(U (- (* 1e300 1e300) (* 1e300 1e300)))",
        "(I (- (* 1e300 1e300) (* 1e300 1e300)) 1 2)",
    ] {
        run(expr, &[inputs[0], inputs[0]]);
    }
    assert_eq!(
        run("(- (* 1e300 1e300) (* 1e300 1e300))", &inputs),
        vec![0xfff8_0000_0000_0000]
    );
    // NaN constants built programmatically (the parser rejects them).
    for nan in NANS {
        let c = Node::Const(f64::from_bits(nan));
        for op in [Node::Add, Node::Sub, Node::Mul, Node::Div] {
            for other in [
                Node::Const(2.0),
                Node::Const(f64::from_bits(NANS[1])),
                Node::Input(Signal::R),
            ] {
                run_tree(&Tree::from_prefix(vec![op, c, other]).unwrap(), &inputs);
                run_tree(&Tree::from_prefix(vec![op, other, c]).unwrap(), &inputs);
            }
        }
        assert_eq!(run_tree(&Tree::leaf(c), &inputs), vec![nan]);
    }
}

#[test]
fn exact_rounding_no_fused_multiply_add() {
    // a*b + c rounded twice differs from fma(a, b, c) for these inputs.
    let (a, b, c) = (1.0 + f64::EPSILON, 1.0 - f64::EPSILON, -1.0);
    assert_ne!((a * b + c).to_bits(), a.mul_add(b, c).to_bits());
    let inputs = [sig(a, b, c, 0.0, 0.0)];
    assert_eq!(run("(+ (* R C) P)", &inputs), vec![(a * b + c).to_bits()]);
    assert_eq!(
        run("(- (* R C) (- 0 P))", &inputs),
        vec![(a * b - (0.0 - c)).to_bits()]
    );
    for level in SETTINGS {
        let listing = disassemble(
            &parse("(+ (* R C) (- P (* V A)))").unwrap(),
            &options(level),
        )
        .unwrap();
        assert!(
            listing.contains("mulsd"),
            "listing has the multiplies:\n{listing}"
        );
        assert!(
            !listing.contains("fmadd") && !listing.contains("fmsub") && !listing.contains("fnm"),
            "fused multiply-add in\n{listing}"
        );
    }
}

#[test]
fn constant_and_input_roots() {
    let inputs = [sig(1.5, -2.0, 3.0, -0.0, f64::from_bits(NANS[3]))];
    assert_eq!(run("42", &inputs), bits(&[42.0]));
    assert_eq!(run("-0", &inputs), vec![(-0.0f64).to_bits()]);
    assert_eq!(run("V", &inputs), vec![(-0.0f64).to_bits()]);
    assert_eq!(run("A", &inputs), vec![NANS[3]]);
    assert_eq!(run("(S 0)", &inputs), bits(&[0.0]));
    assert_eq!(run("(S R)", &inputs), bits(&[libm::sin(1.5)]));
}

/// `op(op(op(... leaf ...)))` nested `depth` levels deep, with the chain on
/// the left (`left = true`) or right of each binary node.
fn chain(op: Node, depth: usize, left: bool) -> Tree {
    let mut nodes = Vec::with_capacity(2 * depth + 1);
    if left {
        // Prefix: op op op ... V 1 R 2 R 3 ...: the chain comes first.
        nodes.extend(std::iter::repeat_n(op, depth));
        nodes.push(Node::Input(Signal::V));
        for k in 0..depth {
            nodes.push(if k % 2 == 0 {
                Node::Input(Signal::R)
            } else {
                Node::Const((k % 7) as f64 + 0.5)
            });
        }
    } else {
        for k in 0..depth {
            nodes.push(op);
            nodes.push(if k % 2 == 0 {
                Node::Input(Signal::R)
            } else {
                Node::Const((k % 7) as f64 + 0.5)
            });
        }
        nodes.push(Node::Input(Signal::V));
    }
    Tree::from_prefix(nodes).unwrap()
}

#[test]
fn deep_trees_compile_without_overflowing_the_stack() {
    let mut rng = TestRng::seed_from_u64(0xdeef);
    let inputs = corner_inputs(&mut rng, 20);
    let mut trees = vec![
        chain(Node::Sub, 100_000, true),
        chain(Node::Sub, 100_000, false),
    ];
    let mut unary = vec![Node::Sin; 50_000];
    unary.extend(std::iter::repeat_n(Node::Delay, 50_000));
    unary.push(Node::Input(Signal::P));
    trees.push(Tree::from_prefix(unary).unwrap());
    // Many long-lived values: a left-leaning chain of sines of the input.
    let mut sines = vec![Node::Add; 20_000];
    sines.push(Node::Input(Signal::V));
    for _ in 0..20_000 {
        sines.extend([Node::Sin, Node::Input(Signal::R)]);
    }
    trees.push(Tree::from_prefix(sines).unwrap());
    // The allocators that must work at any size (the single-pass one is
    // only chosen by `Auto` for small trees).
    for tree in &trees {
        for opt_level in [JitOptLevel::None, JitOptLevel::Speed] {
            for regalloc in [JitRegalloc::Auto, JitRegalloc::Backtracking] {
                let opts = JitOptions {
                    opt_level,
                    regalloc,
                    verify: false,
                    ..JitOptions::default()
                };
                let batch = JitBatch::compile_with(&[tree], &opts).unwrap();
                assert_same_as_interpreter(tree, &mut batch.function(0).controller(), &inputs);
            }
        }
    }
}

#[test]
fn long_sine_chains_keep_the_stack_frame_small() {
    // With one spill slot per value live across a call, this chain would
    // need a 2.4 MB frame, more than a test thread's 2 MiB stack; the
    // default options must compile it into a small frame.
    let mut nodes = vec![Node::Sin; 150_000];
    nodes.push(Node::Input(Signal::V));
    let tree = Tree::from_prefix(nodes).unwrap();
    let batch = compile_one(&tree).unwrap();
    let inputs = [sig(0.0, 0.0, 0.0, 1.0, 0.0), sig(0.0, 0.0, 0.0, -3.0, 0.0)];
    assert_same_as_interpreter(&tree, &mut batch.function(0).controller(), &inputs);
    // Small trees get the single-pass allocator, with a modest frame.
    let mut small = vec![Node::Sin; codegen::jit::SINGLE_PASS_MAX_NODES - 1];
    small.push(Node::Input(Signal::V));
    let small = Tree::from_prefix(small).unwrap();
    let batch = compile_one(&small).unwrap();
    assert_same_as_interpreter(&small, &mut batch.function(0).controller(), &inputs);
}

#[test]
fn oversized_trees_are_a_clean_error() {
    let small = parse("(+ R P)").unwrap();
    let big = chain(Node::Add, 1000, false);
    let opts = JitOptions {
        max_nodes: 100,
        ..JitOptions::default()
    };
    let err = JitBatch::compile_with(&[&small, &big], &opts).unwrap_err();
    assert_eq!(
        err,
        JitError::TreeTooLarge {
            index: 1,
            nodes: 2001,
            limit: 100
        }
    );
    assert_eq!(
        err.to_string(),
        "tree 1 of the batch has 2001 nodes, more than the JIT limit of 100"
    );
}

#[test]
fn batch_indexing_and_empty_batches() {
    let empty = JitBatch::compile(&[]).unwrap();
    assert!(empty.is_empty());
    assert!(empty.get(0).is_none());
    let trees = [parse("(U R)").unwrap(), parse("(* 2 C)").unwrap()];
    let batch = JitBatch::compile(&[&trees[0], &trees[1]]).unwrap();
    assert_eq!(batch.len(), 2);
    assert!(batch.get(2).is_none());
    let f = batch.function(1);
    assert_eq!(f.delay_slots(), 0);
    let mut state: [f64; 0] = [];
    assert_eq!(f.eval(&sig(0.0, 4.0, 0.0, 0.0, 0.0), &mut state), 8.0);
    let delays: Vec<usize> = batch.functions().map(|f| f.delay_slots()).collect();
    assert_eq!(delays, vec![1, 0]);
}

#[test]
fn jit_controller_is_a_controller() {
    let tree = parse("(+ (U R) C)").unwrap();
    let batch = compile_one(&tree).unwrap();
    let mut controllers: Vec<Box<dyn Controller + '_>> = vec![
        Box::new(Interpreter::new(&tree)),
        Box::new(batch.function(0).controller()),
    ];
    for c in &mut controllers {
        assert_eq!(c.step(&sig(3.0, 1.0, 0.0, 0.0, 0.0)), 1.0);
        assert_eq!(c.step(&sig(0.0, 1.0, 0.0, 0.0, 0.0)), 4.0);
        c.reset();
        assert_eq!(c.step(&sig(0.0, 1.0, 0.0, 0.0, 0.0)), 1.0);
    }
}

/// `call` instructions (sine calls) in the machine code of `tree`.
fn sine_calls(tree: &Tree, level: (JitOptLevel, JitRegalloc)) -> usize {
    let listing = disassemble(tree, &options(level)).unwrap();
    listing
        .lines()
        .filter(|l| l.trim_start().starts_with("call"))
        .count()
}

#[test]
fn repeated_delay_free_subtrees_are_computed_once() {
    // Two identical sines; a third sine over a delay (its slot has state of its own).
    let shared = parse("(+ (S (* R P)) (- (S (* R P)) (S (U (* R P)))))").unwrap();
    // Constants compare bitwise: 0 and −0 are different subtrees.
    let signed = Tree::from_prefix(vec![
        Node::Add,
        Node::Sin,
        Node::Mul,
        Node::Input(Signal::R),
        Node::Const(0.0),
        Node::Sin,
        Node::Mul,
        Node::Input(Signal::R),
        Node::Const(-0.0),
    ])
    .unwrap();
    // Delay subtrees are never shared: (U R) twice keeps two slots.
    let delays = parse("(* (S (U R)) (S (U R)))").unwrap();
    for level in SETTINGS {
        assert_eq!(sine_calls(&shared, level), 2, "{level:?}");
        assert_eq!(sine_calls(&signed, level), 2, "{level:?}");
        assert_eq!(sine_calls(&delays, level), 2, "{level:?}");
    }
    let mut rng = TestRng::seed_from_u64(29);
    let inputs = corner_inputs(&mut rng, 300);
    for tree in [&shared, &signed, &delays] {
        run_tree(tree, &inputs);
    }
    // Shared NaN-producing subtrees keep their payloads.
    let nan = parse("(+ (/ (- R P) (* V V)) (- (/ (- R P) (* V V)) R))").unwrap();
    let nans: Vec<Signals> = NANS
        .iter()
        .map(|&bits| {
            sig(
                f64::from_bits(bits),
                1.0,
                f64::from_bits(bits ^ 1),
                2.0,
                0.0,
            )
        })
        .collect();
    run_tree(&nan, &nans);
}
