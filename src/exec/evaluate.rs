//! The evaluation stage of tune-then-evaluate experiments, as work: which repetitions it
//! runs, running them, and what a cache holds of them (shards, `status`, `--merge`).
//!
//! The stage depends on the tuning results (the selection), so it cannot be planned
//! from the suite alone. [`stage_plan`] turns the tuning results into a second, small
//! [`Plan`]: one experiment per evaluated experiment, holding only the selected
//! configuration in the evaluation stage ([`crate::suite::evaluate::evaluation_config`]),
//! whose seeds and cache keys differ from every tuning repetition's. It runs through the
//! same executor, window and cache as the tuning plan, after it, in plan order, so the
//! results are byte-identical on any thread count.
//!
//! Shards: a `--shard I/N` run computes its share of the tuning repetitions and then,
//! for every evaluated experiment whose tuning repetitions are *all* in the cache, its
//! share of that experiment's evaluation repetitions (the same longest-first division,
//! of the evaluation units). Shards running side by side usually find the tuning
//! incomplete, so a second pass of the same shard commands computes the evaluation (the
//! tuning repetitions then come from the cache). `status` reports each stage as pending
//! (tuning incomplete) or its count; `--merge` fails naming the missing evaluation shards.

use crate::analysis::{ConfigResult, evaluation};
use crate::error::Result;
use crate::exec::cache::{Cache, Limits, Lookup};
use crate::exec::executor::{self, Progress, RunOptions, RunStats, Sink};
use crate::exec::shard::{self, Shard};
use crate::exec::status::{MissingShard, missing_shards};
use crate::suite::evaluate::evaluation_config;
use crate::suite::plan::Plan;
use std::collections::{BTreeMap, HashSet};

/// Whether any experiment of the plan has an evaluation stage.
pub fn has_stages(plan: &Plan) -> bool {
    plan.experiments.iter().any(|e| e.evaluate.is_some())
}

/// The evaluation plan from the tuning results (`tuning[i]`: experiment `i`'s
/// configurations' results, in plan order): for each experiment with an `evaluate`
/// stage whose selection picked a configuration, that configuration alone in the
/// evaluation stage. Experiments for which `include` is false are left out.
pub fn stage_plan(
    plan: &Plan,
    tuning: &[Vec<ConfigResult>],
    include: impl Fn(usize) -> bool,
) -> Plan {
    let mut experiments = Vec::new();
    for (i, (e, results)) in plan.experiments.iter().zip(tuning).enumerate() {
        let Some(spec) = &e.evaluate else { continue };
        if !include(i) {
            continue;
        }
        let Some(k) = evaluation::select(results, &spec.select_by) else {
            continue;
        };
        let Some(c) = e.configs.iter().find(|c| c.id == results[k].id) else {
            continue;
        };
        let mut x = e.clone();
        x.evaluate = None;
        x.configs = vec![evaluation_config(c, spec.repetitions)];
        experiments.push(x);
    }
    Plan {
        suite: plan.suite.clone(),
        report: plan.report.clone(),
        experiments,
        checks: Vec::new(),
    }
}

/// Run the evaluation stages after the tuning results: the selected configurations'
/// results by experiment id, and what the stage computed.
pub(crate) fn run_stages(
    plan: &Plan,
    tuning: &[Vec<ConfigResult>],
    opts: &RunOptions,
    progress: &crate::exec::progress::Reporter,
) -> Result<(BTreeMap<String, ConfigResult>, RunStats)> {
    let stage = stage_plan(plan, tuning, |_| true);
    let units = shard::units(&stage);
    // The count expected every evaluated experiment's repetitions; it ends at those run.
    progress.set_total(progress.done() + units.len() as u64);
    if stage.experiments.is_empty() {
        return Ok((BTreeMap::new(), RunStats::default()));
    }
    let all: Vec<usize> = (0..units.len()).collect();
    let (results, stats) =
        executor::run_units_with(&stage, &units, &all, opts, Sink::Analyse, progress)?;
    let by_id = stage
        .experiments
        .iter()
        .map(|e| e.id.clone())
        .zip(results)
        .collect();
    Ok((by_id, stats))
}

/// Whether every tuning repetition of experiment `i` is in the cache.
fn tuning_complete(plan: &Plan, i: usize, cache: &Cache) -> (bool, u64) {
    let e = &plan.experiments[i];
    let one = Plan {
        experiments: vec![e.clone()],
        checks: Vec::new(),
        ..plan.clone()
    };
    let mut missing = 0;
    let mut seen = HashSet::new();
    for u in shard::units(&one) {
        if seen.insert(u.key.clone()) {
            let limits = Limits::for_unit(u.config, &e.indicators);
            missing += u64::from(!matches!(cache.get(&u.key, &limits), Lookup::Hit(_)));
        }
    }
    (missing == 0, missing)
}

