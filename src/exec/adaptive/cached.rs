//! Adaptive experiments as a cache holds them: a walk through the batches as far as the
//! cache has them, in which a shard computes its share of each later batch
//! ([`compute_shard_batches`]) or nothing is computed ([`scan`], for `status` and
//! `--merge`), and the keys pruning must keep ([`possible_keys`]).

use super::{Walk, has_adaptive};
use crate::error::Result;
use crate::exec::cache::{Cache, Limits, Lookup};
use crate::exec::executor::{self, Progress, RunOptions, RunStats, Sink};
use crate::exec::progress::Reporter;
use crate::exec::shard::{self, Shard};
use crate::exec::status::{MissingShard, missing_shards};
use crate::suite::plan::Plan;

/// Per unit of `units`, whether it is in the cache (looked up for the units of `todo`
/// only; the others count as present).
fn presence(cache: &Cache, units: &[shard::Unit], todo: &[usize]) -> Vec<bool> {
    let mut present = vec![true; units.len()];
    for &i in todo {
        let u = &units[i];
        let limits = Limits::for_unit(u.config, &u.experiment.indicators);
        present[i] = matches!(cache.get(&u.key, &limits), Lookup::Hit(_));
    }
    present
}

/// The units of `todo` that belong to plan experiment `x` (by the batch's `jobs`).
fn of_experiment(
    walk: &Walk,
    units: &[shard::Unit],
    jobs: &[usize],
    todo: &[usize],
    x: usize,
) -> Vec<usize> {
    // The experiment's jobs: from its first, one per configuration (kept by the walk).
    let Some(ex) = walk.experiments.iter().find(|e| e.index == x) else {
        return Vec::new();
    };
    let jobs_of = ex.first_job..ex.first_job + walk.plan.experiments[x].configs.len();
    todo.iter()
        .copied()
        .filter(|&i| jobs_of.contains(&jobs[units[i].job]))
        .collect()
}

/// What a cache holds of an adaptive experiment's batches.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BatchState {
    /// Every batch its tests asked for is in the cache.
    Done { looks: u32 },
    /// Batch `look` (1-based) is not all in the cache: this many of its repetitions are
    /// missing, and per shard count asked about, the shards missing some.
    Waiting {
        look: u32,
        missing: u64,
        total: u64,
        shards: Vec<(u32, Vec<MissingShard>)>,
    },
}

/// The adaptive experiments of a plan as a cache holds them.
#[derive(Clone, Debug, Default)]
pub struct AdaptiveStatus {
    pub experiments: Vec<(String, BatchState)>,
}

impl AdaptiveStatus {
    pub fn complete(&self) -> bool {
        self.experiments
            .iter()
            .all(|(_, s)| matches!(s, BatchState::Done { .. }))
    }

