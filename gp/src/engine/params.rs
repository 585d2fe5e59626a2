//! The GP run parameters (docs/model.md §9) in one struct, with their defaults and
//! their validation.
//!
//! Every number of the GP process is a field here, so that a config file
//! (`[gp]` table in TOML) can set it. The defaults are ECJ's Koza defaults as
//! the paper used them, with the NA terminal family and mutation 0.2.
//! [`GpParams::validate`] turns every inconsistent setting into an error that
//! names the field, before the engine draws a single random number.

use codegen::{Signal, Symmetry};
use serde::{Deserialize, Serialize};

/// Integers beyond ±2^53 are not all representable as `f64`, so constant
/// bounds are kept inside this range.
const MAX_EXACT_INTEGER: i64 = 1 << 53;

/// The parameters of one GP run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GpParams {
    /// Individuals per generation. Default 1000.
    pub population: usize,
    /// Generations evaluated at most, counting generation 0. Default 500
    /// (generations 0 … 499).
    pub generations: usize,
    /// Smallest depth drawn for an initial tree, in levels (a lone terminal
    /// has depth 1). Default 2.
    pub init_min_depth: usize,
    /// Largest depth drawn for an initial tree. Default 6.
    pub init_max_depth: usize,
    /// How many times a duplicate tree of generation 0 is redrawn before it
    /// is accepted. Default 100.
    pub duplicate_retries: usize,
    /// Deepest tree crossover and mutation may produce. Default 17.
    pub max_depth: usize,
    /// Depth limit of the GROW tree that subtree mutation inserts. Default 5.
    pub mutation_max_depth: usize,
    /// Tournament size (contenders drawn with replacement). Default 7.
    pub tournament_size: usize,
    /// Weight of reproduction among the breeding operators. Default 0.1.
    pub reproduction_prob: f64,
    /// Weight of crossover. Default 0.9.
    pub crossover_prob: f64,
    /// Weight of subtree mutation: 0.1, 0.2 or 0.3 in the paper's
    /// configurations. Default 0.2.
    pub mutation_prob: f64,
    /// Probability that node selection picks a function node rather than a
    /// leaf. Default 0.9.
    pub function_node_prob: f64,
    /// The input signals available as terminals (Table 3), besides the
    /// ephemeral random constant. Default `["R", "C", "P", "V"]` (NA family).
    pub terminals: Vec<Signal>,
    /// Smallest ephemeral random constant (an integer). Default 1.
    pub const_min: i64,
    /// Largest ephemeral random constant. Default 100.
    pub const_max: i64,
    /// Stop after a generation in which some individual reaches J = 0.
    /// Default true.
    pub stop_on_ideal: bool,
    /// Bloat control in parent selection (docs/model.md §12.1). Default
    /// `"none"`, the paper's plain tournament.
    #[serde(skip_serializing_if = "is_default")]
    pub parsimony: Parsimony,
    /// Contenders of the size tournament of `"double-tournament"`: an
    /// integer of at least 1, or a real D between 1 and 2, which means two
    /// contenders of which the smaller wins with probability D/2 (ECJ's
    /// `size`, or `size2` when the fitness tournament comes first). Default
    /// 1.4. The fitness tournament has `tournament_size` contenders.
    #[serde(skip_serializing_if = "is_default_size_tournament")]
    pub parsimony_size_tournament: f64,
    /// Whether the qualifying tournaments of `"double-tournament"` are by
    /// size and the final one by fitness (true, ECJ's `do-length-first`) or
    /// the reverse. Default true.
    #[serde(skip_serializing_if = "is_true")]
    pub parsimony_length_first: bool,
    /// The symmetry the applied control is given by construction
    /// (docs/model.md §12.2): `"none"` (the default, the paper's GP) or
    /// `"odd"`, where the control applied is the odd part of the evolved tree.
    /// Written only when not the default, so that earlier records stay as
    /// they were.
    #[serde(skip_serializing_if = "Symmetry::is_none")]
    pub symmetry: Symmetry,
    /// Weight of ECJ's `MutateERCPipeline` among the breeding operators
    /// (docs/model.md §13.3): a parent from the tournament, a node picked by
    /// node selection, every constant in its subtree redrawn uniformly from
    /// `const_min..=const_max`. Default 0, the paper's Koza pipeline.
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub constant_mutation_prob: f64,
    /// The N best individuals of each generation (of each island) pass
    /// unchanged into the next (docs/model.md §13.5). Default 0, the paper's
    /// generational GP without elitism.
    #[serde(skip_serializing_if = "is_default")]
    pub elites: usize,
    /// Trees placed into the initial population, in order, replacing the
    /// first random ones (docs/model.md §13.4): s-expressions (a file or a
    /// run directory given in a config file is read into its expression when
    /// the configuration is loaded). Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub seeds: Vec<String>,
    /// Keep the Pareto front of (J, simplified nodes) over the whole run and
    /// write it to the run directory (docs/model.md §13.6). Default false.
    #[serde(skip_serializing_if = "is_default")]
    pub hall_of_fame: bool,
    /// Subpopulations of equal size (`population / islands`, the first ones
    /// one larger when it does not divide), each bred on its own, with
    /// migration around a ring (docs/model.md §13.7). Default 1: one
    /// population, the paper's.
    #[serde(skip_serializing_if = "is_one")]
    pub islands: usize,
    /// With islands: generations between migrations. Default 10.
    #[serde(skip_serializing_if = "is_default_migration_interval")]
    pub migration_interval: usize,
    /// With islands: how many of each island's best emigrate to the next
    /// island at each migration. Default 2.
    #[serde(skip_serializing_if = "is_default_migrants")]
    pub migrants: usize,
    /// With islands: an island whose best J has not improved for this many
    /// generations is restarted from fresh random trees. Default 0: never.
    #[serde(skip_serializing_if = "is_default")]
    pub island_restart: usize,
    /// With islands: island 0 is a nursery, rebuilt from fresh random trees
    /// every this many generations and sent no migrants, so that migration
    /// runs up a chain from it (docs/model.md §13.8). Default 0: no nursery.
    #[serde(skip_serializing_if = "is_default")]
    pub nursery_every: usize,
    /// Tune the numeric constants after every this many generations, the
    /// initial one included (docs/model.md §13.1). Default 0: never.
    #[serde(skip_serializing_if = "is_default")]
    pub tune_every: usize,
    /// How many of the generation's best (distinct trees) are tuned. Default 4.
    #[serde(skip_serializing_if = "is_default_tune_best")]
    pub tune_best: usize,
    /// The share of the other newly evaluated individuals tuned, each drawn
    /// with this probability. Default 0.
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub tune_share: f64,
    /// Closed-loop evaluations one tuning may spend. Default 100.
    #[serde(skip_serializing_if = "is_default_tune_evaluations")]
    pub tune_evaluations: usize,
    /// Constants tuned at most per tree (the first ones in prefix order of
    /// its simplified form). Default 8.
    #[serde(skip_serializing_if = "is_default_tune_max_constants")]
    pub tune_max_constants: usize,
    /// Damping completion: each tuned tree whose linear part has no
    /// damping (velocity) term is also tuned from the tree with a velocity term
    /// `c·V` added, `c` the best of a scan, and the better result is kept
    /// (docs/model.md §13.1). Default false.
    #[serde(skip_serializing_if = "is_default")]
    pub tune_damping: bool,
}