/// The evaluation plan of the experiments whose tuning repetitions are all in the cache,
/// from the cached tuning results (nothing is computed); and the ids of the evaluated
/// experiments still waiting for tuning repetitions, with how many they miss.
fn cached_stage_plan(plan: &Plan, opts: &RunOptions) -> Result<(Plan, Vec<(String, u64)>)> {
    let Some(dir) = &opts.cache else {
        return Ok((stage_plan(plan, &[], |_| false), Vec::new()));
    };
    let cache = Cache::new(dir);
    let mut ready = Vec::new();
    let mut pending = Vec::new();
    for (i, e) in plan.experiments.iter().enumerate() {
        if e.evaluate.is_none() {
            continue;
        }
        match tuning_complete(plan, i, &cache) {
            (true, _) => ready.push(i),
            (false, missing) => pending.push((e.id.clone(), missing)),
        }
    }
    let sub = Plan {
        experiments: ready.iter().map(|&i| plan.experiments[i].clone()).collect(),
        checks: Vec::new(),
        ..plan.clone()
    };
    let units = shard::units(&sub);
    let all: Vec<usize> = (0..units.len()).collect();
    let quiet = RunOptions {
        fresh: false,
        progress: Progress::Quiet,
        ..opts.clone()
    };
    let (results, _) = executor::run_units(&sub, &units, &all, &quiet, Sink::Analyse)?;
    let mut grouped = Vec::new();
    let mut it = results.into_iter();
    for e in &sub.experiments {
        grouped.push(it.by_ref().take(e.configs.len()).collect::<Vec<_>>());
    }
    Ok((stage_plan(&sub, &grouped, |_| true), pending))
}

/// After a shard's tuning share: its share of the evaluation repetitions of every
/// evaluated experiment whose tuning repetitions are all in the cache. Returns what it
/// computed and the experiments still pending (their tuning is incomplete).
pub fn compute_shard_stages(
    plan: &Plan,
    opts: &RunOptions,
    shard: Shard,
) -> Result<(RunStats, Vec<String>)> {
    if !has_stages(plan) {
        return Ok((RunStats::default(), Vec::new()));
    }
    let (stage, pending) = cached_stage_plan(plan, opts)?;
    let units = shard::units(&stage);
    let of = assign(&units, shard.count);
    let mut seen = HashSet::new();
    let mine: Vec<usize> = (0..units.len())
        .filter(|&i| of[i] == shard.index && seen.insert(units[i].key.as_str()))
        .collect();
    let stats = if mine.is_empty() {
        RunStats::default()
    } else {
        executor::run_units(&stage, &units, &mine, opts, Sink::CacheOnly)?.1
    };
    Ok((stats, pending.into_iter().map(|p| p.0).collect()))
}

/// The shard of every evaluation unit: each experiment's evaluation repetitions are
/// divided among the `count` shards on their own (longest first, as
/// [`shard::assign`]), so an experiment's division does not depend on which other
/// experiments' selections are known yet.
fn assign(units: &[shard::Unit], count: u32) -> Vec<u32> {
    let mut of = vec![0u32; units.len()];
    let mut start = 0;
    while start < units.len() {
        let job = units[start].job;
        let end = start + units[start..].iter().take_while(|u| u.job == job).count();
        for (k, s) in shard::assign(&units[start..end], count)
            .into_iter()
            .enumerate()
        {
            of[start + k] = s;
        }
        start = end;
    }
    of
}

/// What a cache holds of one evaluation stage.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StageState {
    /// Its tuning repetitions are not all in the cache (this many missing): the
    /// selection, and so the evaluation's repetitions, are not known yet.
    Pending { missing_tuning: u64 },
    /// The selection is known: evaluation repetitions done of total, and per shard
    /// count asked about, the shards with evaluation repetitions missing.
    Known {
        label: String,
        done: u64,
        total: u64,
        shards: Vec<(u32, Vec<MissingShard>)>,
    },
}

/// The evaluation stages of a plan as a cache holds them.
#[derive(Clone, Debug, Default)]
pub struct StagesStatus {
    pub stages: Vec<(String, StageState)>,
}

impl StagesStatus {
    /// Every stage's selection known and its repetitions in the cache.
    pub fn complete(&self) -> bool {
        self.stages
            .iter()
            .all(|(_, s)| matches!(s, StageState::Known { done, total, .. } if done == total))
    }

