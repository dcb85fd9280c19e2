//! The plan as a flat list of work units, and its division into shards.
//!
//! A *unit* is one repetition of one configuration, in plan order (experiments, then
//! configurations, then repetitions), with its cache key and its cost in environment
//! steps. Units with the same key (the first 2 repetitions of a configuration that also
//! runs with 50) are one piece of work.
//!
//! `--shard I/N` computes the distinct keys of shard `I` (0-based). The assignment depends
//! on the plan alone (never on `--threads` or the machine) and balances the step counts:
//! keys in decreasing cost (plan order among equals) each go to the shard with the least
//! cost so far (the lowest-numbered among equals), the classic longest-first rule, which
//! keeps every shard within one repetition's steps of the mean.

use crate::error::{Error, Result};
use crate::exec::cache;
use crate::suite::plan::{Plan, PlannedExperiment, RunConfig};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// One repetition of one configuration.
#[derive(Clone, Debug)]
pub struct Unit<'a> {
    /// Index of the configuration in plan order (across experiments).
    pub job: usize,
    pub experiment: &'a PlannedExperiment,
    pub config: &'a RunConfig,
    pub rep: u32,
    pub key: String,
}

/// Every unit of the plan, in plan order (of an adaptive experiment, the first batch).
pub fn units(plan: &Plan) -> Vec<Unit<'_>> {
    let mut out = Vec::new();
    let mut job = 0;
    for e in &plan.experiments {
        // Indicators change what is recorded, not the numbers: part of the key, not the seed.
        let indicators = (!e.indicators.is_empty())
            .then(|| serde_json::to_string(&e.indicators).unwrap_or_default());
        for c in &e.configs {
            let identity = match &indicators {
                Some(ind) => format!("{}\nindicators={ind}", c.cache_identity()),
                None => c.cache_identity().into_owned(),
            };
            // An adaptive experiment's later batches depend on its tests
            // (`exec::adaptive`): the plan's units are its first batch.
            let reps = match &e.adaptive {
                Some(a) if c.algorithm.learns() => c.repetitions.min(a.min),
                _ => c.repetitions,
            };
            for rep in 0..reps {
                out.push(Unit {
                    job,
                    experiment: e,
                    config: c,
                    rep,
                    key: cache::key(plan.suite.seed, &e.id, &identity, rep),
                });
            }
            job += 1;
        }
    }
    out
}

/// A repetition's cost in environment steps (at least 1): its timestep budget, or its
/// episodes times the episode cap, or its episodes.
pub fn cost(c: &RunConfig) -> u64 {
    let b = &c.budget;
    b.timesteps
        .or_else(|| {
            b.episodes
                .map(|e| e.saturating_mul(b.max_episode_length.unwrap_or(1)))
        })
        .unwrap_or(1)
        .max(1)
}

/// Shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The most shards a plan can be divided into.
pub const MAX_SHARDS: u32 = 100_000;

impl Shard {
    /// `I/N` (0-based), or `slurm` for `SLURM_ARRAY_TASK_ID` (minus `SLURM_ARRAY_TASK_MIN`)
    /// of `SLURM_ARRAY_TASK_COUNT`.
    pub fn parse(s: &str) -> Result<Shard> {
        if s == "slurm" {
            return Self::from_env(|k| std::env::var(k).ok());
        }
        let bad = || {
            Error::Usage(format!(
                "--shard {s}: expected I/N with 0 <= I < N <= {MAX_SHARDS} (for example 0/8), or `slurm`"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<u32>().map_err(|_| bad())?,
            n.trim().parse::<u32>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count || count > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The shard of a Slurm array task, from its environment.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Result<Shard> {
        let get = |k: &str| -> Result<u32> {
            let v = var(k).ok_or_else(|| {
                Error::Usage(format!(
                    "--shard slurm: {k} is not set; run inside a Slurm job array (sbatch --array=0-N) or give --shard I/N"
                ))
            })?;
            v.trim().parse::<u32>().map_err(|_| {
                Error::Usage(format!(
                    "--shard slurm: {k}={v:?} is not a non-negative whole number"
                ))
            })
        };
        let id = get("SLURM_ARRAY_TASK_ID")?;
        let count = get("SLURM_ARRAY_TASK_COUNT")?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(_) => get("SLURM_ARRAY_TASK_MIN")?,
            None => 0,
        };
        let index = id.checked_sub(min).filter(|&i| i < count).ok_or_else(|| {
            Error::Usage(format!(
                "--shard slurm: task {id} of an array starting at {min} with {count} tasks; use a contiguous array such as --array=0-{}",
                count.saturating_sub(1)
            ))
        })?;
        if count > MAX_SHARDS {
            return Err(Error::Usage(format!(
                "--shard slurm: {count} array tasks, at most {MAX_SHARDS}"
            )));
        }
        Ok(Shard { index, count })
    }
}

/// The shard of every unit (indexed like `units`) when divided into `count` shards.
pub fn assign(units: &[Unit], count: u32) -> Vec<u32> {
    let count = count.max(1);
    // Distinct keys, in first-appearance order, with their cost.
    let mut first: HashMap<&str, usize> = HashMap::new();
    let mut distinct: Vec<(u64, usize)> = Vec::new();
    let mut of_unit = Vec::with_capacity(units.len());
    for u in units {
        let d = *first.entry(&u.key).or_insert_with(|| {
            distinct.push((cost(u.config), distinct.len()));
            distinct.len() - 1
        });
        of_unit.push(d);
    }
    let mut order: Vec<usize> = (0..distinct.len()).collect();
    order.sort_by_key(|&d| (Reverse(distinct[d].0), d));
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = (0..count).map(|s| Reverse((0, s))).collect();
    let mut shard_of = vec![0u32; distinct.len()];
    for d in order {
        if let Some(Reverse((load, s))) = heap.pop() {
            shard_of[d] = s;
            heap.push(Reverse((load.saturating_add(distinct[d].0), s)));
        }
    }
    of_unit.into_iter().map(|d| shard_of[d]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_shards_and_slurm_variables() {
        assert_eq!(Shard::parse("3/8").unwrap(), Shard { index: 3, count: 8 });
        for bad in ["8/8", "1/0", "x/2", "2", "-1/3", "0/1000000"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| pairs.iter().find(|p| p.0 == k).map(|p| p.1.to_string())
        };
        let s = Shard::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
        ]))
        .unwrap();
        assert_eq!(s, Shard { index: 4, count: 5 });
        let s = Shard::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]))
        .unwrap();
        assert_eq!(s, Shard { index: 4, count: 5 });
        let e = Shard::from_env(env(&[("SLURM_ARRAY_TASK_COUNT", "5")])).unwrap_err();
        assert!(e.to_string().contains("SLURM_ARRAY_TASK_ID is not set"));
        assert!(
            Shard::from_env(env(&[
                ("SLURM_ARRAY_TASK_ID", "7"),
                ("SLURM_ARRAY_TASK_COUNT", "5"),
            ]))
            .is_err()
        );
    }
}
