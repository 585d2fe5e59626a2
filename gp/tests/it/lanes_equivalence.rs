//! The lockstep lanes against the scalar reference loop: every outcome bit for bit
//! (J, MSE, zero crossings, direction changes, penalty, validity), for PID controllers, random trees (interpreted and JIT-compiled), controllers
//! that go non-finite at chosen cycles, all three sensors and all trajectories.

use codegen::jit::JitBatch;
use codegen::{Controller, Interpreter, Signal, Signals, Tree};
use gp::engine::EngineRng;
use gp::engine::build::{BuildMethod, Primitives};
use gp::sim::closed_loop::{simulate_lanes, simulate_lanes_with};
use gp::sim::params::{Oscillation, SensorKind, ServoParams, TrajectoryKind};
use gp::sim::pid::{Pid, PidGains};
use gp::sim::plant::Kernel;
use gp::sim::{Outcome, Scenario, simulate};
use rand::SeedableRng;

/// A PID that turns non-finite from cycle `fail_at` on.
struct FailingPid {
    pid: Pid,
    cycle: usize,
    fail_at: usize,
    value: f64,
}

impl Controller for FailingPid {
    fn reset(&mut self) {
        self.pid.reset();
        self.cycle = 0;
    }
    fn step(&mut self, inputs: &Signals) -> f64 {
        let u = self.pid.step(inputs);
        self.cycle += 1;
        if self.cycle > self.fail_at {
            self.value
        } else {
            u
        }
    }
}

fn random_trees(count: usize, seed: u64) -> Vec<Tree> {
    let primitives = Primitives::from_parts(
        vec![Signal::R, Signal::C, Signal::P, Signal::V, Signal::A],
        1,
        100,
    );
    let mut rng = EngineRng::seed_from_u64(seed);
    (0..count)
        .map(|i| {
            let method = if i % 2 == 0 {
                BuildMethod::Grow
            } else {
                BuildMethod::Full
            };
            primitives.build(method, 2 + i % 6, &mut rng)
        })
        .collect()
}

fn controllers(scn: &Scenario, trees: &[Tree]) -> Vec<Box<dyn Controller>> {
    let period = scn.params().clock.control_period;
    let mut out: Vec<Box<dyn Controller>> = Vec::new();
    for ts in [0.1, 0.3, 0.57, 1.0, 2.5] {
        out.push(Box::new(Pid::new(
            PidGains::from_settling_time(ts, &scn.params().plant),
            period,
        )));
    }
    for (fail_at, value) in [(0, f64::NAN), (3, f64::INFINITY), (4321, f64::NEG_INFINITY)] {
        out.push(Box::new(FailingPid {
            pid: Pid::new(
                PidGains::from_settling_time(0.4, &scn.params().plant),
                period,
            ),
            cycle: 0,
            fail_at,
            value,
        }));
    }
    for t in trees {
        out.push(Box::new(Interpreter::new(t)));
    }
    out
}

fn bits(o: &Outcome) -> ((u64, u64, u32, u32), bool, bool) {
    (o.bits(), o.penalized, o.valid)
}

#[test]
fn lanes_match_scalar_for_every_sensor_and_trajectory() {
    let trees = random_trees(30, 7);
    let mut kernels = vec![Kernel::Baseline, Kernel::detect()];
    kernels.dedup();
    for sensor in [SensorKind::Ideal, SensorKind::RealA, SensorKind::RealB] {
        for trajectory in [
            TrajectoryKind::Learning,
            TrajectoryKind::CompositeA,
            TrajectoryKind::CompositeB,
        ] {
            let mut params = ServoParams::default();
            params.sensor.kind = sensor;
            params.trajectory.kind = trajectory;
            let scn = Scenario::new(&params).unwrap();
            let reference: Vec<Outcome> = controllers(&scn, &trees)
                .iter_mut()
                .map(|c| simulate(&scn, c))
                .collect();
            assert!(reference.iter().any(|o| !o.valid));
            assert!(reference.iter().any(|o| o.valid));
            for &kernel in &kernels {
                let mut ctrls = controllers(&scn, &trees);
                let lanes = simulate_lanes_with(&scn, &mut ctrls, kernel);
                assert_eq!(lanes.len(), reference.len());
                for (i, (a, b)) in lanes.iter().zip(&reference).enumerate() {
                    assert_eq!(
                        bits(a),
                        bits(b),
                        "{sensor:?} {trajectory:?} {kernel:?} controller {i}: {a:?} vs {b:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn jit_lanes_match_interpreted_scalar() {
    let mut trees = random_trees(70, 11);
    // Random trees mostly saturate or go non-finite: add controllers that change direction.
    for expr in [
        "(I (- R (+ P (U V))) 10 0)",
        "(- (* 600 (- R P)) (* 40 V))",
        "(+ (* 27 (- R P)) (U (S V)))",
    ] {
        trees.push(codegen::parse(expr).unwrap());
    }
    let refs: Vec<&Tree> = trees.iter().collect();
    let batch = JitBatch::compile(&refs).unwrap();
    for oscillation in [Oscillation::ZeroCrossings, Oscillation::DirectionChanges] {
        let mut params = ServoParams::default();
        params.fitness.oscillation = oscillation;
        let scn = Scenario::new(&params).unwrap();
        let mut jit: Vec<_> = batch.functions().map(|f| f.controller()).collect();
        let lanes = simulate_lanes(&scn, &mut jit);
        let (mut counted, mut penalized) = (0, 0);
        for (i, t) in trees.iter().enumerate() {
            let reference = simulate(&scn, &mut Interpreter::new(t));
            assert_eq!(
                bits(&lanes[i]),
                bits(&reference),
                "{oscillation:?} tree {i}: {t}"
            );
            counted += usize::from(reference.direction_changes > 0);
            penalized += usize::from(reference.penalized);
        }
        // The comparison means something: trees change direction, and some are penalized.
        assert!(counted >= 3, "{oscillation:?}: {counted} trees with D > 0");
        assert!(penalized > 0, "{oscillation:?}");
    }
}

#[test]
fn paired_jit_lanes_match_interpreted_scalar() {
    // 71 trees: two full chunks of 16 pairs and a last chunk with a tree paired with itself.
    let trees = random_trees(71, 23);
    for oscillation in [Oscillation::ZeroCrossings, Oscillation::DirectionChanges] {
        let mut params = ServoParams::default();
        params.fitness.oscillation = oscillation;
        let scn = Scenario::new(&params).unwrap();
        let reference = gp::eval::evaluator::simulate_reference(&scn, &trees);
        for (name, fast) in [
            (
                "one thread",
                gp::eval::evaluator::simulate_fastest(&scn, &trees),
            ),
            (
                "all threads",
                gp::eval::evaluator::simulate_fastest_parallel(&scn, &trees),
            ),
            (
                "JIT, scalar loop",
                gp::eval::evaluator::simulate_jit_scalar(&scn, &trees),
            ),
        ] {
            for (i, t) in trees.iter().enumerate() {
                assert_eq!(
                    bits(&fast[i]),
                    bits(&reference[i]),
                    "{oscillation:?} {name}, tree {i}: {t}"
                );
            }
        }
    }
}