/// How parent selection weighs tree size against fitness, after ECJ's
/// `ec.parsimony` package (Luke & Panait 2002).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Parsimony {
    /// The plain fitness tournament.
    #[default]
    None,
    /// The fitness tournament, a tie in J broken by the smaller tree
    /// (ECJ's `LexicographicTournamentSelection`).
    Lexicographic,
    /// A tournament among winners of tournaments, one level by size, the
    /// other by fitness (ECJ's `DoubleTournamentSelection`).
    DoubleTournament,
}

impl std::fmt::Display for Parsimony {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Parsimony::None => "none",
            Parsimony::Lexicographic => "lexicographic",
            Parsimony::DoubleTournament => "double-tournament",
        })
    }
}

/// The default size tournament, Luke & Panait's recommended D = 1.4.
const DEFAULT_SIZE_TOURNAMENT: f64 = 1.4;

// The settings beyond the paper are written only when they differ from their
// default, so the record of a run without them is what it always was.
fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

fn is_zero_f64(value: &f64) -> bool {
    value.to_bits() == 0
}

fn is_one(value: &usize) -> bool {
    *value == 1
}

/// The defaults of the search options beyond the paper (docs/model.md §13).
pub const DEFAULT_MIGRATION_INTERVAL: usize = 10;
pub const DEFAULT_MIGRANTS: usize = 2;
pub const DEFAULT_TUNE_BEST: usize = 4;
pub const DEFAULT_TUNE_EVALUATIONS: usize = 100;
pub const DEFAULT_TUNE_MAX_CONSTANTS: usize = 8;

