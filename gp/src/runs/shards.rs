//! Dividing an experiment's runs among N processes, and what a Slurm job
//! array tells one of its tasks.
//!
//! A shard is the set of runs one process (a job-array task) carries out.
//! [`plan`] balances the shards by expected cost with the greedy
//! longest-first rule: runs in order of falling cost (index order among equal
//! costs) each go to the shard with the least cost so far (the lowest-numbered
//! among equals). Runs of equal cost therefore go round-robin, run `i` to
//! shard `i mod N`, so the repetitions of one configuration are spread across
//! the tasks rather than lumped into a few. A run's seed and directory do not
//! depend on its shard, so the merged results of any division equal those of
//! one process that carries out every run.
//!
//! [`slurm_array`] reads `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT`
//! (and the array's bounds and step, to refuse an array whose task IDs are not
//! 0-based shard numbers of one division, such as a resubmission of a few
//! tasks, where `--shard K/N` must be given instead).

use crate::runs::config::RunConfig;
use crate::sim::Scenario;

/// The expected cost of one run of `config`, in plant sub-steps simulated
/// if every individual were simulated: population × generations × control
/// cycles (over every training trajectory) × sub-steps per cycle. Only
/// ratios matter; a servo whose scenarios cannot be built (the run will fail
/// at once) costs as if it had one cycle.
pub fn expected_cost(config: &RunConfig) -> u64 {
    let cycles = Scenario::training(&config.servo)
        .map_or(1, |t| t.iter().map(Scenario::cycles).sum::<usize>()) as u64;
    let substeps = u64::from(config.servo.clock.substeps.max(1));
    (config.gp.population as u64)
        .saturating_mul(config.gp.generations as u64)
        .saturating_mul(cycles)
        .saturating_mul(substeps)
}

/// The shard (0 … n−1) of each run, given each run's expected cost; `n ≥ 1`.
pub fn plan(costs: &[u64], n: usize) -> Vec<usize> {
    assert!(n >= 1, "a plan needs at least one shard");
    let mut order: Vec<usize> = (0..costs.len()).collect();
    // Stable: equal costs keep index order.
    order.sort_by(|&a, &b| costs[b].cmp(&costs[a]));
    let mut load = vec![0u128; n];
    let mut shard_of = vec![0usize; costs.len()];
    for run in order {
        let lightest = (0..n)
            .min_by_key(|&k| (load[k], k))
            .expect("at least one shard");
        load[lightest] += u128::from(costs[run]);
        shard_of[run] = lightest;
    }
    shard_of
}

/// The shard a Slurm job-array task carries out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlurmArrayTask {
    /// `SLURM_ARRAY_TASK_ID`, the shard number K.
    pub task: usize,
    /// `SLURM_ARRAY_TASK_COUNT`, the number of shards N.
    pub count: usize,
}

/// The job-array task this process is, read through `var` (the environment,
/// or a map in tests): `None` outside a job array. An array whose task IDs are
/// not 0 … N−1 in steps of 1 is an error that says to pass `--shard K/N`.
pub fn slurm_array(var: impl Fn(&str) -> Option<String>) -> Result<Option<SlurmArrayTask>, String> {
    let number = |name: &str| -> Result<Option<usize>, String> {
        match var(name) {
            None => Ok(None),
            Some(text) => text.trim().parse::<usize>().map(Some).map_err(|_| {
                format!("{name}={text:?} is not a task number (set by Slurm for a job array)")
            }),
        }
    };
    let Some(task) = number("SLURM_ARRAY_TASK_ID")? else {
        return Ok(None);
    };
    let count = number("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
        "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not; pass --shard K/N".to_string()
    })?;
    let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let max = number("SLURM_ARRAY_TASK_MAX")?.unwrap_or(count.saturating_sub(1));
    let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    if count == 0 || min != 0 || step != 1 || max + 1 != count || task >= count {
        return Err(format!(
            "this job array's task IDs are not 0 … N−1 (task {task}, {count} tasks, IDs {min} … \
             {max} in steps of {step}), so they do not name the shards of one division: pass \
             --shard $SLURM_ARRAY_TASK_ID/N with the N of the original submission \
             (scripts/slurm/resubmit.sh does)"
        ));
    }
    Ok(Some(SlurmArrayTask { task, count }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn equal_costs_go_round_robin() {
        assert_eq!(plan(&[5; 7], 3), vec![0, 1, 2, 0, 1, 2, 0]);
        assert_eq!(plan(&[5; 2], 4), vec![0, 1]);
    }

    #[test]
    fn unequal_costs_are_balanced_not_counted() {
        // Two expensive runs and four cheap ones on two shards: each shard
        // gets one expensive run and two cheap ones (loads 12 and 12).
        let costs = [10, 1, 1, 10, 1, 1];
        let shard = plan(&costs, 2);
        let load = |k| -> u64 { (0..6).filter(|&i| shard[i] == k).map(|i| costs[i]).sum() };
        assert_eq!((load(0), load(1)), (12, 12));
        assert_ne!(shard[0], shard[3]);
        // Expensive runs at the even indices: a split by index modulo 2
        // would give loads 20 and 2; the plan gives 11 and 11.
        let costs = [10, 1, 10, 1];
        let shard = plan(&costs, 2);
        assert_eq!(shard, vec![0, 0, 1, 1]);
    }

    #[test]
    fn every_run_gets_exactly_one_shard() {
        let costs: Vec<u64> = (0..100).map(|i| (i * 37 % 11 + 1) as u64).collect();
        for n in 1..9 {
            let shard = plan(&costs, n);
            assert_eq!(shard.len(), costs.len());
            assert!(shard.iter().all(|&k| k < n));
        }
    }

    #[test]
    fn slurm_array_variables() {
        assert_eq!(slurm_array(env(&[])), Ok(None));
        let full = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
        ]);
        assert_eq!(
            slurm_array(full),
            Ok(Some(SlurmArrayTask { task: 3, count: 8 }))
        );
        // A resubmission of tasks 1 and 3 only: the IDs are not a division.
        let sparse = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]);
        assert!(slurm_array(sparse).unwrap_err().contains("--shard"));
        let one_based = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
        ]);
        assert!(slurm_array(one_based).is_err());
        let garbled = env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert!(
            slurm_array(garbled)
                .unwrap_err()
                .contains("SLURM_ARRAY_TASK_ID")
        );
        let no_count = env(&[("SLURM_ARRAY_TASK_ID", "0")]);
        assert!(slurm_array(no_count).is_err());
    }
}
