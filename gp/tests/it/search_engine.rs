//! The search options beyond the paper (docs/model.md §13) through the
//! engine's public API with cheap fake evaluators: elitism keeps the best,
//! constant mutation changes constants only, seeds land in generation 0,
//! the hall of fame is a Pareto front holding the best, islands migrate and
//! restart, the nursery is rebuilt and shielded, and every option resumes from a snapshot bit for bit and gives
//! the same run at any thread count.

use codegen::{Node, Tree};
use gp::engine::{Engine, Evaluator, GpParams, Individual, NoObserver, RunSummary};
use rayon::prelude::*;

use crate::fake_fitness::hashed_fitness;

/// Hash-derived J, evaluated in parallel; complexity is the node count.
struct HashEvaluator;

impl Evaluator for HashEvaluator {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        trees.par_iter().map(|t| hashed_fitness(t)).collect()
    }
}

/// J = Σ (c − 37.25)² over the tree's constants plus its size: smooth in
/// the constants, so constant tuning has something to find.
struct ConstantsEvaluator;

fn constants_fitness(tree: &Tree) -> f64 {
    let constants: Vec<f64> = tree
        .nodes()
        .iter()
        .filter_map(|n| match n {
            Node::Const(c) => Some(*c),
            _ => None,
        })
        .collect();
    if constants.is_empty() {
        return 1e6;
    }
    constants.iter().map(|c| (c - 37.25).powi(2)).sum::<f64>() + tree.len() as f64 * 1e-3
}

impl Evaluator for ConstantsEvaluator {
    fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
        trees.par_iter().map(|t| constants_fitness(t)).collect()
    }
}

fn base() -> GpParams {
    GpParams {
        population: 120,
        generations: 16,
        stop_on_ideal: false,
        ..GpParams::default()
    }
}

/// Each option alone, as the engine sees it.
fn variants() -> Vec<(&'static str, GpParams)> {
    vec![
        (
            "elites",
            GpParams {
                elites: 3,
                ..base()
            },
        ),
        (
            "constant mutation",
            GpParams {
                constant_mutation_prob: 0.2,
                ..base()
            },
        ),
        (
            "seeds",
            GpParams {
                seeds: vec!["(* 30 (- R P))".into(), "(+ C (U P))".into()],
                ..base()
            },
        ),
        (
            "hall of fame",
            GpParams {
                hall_of_fame: true,
                ..base()
            },
        ),
        (
            "islands",
            GpParams {
                islands: 4,
                migration_interval: 3,
                migrants: 2,
                island_restart: 4,
                elites: 1,
                ..base()
            },
        ),
        (
            "nursery",
            GpParams {
                nursery_every: 4,
                islands: 3,
                migration_interval: 2,
                elites: 1,
                ..base()
            },
        ),
        (
            "tuning",
            GpParams {
                tune_every: 3,
                tune_best: 2,
                tune_share: 0.05,
                tune_evaluations: 20,
                ..base()
            },
        ),
    ]
}

fn run_in_pool(threads: usize, params: &GpParams, seed: u64) -> RunSummary {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        Engine::new(params.clone(), seed)
            .unwrap()
            .run(&HashEvaluator, &mut NoObserver)
    })
}

#[test]
fn every_option_gives_the_same_run_at_one_and_two_threads() {
    for (name, params) in variants() {
        let one = run_in_pool(1, &params, 5);
        let two = run_in_pool(2, &params, 5);
        assert_eq!(one, two, "{name}");
    }
}

#[test]
fn every_option_resumes_from_a_snapshot_bit_for_bit() {
    for (name, params) in variants() {
        let uninterrupted = {
            let mut engine = Engine::new(params.clone(), 6).unwrap();
            let summary = engine.run(&HashEvaluator, &mut NoObserver);
            (summary, serde_json::to_string(&engine).unwrap())
        };
        let mut engine = Engine::new(params.clone(), 6).unwrap();
        for _ in 0..7 {
            engine.step(&HashEvaluator, &mut NoObserver);
        }
        let json = serde_json::to_string(&engine).unwrap();
        let mut resumed: Engine = serde_json::from_str(&json).unwrap();
        let summary = resumed.run(&HashEvaluator, &mut NoObserver);
        assert_eq!(summary, uninterrupted.0, "{name}");
        assert_eq!(
            serde_json::to_string(&resumed).unwrap(),
            uninterrupted.1,
            "{name}: the final state, hall of fame and island records included"
        );
    }
}