fn is_default_migration_interval(value: &usize) -> bool {
    *value == DEFAULT_MIGRATION_INTERVAL
}

fn is_default_migrants(value: &usize) -> bool {
    *value == DEFAULT_MIGRANTS
}

fn is_default_tune_best(value: &usize) -> bool {
    *value == DEFAULT_TUNE_BEST
}

fn is_default_tune_evaluations(value: &usize) -> bool {
    *value == DEFAULT_TUNE_EVALUATIONS
}

fn is_default_tune_max_constants(value: &usize) -> bool {
    *value == DEFAULT_TUNE_MAX_CONSTANTS
}

fn is_default_size_tournament(value: &f64) -> bool {
    value.to_bits() == DEFAULT_SIZE_TOURNAMENT.to_bits()
}

fn is_true(value: &bool) -> bool {
    *value
}

impl Default for GpParams {
    fn default() -> Self {
        GpParams {
            population: 1000,
            generations: 500,
            init_min_depth: 2,
            init_max_depth: 6,
            duplicate_retries: 100,
            max_depth: 17,
            mutation_max_depth: 5,
            tournament_size: 7,
            reproduction_prob: 0.1,
            crossover_prob: 0.9,
            mutation_prob: 0.2,
            function_node_prob: 0.9,
            terminals: vec![Signal::R, Signal::C, Signal::P, Signal::V],
            const_min: 1,
            const_max: 100,
            stop_on_ideal: true,
            parsimony: Parsimony::None,
            parsimony_size_tournament: DEFAULT_SIZE_TOURNAMENT,
            parsimony_length_first: true,
            symmetry: Symmetry::None,
            constant_mutation_prob: 0.0,
            elites: 0,
            seeds: Vec::new(),
            hall_of_fame: false,
            islands: 1,
            migration_interval: DEFAULT_MIGRATION_INTERVAL,
            migrants: DEFAULT_MIGRANTS,
            island_restart: 0,
            nursery_every: 0,
            tune_every: 0,
            tune_best: DEFAULT_TUNE_BEST,
            tune_share: 0.0,
            tune_evaluations: DEFAULT_TUNE_EVALUATIONS,
            tune_max_constants: DEFAULT_TUNE_MAX_CONSTANTS,
            tune_damping: false,
        }
    }
}