    /// The status as text (empty without adaptive experiments); `rerun` is the command
    /// prefix to compute a shard.
    pub fn text(&self, rerun: &str) -> String {
        if self.experiments.is_empty() {
            return String::new();
        }
        let mut s = String::from("adaptive experiments (repetitions decided by the evidence):\n");
        let w = self
            .experiments
            .iter()
            .map(|e| e.0.len())
            .max()
            .unwrap_or(0);
        for (id, st) in &self.experiments {
            match st {
                BatchState::Done { looks } => s.push_str(&format!(
                    "  {id:w$}  decided: every batch its tests asked for is in the cache ({looks} looks)\n"
                )),
                BatchState::Waiting {
                    look,
                    missing,
                    total,
                    shards,
                } => {
                    s.push_str(&format!(
                        "  {id:w$}  batch {look}: {missing} of {total} repetitions are not in the cache; the next batch depends on them\n"
                    ));
                    for (_, ms) in shards {
                        for m in ms {
                            s.push_str(&format!(
                                "    missing: shard {} ({} of {} repetitions of the batch): {rerun} --shard {}\n",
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

/// What a shard does at each batch (or a scan, which computes nothing).
enum Mode<'a> {
    Shard(Shard),
    Scan(&'a [u32]),
}

/// Walk the batches as far as the cache holds them: a shard computes its share of each
/// later batch on the way; returns what it computed, the state of each experiment, and
/// per job (configuration, plan order) the repetitions the walk reached (0 outside
/// adaptive experiments).
fn walk_cached(
    plan: &Plan,
    opts: &RunOptions,
    mode: Mode,
) -> Result<(RunStats, AdaptiveStatus, Vec<u32>)> {
    let mut stats = RunStats::default();
    let mut status = AdaptiveStatus::default();
    let Some(dir) = &opts.cache else {
        return Ok((stats, status, Vec::new()));
    };
    let cache = Cache::new(dir);
    let quiet = RunOptions {
        fresh: false,
        progress: Progress::Quiet,
        ..opts.clone()
    };
    let mut walk = Walk::new(plan);
    let mut waiting: Vec<(usize, BatchState)> = Vec::new();
    while walk.walking() {
        let (batch, jobs) = walk.batch_plan(|i| plan.experiments[i].adaptive.is_some());
        let units = shard::units(&batch);
        let todo = walk.todo(&units, &jobs);
        let mut present = presence(&cache, &units, &todo);
        let actives: Vec<usize> = walk
            .experiments
            .iter()
            .filter(|x| x.active)
            .map(|x| x.index)
            .collect();
        let mut ready = Vec::new();
        for x in actives {
            let mine = of_experiment(&walk, &units, &jobs, &todo, x);
            let look = walk
                .experiments
                .iter()
                .find(|e| e.index == x)
                .and_then(|e| e.tracker.as_ref().map(|t| t.next))
                .unwrap_or(0);
            if let Mode::Shard(shard) = &mode
                && look > 0
                && mine.iter().any(|&i| !present[i])
            {
                // This shard's share of the batch (the first batch is the plan's).
                let part: Vec<shard::Unit> = mine.iter().map(|&i| units[i].clone()).collect();
                let of = shard::assign(&part, shard.count);
                let share: Vec<usize> = mine
                    .iter()
                    .zip(&of)
                    .filter(|&(&i, &s)| s == shard.index && !present[i])
                    .map(|(&i, _)| i)
                    .collect();
                if !share.is_empty() {
                    let s = executor::run_units(&batch, &units, &share, opts, Sink::CacheOnly)?.1;
                    stats.add(&s);
                    for &i in &share {
                        present[i] = true;
                    }
                }
            }
            if mine.iter().all(|&i| present[i]) {
                ready.push(x);
            } else {
                let missing = mine.iter().filter(|&&i| !present[i]).count() as u64;
                let mut shards = Vec::new();
                if let Mode::Scan(counts) = &mode {
                    let part: Vec<shard::Unit> = mine.iter().map(|&i| units[i].clone()).collect();
                    let local_present: Vec<bool> = mine.iter().map(|&i| present[i]).collect();
                    for &count in counts.iter() {
                        // The first batch is divided with the plan (its shards are the
                        // plan's, reported by `status` already); later ones on their own.
                        if look == 0 {
                            continue;
                        }
                        let of = shard::assign(&part, count);
                        shards.push((
                            count,
                            missing_shards(count, &of, 0..part.len(), &local_present),
                        ));
                    }
                }
                waiting.push((
                    x,
                    BatchState::Waiting {
                        look: look + 1,
                        missing,
                        total: mine.len() as u64,
                        shards,
                    },
                ));
                if let Some(e) = walk.experiments.iter_mut().find(|e| e.index == x) {
                    e.active = false;
                }
            }
        }
        if ready.is_empty() {
            break;
        }
        let (batch, jobs) = walk.batch_plan(|i| ready.contains(&i));
        let progress = Reporter::new(Progress::Quiet, 0);
        walk.run(&batch, &jobs, &quiet, &progress)?;
        walk.look(|i| ready.contains(&i));
    }
    for x in &walk.experiments {
        let id = plan.experiments[x.index].id.clone();
        let state = match waiting.iter().find(|w| w.0 == x.index) {
            Some((_, s)) => s.clone(),
            None => BatchState::Done {
                looks: x.tracker.as_ref().map_or(0, |t| t.next),
            },
        };
        status.experiments.push((id, state));
    }
    Ok((stats, status, walk.done))
}

/// After a shard's share of the plan: its share of every adaptive experiment's later
/// batches, as far as the cache holds the batches before them. Returns what it computed
/// and the experiments still waiting for other shards.
pub fn compute_shard_batches(
    plan: &Plan,
    opts: &RunOptions,
    shard: Shard,
) -> Result<(RunStats, Vec<String>)> {
    if !has_adaptive(plan) {
        return Ok((RunStats::default(), Vec::new()));
    }
    let (stats, status, _) = walk_cached(plan, opts, Mode::Shard(shard))?;
    let pending = status
        .experiments
        .into_iter()
        .filter(|(_, s)| !matches!(s, BatchState::Done { .. }))
        .map(|(id, _)| id)
        .collect();
    Ok((stats, pending))
}

/// What `cache` holds of the plan's adaptive experiments (computes nothing); `counts`
/// are the shard counts to name missing shards of.
pub fn scan(plan: &Plan, cache: &Cache, counts: &[u32]) -> Result<AdaptiveStatus> {
    if !has_adaptive(plan) {
        return Ok(AdaptiveStatus::default());
    }
    Ok(walk_cached(plan, &RunOptions::reading(cache), Mode::Scan(counts))?.1)
}

/// The plan's adaptive experiments as far as `cache` holds their batches, as a plan of
/// fixed repetitions (computes nothing): each learning configuration with the
/// repetitions of every batch the walk reached (none when the cache lacks the first
/// batch, which is among the plan's own units), the others as planned. Its units are the cache entries a run of `plan` reads for them, under the
/// same keys (a key does not depend on the repetition count).
pub fn reached_plan(plan: &Plan, cache: &Cache) -> Result<Plan> {
    let mut p = Plan {
        experiments: Vec::new(),
        checks: Vec::new(),
        ..plan.clone()
    };
    if !has_adaptive(plan) {
        return Ok(p);
    }
    let (_, _, reached) = walk_cached(plan, &RunOptions::reading(cache), Mode::Scan(&[]))?;
    let mut job = 0;
    for e in &plan.experiments {
        if e.adaptive.is_none() {
            job += e.configs.len();
            continue;
        }
        let mut x = e.clone();
        x.adaptive = None;
        for c in &mut x.configs {
            // The first batch is among the plan's own units whatever the walk reached.
            if c.algorithm.learns() {
                c.repetitions = reached.get(job).copied().unwrap_or(0);
            }
            job += 1;
        }
        p.experiments.push(x);
    }
    Ok(p)
}

/// The cache keys the adaptive experiments of `plan` may use, whatever their tests
/// decide: every repetition up to `max` (so pruning keeps them).
pub fn possible_keys(plan: &Plan) -> Vec<String> {
    let mut p = Plan {
        experiments: Vec::new(),
        checks: Vec::new(),
        ..plan.clone()
    };
    for e in plan.experiments.iter().filter(|e| e.adaptive.is_some()) {
        let mut x = e.clone();
        x.adaptive = None;
        p.experiments.push(x);
    }
    shard::units(&p).into_iter().map(|u| u.key).collect()
}
