//! Every emitted controller is fresh (the manifest renders to exactly the
//! committed files) and reproduces, compiled, the J recorded for it.

use std::path::Path;

use codegen::{Controller, Interpreter, Signals};
use generated::Step;
use gp::export::{Manifest, render_crate};
use gp::sim::pid::{Pid, PidGains};
use gp::sim::{Scenario, simulate};

fn manifest() -> Manifest {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("controllers.toml");
    Manifest::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// An emitted module driven by the simulator. It keeps its own `C` (the
/// control it returned), which is the clamped control the simulator applies.
struct Emitted(Box<dyn Step>);

impl Controller for Emitted {
    fn reset(&mut self) {
        self.0.reset()
    }
    fn step(&mut self, s: &Signals) -> f64 {
        self.0.step(s.r, s.p, s.v, s.a)
    }
}

fn take(name: &str) -> Emitted {
    let (_, c) = generated::controllers()
        .into_iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| {
            panic!("`{name}` is in the manifest but not in the crate: run `servogp generate`")
        });
    Emitted(c)
}

#[test]
fn committed_files_are_fresh() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for (name, text) in render_crate(&manifest()).unwrap() {
        let committed = std::fs::read_to_string(src.join(&name)).unwrap_or_default();
        assert!(
            committed == text,
            "generated/src/{name} is stale: run `servogp generate`"
        );
    }
}

#[test]
fn the_crate_holds_every_controller_of_the_manifest_and_nothing_else() {
    let m = manifest();
    let mut expected: Vec<String> = m
        .champions
        .iter()
        .map(|c| c.name.clone())
        .chain(m.pid.iter().map(|p| p.name.clone()))
        .collect();
    let mut found: Vec<String> = generated::controllers()
        .into_iter()
        .map(|(n, _)| n.to_string())
        .collect();
    expected.sort();
    found.sort();
    assert_eq!(found, expected);
    let sensors: std::collections::BTreeSet<_> = m
        .champions
        .iter()
        .map(|c| format!("{:?}", c.run_config().unwrap().servo.sensor.kind))
        .collect();
    assert_eq!(
        sensors.len(),
        3,
        "one champion per sensor scenario at least: {sensors:?}"
    );
}

#[test]
fn every_champion_reproduces_its_recorded_j_bit_for_bit() {
    for c in manifest().champions {
        let config = c.run_config().unwrap();
        let scenario = Scenario::new(&config.servo).unwrap();
        let compiled = simulate(&scenario, &mut take(&c.name));
        assert_eq!(
            compiled.j.to_bits(),
            c.j.to_bits(),
            "{}: emitted J {:e}, recorded {:e}",
            c.name,
            compiled.j,
            c.j
        );
        // And the reference interpreter on the same (canonical) tree agrees.
        let tree = gp::eval::fitness_tree(&codegen::parse(&c.expr).unwrap());
        let interpreted = simulate(&scenario, &mut Interpreter::new(&tree));
        assert_eq!(interpreted, compiled, "{}", c.name);
    }
}

#[test]
fn the_pid_module_reproduces_the_simulators_pid() {
    for p in manifest().pid {
        let config = gp::runs::config::preset(&p.config).unwrap();
        let scenario = Scenario::new(&config.servo).unwrap();
        let gains = PidGains::from_settling_time(p.settling_time, &config.servo.plant);
        let reference = simulate(
            &scenario,
            &mut Pid::new(gains, config.servo.clock.control_period),
        );
        let compiled = simulate(&scenario, &mut take(&p.name));
        assert_eq!(compiled, reference, "{}", p.name);
        assert_eq!(
            compiled.j.to_bits(),
            p.j.to_bits(),
            "{}: J {:e}, recorded {:e}",
            p.name,
            compiled.j,
            p.j
        );
    }
}
