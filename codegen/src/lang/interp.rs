//! The reference interpreter: the meaning of a controller tree.
//!
//! Strict semantics (docs/model.md §8): every node is evaluated in every cycle, the
//! untaken branch of `I` included, so each `U` node updates its delay slot
//! every cycle and is exactly z⁻¹ (0 at k = 0). The JIT, the simplified form
//! and the emitted Rust are all checked against this implementation.

use crate::lang::controller::Controller;
use crate::lang::ops::{self, Binary};
use crate::lang::tree::{Node, Signal, Signals, Tree};
use crate::lang::walk;

/// One postfix instruction.
#[derive(Clone, Copy, Debug)]
enum Op {
    Const(f64),
    Input(Signal),
    Binary(Binary),
    If,
    Sin,
    /// Push the slot's stored value and store the child's value in its place.
    Delay(u32),
}

/// A tree compiled to postfix order, with one delay slot per `U` node.
///
/// The tree is walked once, in [`Interpreter::new`] ([`walk::fold`]); each
/// cycle then runs the postfix program on an operand stack.
///
/// Delay slots are numbered in prefix order of their `U` nodes; the JIT and
/// the emitter use the same numbering, so their state buffers line up.
#[derive(Clone, Debug)]
pub struct Interpreter {
    ops: Vec<Op>,
    stack: Vec<f64>,
    state: Vec<f64>,
}

impl Interpreter {
    /// Compiles `tree`; the delay state starts at zero.
    pub fn new(tree: &Tree) -> Interpreter {
        let nodes = tree.nodes();
        let delays = tree.delay_count();
        // The postfix program is the walk in the interpreter's order (the
        // prefix array backwards), so delay slots, numbered in prefix order,
        // are handed out from the top.
        let mut slot = delays as u32;
        let mut ops = Vec::with_capacity(nodes.len());
        let mut depth = 0usize;
        let mut max_depth = 0usize;
        walk::fold(nodes, |_, node, _operands| {
            let op = match node {
                Node::Const(c) => Op::Const(c),
                Node::Input(s) => Op::Input(s),
                Node::Add | Node::Sub | Node::Mul | Node::Div => {
                    Op::Binary(Binary::of(node).expect("a binary node"))
                }
                Node::If => Op::If,
                Node::Sin => Op::Sin,
                Node::Delay => {
                    slot -= 1;
                    Op::Delay(slot)
                }
            };
            depth = depth + 1 - node.arity();
            max_depth = max_depth.max(depth);
            ops.push(op);
        });
        Interpreter {
            ops,
            stack: Vec::with_capacity(max_depth),
            state: vec![0.0; delays],
        }
    }

    /// Number of delay slots.
    pub fn delay_slots(&self) -> usize {
        self.state.len()
    }

    /// The delay state: slot `j` holds the last input of the `j`-th `U` node in prefix order.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// Evaluates one cycle and advances the delay state.
    #[inline]
    pub fn eval(&mut self, inputs: &Signals) -> f64 {
        let stack = &mut self.stack;
        stack.clear();
        for op in &self.ops {
            let v = match *op {
                Op::Const(c) => c,
                Op::Input(s) => inputs[s],
                Op::Sin => {
                    let a = stack.pop().expect("operand");
                    ops::sin(a)
                }
                Op::Delay(slot) => {
                    let a = stack.pop().expect("operand");
                    std::mem::replace(&mut self.state[slot as usize], a)
                }
                Op::If => {
                    // Postfix from reversed prefix: the first child is on top.
                    let a = stack.pop().expect("operand");
                    let b = stack.pop().expect("operand");
                    let c = stack.pop().expect("operand");
                    ops::if_positive(a, b, c)
                }
                Op::Binary(op) => {
                    let a = stack.pop().expect("operand");
                    let b = stack.pop().expect("operand");
                    op.apply(a, b)
                }
            };
            stack.push(v);
        }
        stack.pop().expect("result")
    }
}

impl Controller for Interpreter {
    fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = 0.0);
    }

    fn step(&mut self, inputs: &Signals) -> f64 {
        self.eval(inputs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::sexpr::parse;

    fn run(expr: &str, inputs: &[Signals]) -> Vec<f64> {
        let mut it = Interpreter::new(&parse(expr).unwrap());
        inputs.iter().map(|s| it.eval(s)).collect()
    }

    fn sig(r: f64, p: f64) -> Signals {
        Signals {
            r,
            p,
            ..Signals::default()
        }
    }

    #[test]
    fn operand_order_is_left_to_right() {
        assert_eq!(run("(- R P)", &[sig(5.0, 2.0)]), vec![3.0]);
        assert_eq!(run("(/ R P)", &[sig(6.0, 2.0)]), vec![3.0]);
        assert_eq!(
            run("(I R P 7)", &[sig(1.0, 2.0), sig(-1.0, 2.0)]),
            vec![2.0, 7.0]
        );
    }

    #[test]
    fn protected_division_and_nan_condition() {
        assert_eq!(run("(/ R P)", &[sig(1.0, 0.0)]), vec![0.0]);
        assert_eq!(
            run("(/ R P)", &[sig(1.0, -0.0)])[0].to_bits(),
            0.0f64.to_bits()
        );
        assert_eq!(run("(I R 1 2)", &[sig(f64::NAN, 0.0)]), vec![2.0]);
        assert!(run("(/ R P)", &[sig(1.0, f64::NAN)])[0].is_nan());
    }

    #[test]
    fn delay_is_zero_at_first_cycle_then_previous_value() {
        let inputs: Vec<Signals> = (1..=4).map(|k| sig(k as f64, 0.0)).collect();
        assert_eq!(run("(U R)", &inputs), vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(run("(U 5)", &inputs), vec![0.0, 5.0, 5.0, 5.0]);
        assert_eq!(run("(U (U R))", &inputs), vec![0.0, 0.0, 1.0, 2.0]);
    }

    #[test]
    fn untaken_branch_delays_still_update() {
        // The delay sits in the branch taken only from cycle 2 on; strict
        // evaluation means it has been tracking R all along.
        let inputs = [sig(1.0, -1.0), sig(2.0, -1.0), sig(3.0, 1.0)];
        assert_eq!(run("(I P (U R) 0)", &inputs), vec![0.0, 0.0, 2.0]);
    }

    #[test]
    fn delay_slots_follow_prefix_order() {
        let mut it = Interpreter::new(&parse("(+ (U R) (U P))").unwrap());
        it.eval(&sig(1.0, 2.0));
        assert_eq!(it.state(), &[1.0, 2.0]);
        it.reset();
        assert_eq!(it.state(), &[0.0, 0.0]);
    }
}