    /// Evaluation repetitions missing from stages whose selection is known.
    pub fn missing(&self) -> u64 {
        self.stages
            .iter()
            .map(|(_, s)| match s {
                StageState::Known { done, total, .. } => total - done,
                StageState::Pending { .. } => 0,
            })
            .sum()
    }

    /// The status as text (empty without stages); `rerun` is the command prefix to
    /// compute a shard.
    pub fn text(&self, rerun: &str) -> String {
        if self.stages.is_empty() {
            return String::new();
        }
        let mut s = String::from("evaluation stages (tune, then evaluate):\n");
        let w = self.stages.iter().map(|e| e.0.len()).max().unwrap_or(0);
        for (id, st) in &self.stages {
            match st {
                StageState::Pending { missing_tuning } => s.push_str(&format!(
                    "  {id:w$}  pending: {missing_tuning} tuning repetitions are not in the cache yet, and the selection needs them all; compute them, then run the shards again for the evaluation\n"
                )),
                StageState::Known {
                    label,
                    done,
                    total,
                    shards,
                } => {
                    s.push_str(&format!(
                        "  {id:w$}  {done:>7} / {total} evaluation repetitions of the selected `{label}`\n"
                    ));
                    for (_, missing) in shards {
                        for m in missing {
                            s.push_str(&format!(
                                "    missing: shard {} ({} of {} evaluation repetitions not in the cache): {rerun} --shard {}\n",
                                m.shard, m.missing, m.total, m.shard
                            ));
                        }
                    }
                }
            }
        }
        s
    }
}

/// What `cache` holds of the plan's evaluation stages; `counts` are the shard counts
/// to name missing shards of (as [`crate::exec::status::scan`]). Reads the tuning
/// entries of evaluated experiments to know their selections; computes nothing.
pub fn scan(plan: &Plan, cache: &Cache, counts: &[u32]) -> Result<StagesStatus> {
    if !has_stages(plan) {
        return Ok(StagesStatus::default());
    }
    let opts = RunOptions::reading(cache);
    let (stage, pending) = cached_stage_plan(plan, &opts)?;
    let units = shard::units(&stage);
    let present: Vec<bool> = units
        .iter()
        .map(|u| {
            let limits = Limits::for_unit(u.config, &u.experiment.indicators);
            matches!(cache.get(&u.key, &limits), Lookup::Hit(_))
        })
        .collect();
    let mut stages = Vec::new();
    for e in &plan.experiments {
        if e.evaluate.is_none() {
            continue;
        }
        if let Some((_, missing)) = pending.iter().find(|p| p.0 == e.id) {
            stages.push((
                e.id.clone(),
                StageState::Pending {
                    missing_tuning: *missing,
                },
            ));
            continue;
        }
        let Some(x) = stage.experiments.iter().position(|s| s.id == e.id) else {
            // Nothing selectable (every configuration failed): nothing to evaluate.
            continue;
        };
        let mine = |i: usize| units[i].job == x;
        let total = (0..units.len()).filter(|&i| mine(i)).count() as u64;
        let done = (0..units.len()).filter(|&i| mine(i) && present[i]).count() as u64;
        let mut shards = Vec::new();
        for &count in counts {
            let of = assign(&units, count);
            let counted = (0..units.len()).filter(|&i| mine(i));
            shards.push((count, missing_shards(count, &of, counted, &present)));
        }
        stages.push((
            e.id.clone(),
            StageState::Known {
                label: stage.experiments[x].configs[0].label.clone(),
                done,
                total,
                shards,
            },
        ));
    }
    Ok(StagesStatus { stages })
}

/// The evaluation plan as far as `cache` holds the tuning repetitions it depends on
/// (computes nothing): its units are the evaluation entries a run of `plan` reads.
pub fn cached_stage(plan: &Plan, cache: &Cache) -> Result<Plan> {
    if !has_stages(plan) {
        return Ok(stage_plan(plan, &[], |_| false));
    }
    let opts = RunOptions::reading(cache);
    Ok(cached_stage_plan(plan, &opts)?.0)
}

/// The cache keys the evaluation stages of `plan` may use, whatever they select: every
/// learning configuration's evaluation repetitions (so pruning keeps them).
pub fn possible_keys(plan: &Plan) -> Vec<String> {
    let mut p = Plan {
        experiments: Vec::new(),
        checks: Vec::new(),
        ..plan.clone()
    };
    for e in &plan.experiments {
        let Some(spec) = &e.evaluate else { continue };
        let mut x = e.clone();
        x.evaluate = None;
        x.configs = e
            .configs
            .iter()
            .filter(|c| c.algorithm.learns())
            .map(|c| evaluation_config(c, spec.repetitions))
            .collect();
        p.experiments.push(x);
    }
    shard::units(&p).into_iter().map(|u| u.key).collect()
}
