//! Checkpoints: everything needed to continue an interrupted run exactly.
//!
//! A checkpoint is one file, `checkpoint.ckpt`, in the run directory, written
//! atomically. Its first line is a header naming the format version, the
//! payload length and an FNV-1a-64 checksum of the payload; the payload is
//! JSON holding the run configuration (as TOML text, whose float syntax
//! parses back to the same bits), the seed, the engine snapshot (population,
//! fitnesses as bit patterns, RNG state, statistics, counters) and the wall
//! time spent so far. A truncated, corrupted, foreign or mismatched file is
//! an error naming the file and the problem, never a panic or a silent
//! restart.

use std::path::{Path, PathBuf};

use codegen::hash::fnv1a64;
use serde::{Deserialize, Serialize};

use crate::engine::Engine;
use crate::runs::atomic_file::write_atomic;
use crate::runs::config::RunConfig;

/// The checkpoint file inside a run directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.ckpt";

/// The checkpoint format written by this version.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// The first word of every checkpoint file.
const MAGIC: &str = "servogp-checkpoint";

/// Why a checkpoint cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file could not be read or written.
    #[error("checkpoint {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The file does not start with a valid checkpoint header.
    #[error("checkpoint {}: not a servogp checkpoint (bad header: {reason})", path.display())]
    Header { path: PathBuf, reason: String },
    /// The file was written by another checkpoint format version.
    #[error(
        "checkpoint {}: format version {found} is not supported (this servogp writes version {CHECKPOINT_FORMAT})",
        path.display()
    )]
    Version { path: PathBuf, found: u32 },
    /// The payload is shorter or longer than the header says (a cut-off write).
    #[error(
        "checkpoint {}: truncated or extended: header announces {expected} payload bytes, found {found}",
        path.display()
    )]
    Length {
        path: PathBuf,
        expected: usize,
        found: usize,
    },
    /// The payload's checksum does not match the header (the file was damaged).
    #[error(
        "checkpoint {}: checksum mismatch (header {expected:016x}, payload {found:016x}); the file is corrupted",
        path.display()
    )]
    Checksum {
        path: PathBuf,
        expected: u64,
        found: u64,
    },
    /// The payload does not decode (or the engine snapshot is inconsistent).
    #[error("checkpoint {}: invalid contents: {message}", path.display())]
    Payload { path: PathBuf, message: String },
    /// The checkpoint belongs to another configuration or seed than expected.
    #[error("checkpoint {}: {message}", path.display())]
    Mismatch { path: PathBuf, message: String },
}

/// A decoded checkpoint.
#[derive(Debug)]
pub struct Checkpoint {
    /// The run's configuration.
    pub config: RunConfig,
    /// The run's seed.
    pub seed: u64,
    /// The engine after the last completed generation.
    pub engine: Engine,
    /// Wall time already spent on the run, in seconds (for the timing record only).
    pub elapsed_s: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Payload {
    tool: String,
    config_toml: String,
    seed: u64,
    elapsed_s: f64,
    engine: Engine,
}

/// The checkpoint path of a run directory.
pub fn checkpoint_path(dir: &Path) -> PathBuf {
    dir.join(CHECKPOINT_FILE)
}

/// Encodes a checkpoint as the bytes of a checkpoint file.
pub fn encode(
    config: &RunConfig,
    seed: u64,
    engine: &Engine,
    elapsed_s: f64,
) -> Result<Vec<u8>, serde_json::Error> {
    let payload = Payload {
        tool: crate::runs::tool_version(),
        config_toml: config.to_toml(),
        seed,
        elapsed_s,
        engine: engine.clone(),
    };
    let body = serde_json::to_vec(&payload)?;
    let mut out = format!(
        "{MAGIC} {CHECKPOINT_FORMAT} {} {:016x}\n",
        body.len(),
        fnv1a64(&body)
    )
    .into_bytes();
    out.extend_from_slice(&body);
    Ok(out)
}

/// Writes the checkpoint of `engine` to `path` (a run's [`checkpoint_path`],
/// or its final state), atomically.
pub fn write(
    path: &Path,
    config: &RunConfig,
    seed: u64,
    engine: &Engine,
    elapsed_s: f64,
) -> Result<(), CheckpointError> {
    let path = path.to_path_buf();
    let bytes = encode(config, seed, engine, elapsed_s).map_err(|e| CheckpointError::Payload {
        path: path.clone(),
        message: e.to_string(),
    })?;
    write_atomic(&path, &bytes).map_err(|source| CheckpointError::Io { path, source })
}

/// Reads and checks the checkpoint file at `path`.
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&bytes, path)
}

