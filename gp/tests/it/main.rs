//! gp's integration tests, one binary (one link of the simulator and
//! Cranelift instead of one per file). Most modules drive the `servogp`
//! binary as a subprocess in a temporary directory of their own (`common`
//! runs it); the rest use the library: the engine with fake evaluators, the
//! closed loop, the lanes against the scalar loop. Tests run on parallel
//! threads of one process, so none changes the process's environment or
//! working directory.

mod browser;
mod cli;
mod common;
mod compare;
mod crash_safety;
mod deployable;
mod diff;
mod docs_figures;
mod engine_run;
mod experiment;
mod explain;
mod export;
mod fake_fitness;
mod figures;
mod figures_tree;
mod hostile_input;
mod interrupt_resume;
mod lanes_equivalence;
mod numerics;
mod outcome_keys;
mod pareto;
mod pid_tree;
mod report;
mod search_cli;
mod search_engine;
mod sim_loop;
mod study;
mod symmetry;
mod tune;