/// An inconsistent GP parameter; the message names the field as it appears
/// in the `[gp]` table of a config file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GpParamError {
    /// A count or depth is below its smallest meaningful value (population
    /// below 2, no generation, a zero depth or tournament size).
    #[error("gp.{field} must be at least {min}, got {got}")]
    TooSmall {
        field: &'static str,
        min: usize,
        got: usize,
    },
    /// A tournament draws more contenders than the population holds.
    #[error("gp.{field} must not exceed gp.population ({population}), got {got}")]
    TournamentTooLarge {
        field: &'static str,
        got: usize,
        population: usize,
    },
    /// The size tournament is below 1, not finite, or a fraction above 2.
    #[error(
        "gp.parsimony_size_tournament must be an integer of at least 1 or lie between 1 and 2, \
         got {got}"
    )]
    BadSizeTournament { got: f64 },
    /// An operator probability is negative, NaN or infinite.
    #[error("gp.{field} must be finite and non-negative, got {got}")]
    BadProbability { field: &'static str, got: f64 },
    /// Reproduction, crossover and mutation all have probability 0, so no
    /// individual could ever be bred.
    #[error(
        "gp.reproduction_prob, gp.crossover_prob, gp.mutation_prob and gp.constant_mutation_prob \
         are all zero: at least one breeding operator must have a positive probability"
    )]
    NoBreedingOperator,
    /// The node-selection probability is not a probability.
    #[error("gp.function_node_prob must lie in [0, 1], got {got}")]
    FunctionNodeProbOutOfRange { got: f64 },
    /// Two depth limits are in the wrong order (the chain is
    /// `init_min_depth ≤ init_max_depth ≤ max_depth`).
    #[error("gp.{lower} ({lower_value}) must not exceed gp.{upper} ({upper_value})")]
    DepthOrder {
        lower: &'static str,
        lower_value: usize,
        upper: &'static str,
        upper_value: usize,
    },
    /// The constant range is empty.
    #[error("gp.const_min ({min}) must not exceed gp.const_max ({max})")]
    ConstRange { min: i64, max: i64 },
    /// A constant bound is so large that integers near it are not exact as
    /// `f64`.
    #[error("gp.{field} must lie within ±2^53 so that constants are exact integers, got {got}")]
    ConstTooLarge { field: &'static str, got: i64 },
    /// A signal appears twice in the terminal set, which would double its
    /// weight in tree building.
    #[error("gp.terminals lists {signal} more than once")]
    DuplicateTerminal { signal: Signal },
    /// A count of the search options is larger than what it applies to
    /// (more elites or migrants than an island holds, more islands than
    /// individuals, more seeds than the first island holds).
    #[error("gp.{field} must be below {limit} ({why}), got {got}")]
    TooLarge {
        field: &'static str,
        got: usize,
        limit: usize,
        why: &'static str,
    },
    /// A share is not a probability.
    #[error("gp.{field} must lie in [0, 1], got {got}")]
    ShareOutOfRange { field: &'static str, got: f64 },
    /// A seed is not a controller expression.
    #[error("gp.seeds[{index}]: {message}")]
    BadSeed { index: usize, message: String },
    /// An island option set for a single population.
    #[error("gp.{field} needs gp.islands of at least 2")]
    NeedsIslands { field: &'static str },
    /// An interval that must be a multiple of another.
    #[error("gp.{field} must be a multiple of gp.{of} ({base}), got {got}")]
    NotMultiple {
        field: &'static str,
        got: usize,
        of: &'static str,
        base: usize,
    },
}

impl GpParams {
    /// The settings beyond the paper that are at their default, which the
    /// serialization leaves out (so that records of runs without them stay
    /// as they were), as TOML lines with a comment each: what `servogp
    /// config --show` adds so that it shows every setting.
    pub fn unwritten_defaults_toml(&self) -> String {
        [
            (
                self.parsimony == Parsimony::None,
                "parsimony = \"none\"  # bloat control: \"none\" (the paper's), \"lexicographic\" or \"double-tournament\"",
            ),
            (
                is_default_size_tournament(&self.parsimony_size_tournament),
                "parsimony_size_tournament = 1.4  # double tournament: size-contest contenders; 1 < D < 2: two, the smaller wins with probability D/2",
            ),
            (
                self.parsimony_length_first,
                "parsimony_length_first = true  # double tournament: qualify by size, then pick by fitness (false: the reverse)",
            ),
            (
                self.symmetry.is_none(),
                "symmetry = \"none\"  # \"odd\": the applied control is the odd part of the evolved tree (docs/model.md §12.2)",
            ),
            (
                is_zero_f64(&self.constant_mutation_prob),
                "constant_mutation_prob = 0.0  # weight of ECJ's MutateERC among the operators: redraw every constant below a selected node (docs/model.md §13.3)",
            ),
            (
                self.elites == 0,
                "elites = 0  # the N best of each generation (of each island) pass unchanged into the next (§13.5)",
            ),
            (
                self.seeds.is_empty(),
                "seeds = []  # expressions, files (.sexp, .expr, .rs) or run directories placed into the initial population (§13.4)",
            ),
            (
                !self.hall_of_fame,
                "hall_of_fame = false  # keep the Pareto front of (J, simplified nodes) and write pareto.json/.csv/.svg (§13.6)",
            ),
            (
                self.islands == 1,
                "islands = 1  # subpopulations with migration around a ring (§13.7)",
            ),
            (
                is_default_migration_interval(&self.migration_interval),
                "migration_interval = 10  # islands: generations between migrations",
            ),
            (
                is_default_migrants(&self.migrants),
                "migrants = 2  # islands: each island's best sent to the next at a migration",
            ),
            (
                self.island_restart == 0,
                "island_restart = 0  # islands: restart an island from random trees after this many generations without improvement (0: never)",
            ),
            (
                self.nursery_every == 0,
                "nursery_every = 0  # islands: rebuild island 0 from random trees every G generations and send it no migrants (0: no nursery; §13.8)",
            ),
            (
                self.tune_every == 0,
                "tune_every = 0  # tune numeric constants by Nelder-Mead after every K generations, Lamarckian (0: never; §13.1)",
            ),
            (
                is_default_tune_best(&self.tune_best),
                "tune_best = 4  # tuning: the generation's best n distinct trees",
            ),
            (
                is_zero_f64(&self.tune_share),
                "tune_share = 0.0  # tuning: probability that another new individual is tuned",
            ),
            (
                is_default_tune_evaluations(&self.tune_evaluations),
                "tune_evaluations = 100  # tuning: closed-loop evaluations per tuned tree",
            ),
            (
                is_default_tune_max_constants(&self.tune_max_constants),
                "tune_max_constants = 8  # tuning: constants tuned at most per tree",
            ),
            (
                !self.tune_damping,
                "tune_damping = false  # tuning: also tune each tree lacking a damping term from the tree with the best of c*V added, c = -1 ... -1000 (§13.1)",
            ),
        ]
        .iter()
        .filter(|(unwritten, _)| *unwritten)
        .map(|(_, line)| format!("{line}\n"))
        .collect()
    }

    /// Checks every field and their consistency; the first problem found is
    /// returned.
    pub fn validate(&self) -> Result<(), GpParamError> {
        at_least("population", 2, self.population)?;
        at_least("generations", 1, self.generations)?;
        at_least("tournament_size", 1, self.tournament_size)?;
        let size_tournament = self.parsimony_size_tournament;
        // `contains` is false for NaN, so NaN is rejected too.
        let integer = size_tournament >= 2.0 && size_tournament.fract() == 0.0;
        if !((1.0..2.0).contains(&size_tournament) || integer) {
            return Err(GpParamError::BadSizeTournament {
                got: size_tournament,
            });
        }
        for (field, got) in [
            ("tournament_size", self.tournament_size),
            // The contenders a size tournament draws (two for 1 < D < 2); the
            // cast saturates, and a saturated count exceeds any population.
            ("parsimony_size_tournament", size_tournament.ceil() as usize),
        ] {
            if got > self.population {
                return Err(GpParamError::TournamentTooLarge {
                    field,
                    got,
                    population: self.population,
                });
            }
        }
        for (field, got) in [
            ("reproduction_prob", self.reproduction_prob),
            ("crossover_prob", self.crossover_prob),
            ("mutation_prob", self.mutation_prob),
        ] {
            if !got.is_finite() || got < 0.0 {
                return Err(GpParamError::BadProbability { field, got });
            }
        }
        let operators = self.reproduction_prob
            + self.crossover_prob
            + self.mutation_prob
            + self.constant_mutation_prob;
        // A NaN or negative constant_mutation_prob is refused below, by name.
        if operators <= 0.0 {
            return Err(GpParamError::NoBreedingOperator);
        }
        // `contains` is false for NaN, so NaN is rejected too.
        if !(0.0..=1.0).contains(&self.function_node_prob) {
            return Err(GpParamError::FunctionNodeProbOutOfRange {
                got: self.function_node_prob,
            });
        }
        at_least("init_min_depth", 1, self.init_min_depth)?;
        at_least("mutation_max_depth", 1, self.mutation_max_depth)?;
        depth_order(
            ("init_min_depth", self.init_min_depth),
            ("init_max_depth", self.init_max_depth),
        )?;
        depth_order(
            ("init_max_depth", self.init_max_depth),
            ("max_depth", self.max_depth),
        )?;
        for (field, got) in [("const_min", self.const_min), ("const_max", self.const_max)] {
            if !(-MAX_EXACT_INTEGER..=MAX_EXACT_INTEGER).contains(&got) {
                return Err(GpParamError::ConstTooLarge { field, got });
            }
        }
        if self.const_min > self.const_max {
            return Err(GpParamError::ConstRange {
                min: self.const_min,
                max: self.const_max,
            });
        }
        for (i, signal) in self.terminals.iter().enumerate() {
            if self.terminals[..i].contains(signal) {
                return Err(GpParamError::DuplicateTerminal { signal: *signal });
            }
        }
        self.validate_search()
    }

    /// The search options beyond the paper (docs/model.md §13).
    fn validate_search(&self) -> Result<(), GpParamError> {
        if !self.constant_mutation_prob.is_finite() || self.constant_mutation_prob < 0.0 {
            return Err(GpParamError::BadProbability {
                field: "constant_mutation_prob",
                got: self.constant_mutation_prob,
            });
        }
        at_least("islands", 1, self.islands)?;
        let too_large = |field, got, limit, why| {
            if got >= limit {
                Err(GpParamError::TooLarge {
                    field,
                    got,
                    limit,
                    why,
                })
            } else {
                Ok(())
            }
        };
        // Each island must hold at least two individuals, the smallest population.
        too_large(
            "islands",
            self.islands,
            self.population / 2 + 1,
            "each island needs two individuals of gp.population",
        )?;
        let smallest_island = self.population / self.islands;
        too_large(
            "elites",
            self.elites,
            smallest_island,
            "an island must breed at least one individual",
        )?;
        if self.nursery_every > 0 && self.islands < 2 {
            return Err(GpParamError::NeedsIslands {
                field: "nursery_every",
            });
        }
        if self.nursery_every > 0
            && self.migration_interval > 0
            && !self.nursery_every.is_multiple_of(self.migration_interval)
        {
            // Otherwise what the nursery found since its last emigration
            // would be lost when it is rebuilt.
            return Err(GpParamError::NotMultiple {
                field: "nursery_every",
                got: self.nursery_every,
                of: "migration_interval",
                base: self.migration_interval,
            });
        }
        if self.tournament_size > smallest_island {
            return Err(GpParamError::TournamentTooLarge {
                field: "tournament_size",
                got: self.tournament_size,
                population: smallest_island,
            });
        }
        if self.islands > 1 {
            at_least("migration_interval", 1, self.migration_interval)?;
            too_large(
                "migrants",
                self.migrants,
                smallest_island - self.elites,
                "migrants replace bred individuals, not elites",
            )?;
        }
        let first_island = self.population.div_ceil(self.islands);
        too_large(
            "seeds",
            self.seeds.len(),
            first_island + 1,
            "the seeds go into the first island",
        )?;
        for (index, seed) in self.seeds.iter().enumerate() {
            codegen::parse(seed).map_err(|e| GpParamError::BadSeed {
                index,
                message: e.to_string(),
            })?;
        }
        if !(0.0..=1.0).contains(&self.tune_share) {
            return Err(GpParamError::ShareOutOfRange {
                field: "tune_share",
                got: self.tune_share,
            });
        }
        if self.tune_every > 0 {
            at_least("tune_evaluations", 2, self.tune_evaluations)?;
            at_least("tune_max_constants", 1, self.tune_max_constants)?;
        }
        Ok(())
    }

    /// The seeds as trees (validated params parse).
    pub fn seed_trees(&self) -> Vec<codegen::Tree> {
        self.seeds
            .iter()
            .map(|s| codegen::parse(s).expect("validated: every seed parses"))
            .collect()
    }

    /// The index ranges of the islands in the population, in order: equal
    /// sizes, the first `population % islands` one larger.
    pub fn island_ranges(&self) -> Vec<std::ops::Range<usize>> {
        let base = self.population / self.islands;
        let extra = self.population % self.islands;
        let mut start = 0;
        (0..self.islands)
            .map(|i| {
                let len = base + usize::from(i < extra);
                let range = start..start + len;
                start += len;
                range
            })
            .collect()
    }

    /// Whether the constants are tuned after `generation` is evaluated.
    pub fn tunes_after(&self, generation: usize) -> bool {
        self.tune_every > 0 && generation.is_multiple_of(self.tune_every)
    }
}

fn at_least(field: &'static str, min: usize, got: usize) -> Result<(), GpParamError> {
    if got < min {
        Err(GpParamError::TooSmall { field, min, got })
    } else {
        Ok(())
    }
}

fn depth_order(
    (lower, lower_value): (&'static str, usize),
    (upper, upper_value): (&'static str, usize),
) -> Result<(), GpParamError> {
    if lower_value > upper_value {
        Err(GpParamError::DepthOrder {
            lower,
            lower_value,
            upper,
            upper_value,
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(change: impl FnOnce(&mut GpParams)) -> String {
        let mut params = GpParams::default();
        change(&mut params);
        match params.validate() {
            Err(e) => e.to_string(),
            Ok(()) => panic!("expected a validation error for {params:?}"),
        }
    }

    #[test]
    fn defaults_are_valid_and_koza() {
        let p = GpParams::default();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(
            (p.population, p.generations, p.tournament_size),
            (1000, 500, 7)
        );
        assert_eq!(
            (p.init_min_depth, p.init_max_depth, p.max_depth),
            (2, 6, 17)
        );
    }

    #[test]
    fn parsimony_settings_are_written_only_when_set() {
        let plain = toml::to_string(&GpParams::default()).unwrap();
        assert!(!plain.contains("parsimony"), "{plain}");
        let p: GpParams = toml::from_str(
            "parsimony = \"double-tournament\"\nparsimony_size_tournament = 1.2\n\
             parsimony_length_first = false",
        )
        .unwrap();
        assert_eq!(p.parsimony, Parsimony::DoubleTournament);
        assert_eq!(p.parsimony_size_tournament, 1.2);
        assert!(!p.parsimony_length_first);
        let text = toml::to_string(&p).unwrap();
        assert_eq!(toml::from_str::<GpParams>(&text).unwrap(), p);
        let e = toml::from_str::<GpParams>("parsimony = \"tarpeian\"").unwrap_err();
        assert!(e.to_string().contains("lexicographic"), "{e}");
    }

    #[test]
    fn each_bad_field_is_named() {
        let cases: Vec<(String, &str)> = vec![
            (
                error_of(|p| p.population = 1),
                "gp.population must be at least 2, got 1",
            ),
            (
                error_of(|p| p.generations = 0),
                "gp.generations must be at least 1, got 0",
            ),
            (
                error_of(|p| p.tournament_size = 0),
                "gp.tournament_size must be at least 1, got 0",
            ),
            (
                error_of(|p| {
                    p.population = 5;
                    p.tournament_size = 6
                }),
                "gp.tournament_size must not exceed gp.population (5), got 6",
            ),
            (
                error_of(|p| p.mutation_prob = -0.1),
                "gp.mutation_prob must be finite and non-negative, got -0.1",
            ),
            (
                error_of(|p| p.crossover_prob = f64::NAN),
                "gp.crossover_prob must be finite and non-negative, got NaN",
            ),
            (
                error_of(|p| p.reproduction_prob = f64::INFINITY),
                "gp.reproduction_prob must be finite and non-negative, got inf",
            ),
            (
                error_of(|p| {
                    p.reproduction_prob = 0.0;
                    p.crossover_prob = 0.0;
                    p.mutation_prob = 0.0
                }),
                "all zero",
            ),
            (
                error_of(|p| p.function_node_prob = 1.5),
                "gp.function_node_prob must lie in [0, 1], got 1.5",
            ),
            (
                error_of(|p| p.function_node_prob = f64::NAN),
                "gp.function_node_prob",
            ),
            (
                error_of(|p| p.init_min_depth = 0),
                "gp.init_min_depth must be at least 1, got 0",
            ),
            (
                error_of(|p| p.mutation_max_depth = 0),
                "gp.mutation_max_depth must be at least 1, got 0",
            ),
            (
                error_of(|p| p.init_min_depth = 7),
                "gp.init_min_depth (7) must not exceed gp.init_max_depth (6)",
            ),
            (
                error_of(|p| p.max_depth = 5),
                "gp.init_max_depth (6) must not exceed gp.max_depth (5)",
            ),
            (
                error_of(|p| p.const_min = 101),
                "gp.const_min (101) must not exceed gp.const_max (100)",
            ),
            (
                error_of(|p| p.const_max = i64::MAX),
                "gp.const_max must lie within",
            ),
            (
                error_of(|p| p.terminals = vec![Signal::R, Signal::P, Signal::R]),
                "gp.terminals lists R more than once",
            ),
            (
                error_of(|p| p.parsimony_size_tournament = 0.5),
                "gp.parsimony_size_tournament must be an integer of at least 1 or lie between 1 and 2, got 0.5",
            ),
            (error_of(|p| p.parsimony_size_tournament = 2.5), "got 2.5"),
            (
                error_of(|p| p.parsimony_size_tournament = f64::NAN),
                "gp.parsimony_size_tournament",
            ),
            (
                error_of(|p| {
                    p.population = 5;
                    p.tournament_size = 2;
                    p.parsimony_size_tournament = 6.0
                }),
                "gp.parsimony_size_tournament must not exceed gp.population (5), got 6",
            ),
        ];
        for (got, want) in cases {
            assert!(got.contains(want), "message {got:?} lacks {want:?}");
        }
    }

    #[test]
    fn toml_sets_fields_and_rejects_unknown_ones() {
        let p: GpParams =
            toml::from_str("population = 50\nmutation_prob = 0.3\nterminals = [\"R\", \"P\"]")
                .unwrap();
        assert_eq!(p.population, 50);
        assert_eq!(p.mutation_prob, 0.3);
        assert_eq!(p.terminals, vec![Signal::R, Signal::P]);
        assert_eq!(p.generations, 500, "unset fields keep their defaults");
        let err = toml::from_str::<GpParams>("populaton = 50").unwrap_err();
        assert!(err.to_string().contains("populaton"), "{err}");
        let round: GpParams =
            toml::from_str(&toml::to_string(&GpParams::default()).unwrap()).unwrap();
        assert_eq!(round, GpParams::default());
    }

    #[test]
    fn symmetry_is_written_only_when_set() {
        let default = toml::to_string(&GpParams::default()).unwrap();
        assert!(!default.contains("symmetry"), "{default}");
        let odd: GpParams = toml::from_str("symmetry = \"odd\"").unwrap();
        assert_eq!(odd.symmetry, Symmetry::Odd);
        let text = toml::to_string(&odd).unwrap();
        assert!(text.contains("symmetry = \"odd\""), "{text}");
        assert_eq!(toml::from_str::<GpParams>(&text).unwrap(), odd);
        let err = toml::from_str::<GpParams>("symmetry = \"even\"").unwrap_err();
        assert!(err.to_string().contains("`none` or `odd`"), "{err}");
    }
}