#[test]
fn the_defaults_write_none_of_the_options_into_a_snapshot() {
    let mut engine = Engine::new(base(), 1).unwrap();
    engine.step(&HashEvaluator, &mut NoObserver);
    let json = serde_json::to_string(&engine).unwrap();
    for key in [
        "hall_of_fame",
        "islands",
        "tuning_evaluations",
        "tuned",
        "elites",
        "seeds",
        "constant_mutation_prob",
        "tune_",
        "migra",
    ] {
        assert!(!json.contains(key), "{key} in a default snapshot");
    }
}

#[test]
fn with_elites_the_best_of_each_generation_never_gets_worse() {
    let best_per_generation = |elites| {
        let params = GpParams {
            elites,
            generations: 30,
            ..base()
        };
        let summary = Engine::new(params, 11)
            .unwrap()
            .run(&HashEvaluator, &mut NoObserver);
        summary.stats.iter().map(|s| s.best_j).collect::<Vec<_>>()
    };
    let plain = best_per_generation(0);
    assert!(
        plain.windows(2).any(|w| w[1] > w[0]),
        "without elitism this run must lose its best at some generation: {plain:?}"
    );
    for elites in [1, 5] {
        let kept = best_per_generation(elites);
        assert!(
            kept.windows(2).all(|w| w[1] <= w[0]),
            "{elites} elites: {kept:?}"
        );
    }
}

#[test]
fn constant_mutation_alone_changes_constants_and_never_shapes() {
    let params = GpParams {
        reproduction_prob: 0.0,
        crossover_prob: 0.0,
        mutation_prob: 0.0,
        constant_mutation_prob: 1.0,
        generations: 6,
        ..base()
    };
    let mut engine = Engine::new(params, 3).unwrap();
    engine.step(&HashEvaluator, &mut NoObserver);
    let shape = |t: &Tree| -> Vec<String> {
        t.nodes()
            .iter()
            .map(|n| match n {
                Node::Const(_) => "c".to_string(),
                other => format!("{other:?}"),
            })
            .collect()
    };
    let shapes: std::collections::HashSet<Vec<String>> =
        engine.population().iter().map(|i| shape(&i.tree)).collect();
    let first: Vec<Tree> = engine.population().iter().map(|i| i.tree.clone()).collect();
    while engine.step(&HashEvaluator, &mut NoObserver) {}
    let mut changed = 0;
    for ind in engine.population() {
        assert!(shapes.contains(&shape(&ind.tree)), "a new shape appeared");
        for node in ind.tree.nodes() {
            if let Node::Const(c) = node {
                assert!((1.0..=100.0).contains(c) && c.fract() == 0.0, "{c}");
            }
        }
        changed += usize::from(!first.contains(&ind.tree));
    }
    assert!(changed > 0, "constant mutation changed nothing");
}

#[test]
fn seeds_take_the_first_slots_of_generation_zero_and_leave_the_rest() {
    let seeds = vec!["(* 30 (- R P))".to_string(), "(+ C (U P))".to_string()];
    let mut seeded = Engine::new(
        GpParams {
            seeds: seeds.clone(),
            ..base()
        },
        4,
    )
    .unwrap();
    let mut plain = Engine::new(base(), 4).unwrap();
    seeded.step(&HashEvaluator, &mut NoObserver);
    plain.step(&HashEvaluator, &mut NoObserver);
    for (i, seed) in seeds.iter().enumerate() {
        assert_eq!(seeded.population()[i].tree, codegen::parse(seed).unwrap());
        assert_eq!(
            seeded.population()[i].fitness,
            hashed_fitness(&codegen::parse(seed).unwrap())
        );
    }
    assert_eq!(seeded.population()[2..], plain.population()[2..]);
}