/// Decodes checkpoint file bytes; `path` only names the file in errors.
pub fn decode(bytes: &[u8], path: &Path) -> Result<Checkpoint, CheckpointError> {
    let header_err = |reason: &str| CheckpointError::Header {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    let newline = bytes
        .iter()
        .take(200)
        .position(|&b| b == b'\n')
        .ok_or_else(|| header_err("no header line"))?;
    let header = std::str::from_utf8(&bytes[..newline]).map_err(|_| header_err("not text"))?;
    let fields: Vec<&str> = header.split(' ').collect();
    if fields.len() != 4 || fields[0] != MAGIC {
        return Err(header_err(&format!(
            "expected `{MAGIC} VERSION LENGTH CHECKSUM`, got {header:?}"
        )));
    }
    let version: u32 = fields[1]
        .parse()
        .map_err(|_| header_err("version is not a number"))?;
    if version != CHECKPOINT_FORMAT {
        return Err(CheckpointError::Version {
            path: path.to_path_buf(),
            found: version,
        });
    }
    let expected_len: usize = fields[2]
        .parse()
        .map_err(|_| header_err("length is not a number"))?;
    let expected_sum = u64::from_str_radix(fields[3], 16)
        .map_err(|_| header_err("checksum is not 16 hex digits"))?;
    let body = &bytes[newline + 1..];
    if body.len() != expected_len {
        return Err(CheckpointError::Length {
            path: path.to_path_buf(),
            expected: expected_len,
            found: body.len(),
        });
    }
    let found_sum = fnv1a64(body);
    if found_sum != expected_sum {
        return Err(CheckpointError::Checksum {
            path: path.to_path_buf(),
            expected: expected_sum,
            found: found_sum,
        });
    }
    let payload_err = |message: String| CheckpointError::Payload {
        path: path.to_path_buf(),
        message,
    };
    let payload: Payload = serde_json::from_slice(body).map_err(|e| payload_err(e.to_string()))?;
    let config: RunConfig = toml::from_str(&payload.config_toml)
        .map_err(|e| payload_err(format!("configuration: {}", e.message())))?;
    config
        .validate()
        .map_err(|e| payload_err(format!("configuration: {e}")))?;
    if *payload.engine.params() != config.gp {
        return Err(CheckpointError::Mismatch {
            path: path.to_path_buf(),
            message: format!(
                "the engine's GP parameters differ from the stored configuration {}",
                config.name
            ),
        });
    }
    Ok(Checkpoint {
        config,
        seed: payload.seed,
        engine: payload.engine,
        elapsed_s: payload.elapsed_s,
    })
}

/// Checks that `checkpoint` belongs to `config` and `seed` (for callers that
/// know which run they expect, such as an experiment).
pub fn check_matches(
    checkpoint: &Checkpoint,
    config: &RunConfig,
    seed: u64,
    path: &Path,
) -> Result<(), CheckpointError> {
    if checkpoint.seed != seed {
        return Err(CheckpointError::Mismatch {
            path: path.to_path_buf(),
            message: format!("written for seed {}, expected seed {seed}", checkpoint.seed),
        });
    }
    if checkpoint.config != *config {
        return Err(CheckpointError::Mismatch {
            path: path.to_path_buf(),
            message: format!(
                "written for another configuration ({}) than the one expected ({})",
                checkpoint.config.name, config.name
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{Evaluator, NoObserver};
    use codegen::Tree;

    /// A cheap pure fitness: the tree size, so no simulation is needed.
    struct SizeFitness;
    impl Evaluator for SizeFitness {
        fn evaluate(&self, trees: &[&Tree]) -> Vec<f64> {
            trees.iter().map(|t| t.len() as f64).collect()
        }
    }

    fn small_config() -> RunConfig {
        let mut c = crate::runs::config::preset("NA02").unwrap();
        c.gp.population = 20;
        c.gp.generations = 6;
        c
    }

    #[test]
    fn round_trip_continues_identically() {
        let config = small_config();
        let mut engine = Engine::new(config.gp.clone(), 9).unwrap();
        engine.step(&SizeFitness, &mut NoObserver);
        engine.step(&SizeFitness, &mut NoObserver);
        let bytes = encode(&config, 9, &engine, 1.5).unwrap();
        let mut restored = decode(&bytes, Path::new("x")).unwrap();
        assert_eq!(restored.seed, 9);
        assert_eq!(restored.config, config);
        let a = engine.run(&SizeFitness, &mut NoObserver);
        let b = restored.engine.run(&SizeFitness, &mut NoObserver);
        assert_eq!(a, b);
    }

    #[test]
    fn round_trip_keeps_the_oscillation_options() {
        let mut config = small_config();
        let default_bytes =
            encode(&config, 9, &Engine::new(config.gp.clone(), 9).unwrap(), 0.0).unwrap();
        // A configuration without the options writes neither key.
        assert!(!String::from_utf8_lossy(&default_bytes).contains("oscillation"));
        config.servo.fitness.oscillation = crate::sim::params::Oscillation::DirectionChanges;
        config.servo.fitness.direction_change_limit = 123;
        let engine = Engine::new(config.gp.clone(), 9).unwrap();
        let bytes = encode(&config, 9, &engine, 0.0).unwrap();
        let restored = decode(&bytes, Path::new("x")).unwrap();
        assert_eq!(restored.config, config);
        let mut other = config.clone();
        other.servo.fitness.oscillation = crate::sim::params::Oscillation::ZeroCrossings;
        assert!(check_matches(&restored, &other, 9, Path::new("x")).is_err());
    }

    #[test]
    fn damage_is_detected() {
        let config = small_config();
        let mut engine = Engine::new(config.gp.clone(), 3).unwrap();
        engine.step(&SizeFitness, &mut NoObserver);
        let bytes = encode(&config, 3, &engine, 0.0).unwrap();
        let p = Path::new("c.ckpt");
        let cut = &bytes[..bytes.len() - 10];
        assert!(matches!(
            decode(cut, p),
            Err(CheckpointError::Length { .. })
        ));
        let mut flipped = bytes.clone();
        let last = flipped.len() - 3;
        flipped[last] ^= 0x01;
        assert!(matches!(
            decode(&flipped, p),
            Err(CheckpointError::Checksum { .. })
        ));
        let other = String::from_utf8(bytes.clone()).unwrap().replacen(
            "servogp-checkpoint 1 ",
            "servogp-checkpoint 7 ",
            1,
        );
        assert!(matches!(
            decode(other.as_bytes(), p),
            Err(CheckpointError::Version { found: 7, .. })
        ));
        assert!(matches!(
            decode(b"", p),
            Err(CheckpointError::Header { .. })
        ));
        let restored = decode(&bytes, p).unwrap();
        let mut other_config = config.clone();
        other_config.gp.tournament_size = 3;
        assert!(check_matches(&restored, &config, 3, p).is_ok());
        assert!(check_matches(&restored, &config, 4, p).is_err());
        assert!(check_matches(&restored, &other_config, 3, p).is_err());
    }
}