#[test]
fn the_hall_of_fame_is_a_pareto_front_holding_the_best_j() {
    let params = GpParams {
        hall_of_fame: true,
        generations: 25,
        ..base()
    };
    let mut engine = Engine::new(params, 8).unwrap();
    let mut offered: Vec<(f64, usize)> = Vec::new();
    while !engine.is_finished() {
        engine.step(&HashEvaluator, &mut NoObserver);
        offered.extend(
            engine
                .population()
                .iter()
                .filter(|i| i.fitness.is_finite())
                .map(|i| (i.fitness, i.tree.len())),
        );
    }
    let front = engine.hall_of_fame().unwrap().members();
    assert!(front.len() >= 2, "{front:?}");
    for m in front {
        assert_eq!(m.fitness, hashed_fitness(&m.tree));
        assert_eq!(m.complexity, m.tree.len());
        for other in front {
            let dominates = other.complexity <= m.complexity
                && other.fitness <= m.fitness
                && (other.complexity, other.fitness.to_bits())
                    != (m.complexity, m.fitness.to_bits());
            assert!(!dominates, "{m:?} is dominated by {other:?}");
        }
    }
    // Nothing ever offered dominates a member, and the run's best is on it.
    for &(j, n) in &offered {
        assert!(
            front.iter().any(|m| m.complexity <= n && m.fitness <= j),
            "({j}, {n}) is not covered by the front"
        );
    }
    let best = engine.best().unwrap().0;
    assert_eq!(front.last().unwrap().fitness, best.fitness);
}

/// The individual of the lowest J, the earlier among equals.
fn lowest_j(individuals: &[Individual]) -> Individual {
    individuals
        .iter()
        .min_by(|a, b| a.fitness.total_cmp(&b.fitness))
        .unwrap()
        .clone()
}

#[test]
fn the_nursery_is_rebuilt_on_schedule_and_receives_no_migrants() {
    // With reproduction only, an island's bred individuals are copies of its
    // own last generation, so anything else in it came by migration or by a
    // rebuild.
    let params = GpParams {
        islands: 3,
        nursery_every: 3,
        migration_interval: 1,
        migrants: 2,
        reproduction_prob: 1.0,
        crossover_prob: 0.0,
        mutation_prob: 0.0,
        ..base()
    };
    let ranges = params.island_ranges();
    let mut engine = Engine::new(params.clone(), 5).unwrap();
    engine.step(&HashEvaluator, &mut NoObserver);
    for generation in 1..=6 {
        let before_population = engine.population().to_vec();
        let before: Vec<Tree> = before_population.iter().map(|i| i.tree.clone()).collect();
        engine.step(&HashEvaluator, &mut NoObserver);
        let after = engine.population();
        let nursery_before = &before[ranges[0].clone()];
        let kept = after[ranges[0].clone()]
            .iter()
            .filter(|ind| nursery_before.contains(&ind.tree))
            .count();
        if generation % 3 == 0 {
            assert!(
                kept < ranges[0].len() / 2,
                "generation {generation}: the nursery was not rebuilt"
            );
        } else {
            assert_eq!(
                kept,
                ranges[0].len(),
                "generation {generation}: a migrant entered the nursery"
            );
        }
        // The chain still carries the nursery's best upward.
        let nursery_best = lowest_j(&before_population[ranges[0].clone()]).tree;
        assert!(
            after[ranges[1].clone()]
                .iter()
                .any(|ind| ind.tree == nursery_best),
            "generation {generation}: the nursery's best did not reach island 1"
        );
    }
}

#[test]
fn islands_exchange_their_best_and_restart_when_stagnant() {
    // A constant J never improves, so with island_restart = 2 every island
    // restarts from fresh trees at generations 3, 6, …; migration every 2.
    struct Flat;
    impl Evaluator for Flat {
        fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
            vec![0.5; trees.len()]
        }
    }
    let params = GpParams {
        islands: 3,
        island_restart: 2,
        migration_interval: 2,
        migrants: 1,
        generations: 8,
        ..base()
    };
    let summary = Engine::new(params.clone(), 2)
        .unwrap()
        .run(&Flat, &mut NoObserver);
    let evaluated: Vec<u64> = summary.stats.iter().map(|s| s.evaluations).collect();
    // A restart evaluates a whole population of fresh trees (less the migrants
    // that replace some of them).
    assert_eq!(evaluated[0], 120);
    assert!(evaluated[3] >= 117, "{evaluated:?}");
    assert!(evaluated[1] < 117, "{evaluated:?}");

    // Migration: island 1 holds island 0's best right after a migration.
    let params = GpParams {
        islands: 3,
        migration_interval: 1,
        migrants: 1,
        generations: 2,
        ..base()
    };
    let mut engine = Engine::new(params.clone(), 9).unwrap();
    engine.step(&HashEvaluator, &mut NoObserver);
    let ranges = params.island_ranges();
    let best0 = lowest_j(&engine.population()[ranges[0].clone()]);
    engine.step(&HashEvaluator, &mut NoObserver);
    assert!(
        engine.population()[ranges[1].clone()]
            .iter()
            .any(|i| i.tree == best0.tree && i.fitness == best0.fitness),
        "island 0's best did not arrive in island 1"
    );
}

#[test]
fn tuning_improves_constants_lamarckian_and_counts_its_evaluations() {
    let params = GpParams {
        tune_every: 1,
        tune_best: 3,
        tune_evaluations: 40,
        generations: 4,
        ..base()
    };
    let tuned = Engine::new(params.clone(), 12)
        .unwrap()
        .run(&ConstantsEvaluator, &mut NoObserver);
    let plain = Engine::new(
        GpParams {
            tune_every: 0,
            ..params
        },
        12,
    )
    .unwrap()
    .run(&ConstantsEvaluator, &mut NoObserver);
    assert!(
        tuned.best.fitness < plain.best.fitness,
        "tuned {} against {}",
        tuned.best.fitness,
        plain.best.fitness
    );
    assert_eq!(tuned.best.fitness, constants_fitness(&tuned.best.tree));
    assert!(tuned.stats.iter().all(|s| s.tuned == 3));
    assert!(
        tuned
            .stats
            .iter()
            .all(|s| s.tuning_evaluations > 0 && s.tuning_evaluations <= 120)
    );
}

#[test]
fn bad_search_settings_name_the_setting() {
    let cases: Vec<(GpParams, &str)> = vec![
        (
            GpParams {
                elites: 120,
                ..base()
            },
            "gp.elites must be below 120",
        ),
        (
            GpParams {
                islands: 0,
                ..base()
            },
            "gp.islands must be at least 1",
        ),
        (
            GpParams {
                islands: 61,
                ..base()
            },
            "gp.islands must be below 61",
        ),
        (
            GpParams {
                islands: 4,
                migrants: 30,
                ..base()
            },
            "gp.migrants must be below 30",
        ),
        (
            GpParams {
                nursery_every: 5,
                ..base()
            },
            "gp.nursery_every needs gp.islands of at least 2",
        ),
        (
            GpParams {
                islands: 2,
                nursery_every: 15,
                ..base()
            },
            "gp.nursery_every must be a multiple of gp.migration_interval (10), got 15",
        ),
        (
            GpParams {
                islands: 4,
                migration_interval: 0,
                ..base()
            },
            "gp.migration_interval must be at least 1",
        ),
        (
            GpParams {
                constant_mutation_prob: -1.0,
                ..base()
            },
            "gp.constant_mutation_prob must be finite and non-negative",
        ),
        (
            GpParams {
                tune_share: 1.5,
                ..base()
            },
            "gp.tune_share must lie in [0, 1], got 1.5",
        ),
        (
            GpParams {
                tune_every: 2,
                tune_evaluations: 1,
                ..base()
            },
            "gp.tune_evaluations must be at least 2",
        ),
        (
            GpParams {
                seeds: vec!["(+ R".into()],
                ..base()
            },
            "gp.seeds[0]:",
        ),
        (
            GpParams {
                islands: 10,
                tournament_size: 13,
                ..base()
            },
            "gp.tournament_size must not exceed gp.population (12)",
        ),
    ];
    for (params, want) in cases {
        let err = params.validate().unwrap_err().to_string();
        assert!(err.contains(want), "{err:?} lacks {want:?}");
    }
}
