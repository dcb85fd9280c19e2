//! What a cache holds of a plan: repetitions done per experiment, shards with missing
//! repetitions (by name), and whether a random sample of its entries is what rlsuite
//! computes ([`verify_sample`], `--merge N --verify-sample K`); pruning is
//! [`crate::exec::prune`].
//!
//! A shard run leaves a mark `shards/<plan>-of-<N>` in the cache (`<plan>`: a digest of
//! the plan's cache keys), so `rlsuite status` can name the shards of an `N`-way run
//! without being told `N`. Marks are files, like packs: copying caches together keeps
//! them.

use crate::error::Result;
use crate::exec::cache::{self, Cache, Limits, Lookup};
pub use crate::exec::prune::{Pruned, prune};
use crate::exec::shard::{self, Shard};
use crate::exec::{adaptive, evaluate};
use crate::suite::plan::Plan;
use crate::suite::seed::hex;
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::collections::{BTreeSet, HashSet};
use std::path::Path;

/// The cache's name for a plan: a digest of its keys in order (16 hex digits).
pub fn plan_id(plan: &Plan) -> String {
    let mut h = Sha256::new();
    for u in shard::units(plan) {
        h.update(u.key.as_bytes());
    }
    hex(&h.finalize())[..16].to_string()
}

/// The folder of the shard marks inside the cache folder.
pub(crate) const MARKS: &str = "shards";

/// Record that the plan is being computed in `count` shards.
pub fn mark_shards(cache: &Cache, plan: &Plan, count: u32) -> std::io::Result<()> {
    let dir = cache.dir().join(MARKS);
    std::fs::create_dir_all(cache.dir())?;
    cache::tag(cache.dir());
    match std::fs::create_dir(&dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            if !std::fs::symlink_metadata(&dir)?.is_dir() {
                return Err(std::io::Error::other(format!(
                    "{} is not a folder",
                    dir.display()
                )));
            }
        }
        Err(e) => return Err(e),
    }
    let path = dir.join(format!("{}-of-{count}", plan_id(plan)));
    if std::fs::symlink_metadata(&path).is_ok() {
        return Ok(());
    }
    cache::write_exclusive(&dir, &path, format!("{}\n", plan.suite.file).as_bytes())
}

/// The shard counts the cache's marks name for this plan.
pub fn marked_counts(cache: &Cache, plan: &Plan) -> Vec<u32> {
    let prefix = format!("{}-of-", plan_id(plan));
    let mut counts = BTreeSet::new();
    if let Ok(rd) = std::fs::read_dir(cache.dir().join(MARKS)) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(n) = name
                .strip_prefix(&prefix)
                .and_then(|n| n.parse::<u32>().ok())
                && (1..=shard::MAX_SHARDS).contains(&n)
            {
                counts.insert(n);
            }
        }
    }
    counts.into_iter().collect()
}

/// Repetitions done of one experiment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExperimentStatus {
    pub id: String,
    pub done: u64,
    pub total: u64,
}

/// One shard with repetitions missing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MissingShard {
    pub shard: Shard,
    pub missing: u64,
    pub total: u64,
}

/// The shards of a `count`-way division (`of[i]`: unit `i`'s shard) that miss some of
/// the units `counted` (`present[i]`: unit `i` is in the cache), with their totals.
pub(crate) fn missing_shards(
    count: u32,
    of: &[u32],
    counted: impl Iterator<Item = usize>,
    present: &[bool],
) -> Vec<MissingShard> {
    let mut total = vec![0u64; count as usize];
    let mut missing = vec![0u64; count as usize];
    for i in counted {
        total[of[i] as usize] += 1;
        missing[of[i] as usize] += u64::from(!present[i]);
    }
    (0..count)
        .filter(|&s| missing[s as usize] > 0)
        .map(|s| MissingShard {
            shard: Shard { index: s, count },
            missing: missing[s as usize],
            total: total[s as usize],
        })
        .collect()
}

/// What the cache holds of a plan.
#[derive(Clone, Debug)]
pub struct Status {
    pub experiments: Vec<ExperimentStatus>,
    /// Per shard count asked about or marked: the shards with missing repetitions.
    pub shards: Vec<(u32, Vec<MissingShard>)>,
}

impl Status {
    pub fn done(&self) -> u64 {
        self.experiments.iter().map(|e| e.done).sum()
    }
    pub fn total(&self) -> u64 {
        self.experiments.iter().map(|e| e.total).sum()
    }
    pub fn complete(&self) -> bool {
        self.done() == self.total()
    }

    /// The status as text; `rerun` is the command prefix to compute a shard.
    pub fn text(&self, cache_dir: &Path, rerun: &str) -> String {
        let mut s = format!(
            "cache {}: {} of {} repetitions done\n",
            cache_dir.display(),
            self.done(),
            self.total()
        );
        let w = self
            .experiments
            .iter()
            .map(|e| e.id.len())
            .max()
            .unwrap_or(0);
        for e in &self.experiments {
            s.push_str(&format!("  {:w$}  {:>7} / {}\n", e.id, e.done, e.total));
        }
        for (count, missing) in &self.shards {
            if missing.is_empty() {
                s.push_str(&format!("shards: all {count} complete\n"));
                continue;
            }
            s.push_str(&format!(
                "shards: {} of {count} incomplete\n",
                missing.len()
            ));
            for m in missing {
                s.push_str(&format!(
                    "  missing: shard {} ({} of {} repetitions not in the cache): {rerun} --shard {}\n",
                    m.shard, m.missing, m.total, m.shard
                ));
            }
        }
        s
    }
}

/// Check every repetition of the plan against the cache (entries are read and validated
/// as a run would), and report the shards of each of `counts` that miss some.
pub fn scan(plan: &Plan, cache: &Cache, counts: &[u32]) -> Status {
    let units = shard::units(plan);
    // Only the plan's keys are indexed.
    let cache = &Cache::for_keys(cache.dir(), units.iter().map(|u| u.key.as_str()));
    let limits: Vec<Limits> = plan
        .experiments
        .iter()
        .flat_map(|e| e.configs.iter().map(|c| Limits::for_unit(c, &e.indicators)))
        .collect();
    let present: Vec<bool> = units
        .par_iter()
        .map(|u| matches!(cache.get(&u.key, &limits[u.job]), Lookup::Hit(_)))
        .collect();
    let mut experiments: Vec<ExperimentStatus> = plan
        .experiments
        .iter()
        .map(|e| ExperimentStatus {
            id: e.id.clone(),
            done: 0,
            total: 0,
        })
        .collect();
    let mut exp_of_job = Vec::new();
    for (i, e) in plan.experiments.iter().enumerate() {
        exp_of_job.extend(std::iter::repeat_n(i, e.configs.len()));
    }
    for (u, &p) in units.iter().zip(&present) {
        let e = &mut experiments[exp_of_job[u.job]];
        e.total += 1;
        e.done += u64::from(p);
    }
    let mut shards = Vec::new();
    for &count in counts {
        let of = shard::assign(&units, count);
        // Each distinct key once: a shared repetition is computed by one shard.
        let mut seen = HashSet::new();
        let distinct = (0..units.len()).filter(|&i| seen.insert(units[i].key.as_str()));
        shards.push((count, missing_shards(count, &of, distinct, &present)));
    }
    Status {
        experiments,
        shards,
    }
}

/// Total bytes of the regular files of a cache folder (entries, marks), not following
/// symlinks.
pub fn size_of(dir: &Path) -> (u64, u64) {
    let mut files = 0;
    let mut bytes = 0;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let Ok(m) = std::fs::symlink_metadata(e.path()) else {
                continue;
            };
            if m.is_dir() && d == dir {
                stack.push(e.path());
            } else if m.is_file() {
                files += 1;
                bytes += m.len();
            }
        }
    }
    (files, bytes)
}
/// A sampled cache entry that is not what rlsuite computes for its key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mismatch {
    pub experiment: String,
    pub label: String,
    pub rep: u32,
    pub why: String,
}

/// Recompute `n` entries chosen at random among every cache entry a run of `plan` reads
/// (every one when `n` is at least their number): the plan's repetitions, every batch
/// of its adaptive experiments that the cache holds ([`adaptive::reached_plan`]) and
/// its evaluation stages ([`evaluate::cached_stage`]); compare each with the cache's
/// copy. Returns how many were checked and the ones that differ, in plan order. A cache
/// from elsewhere is input like any other: its checksums show only that its bytes are
/// the ones written, not that rlsuite computed them.
pub fn verify_sample(plan: &Plan, cache: &Cache, n: usize) -> Result<(usize, Vec<Mismatch>)> {
    let later = adaptive::reached_plan(plan, cache)?;
    let stage = evaluate::cached_stage(plan, cache)?;
    let mut seen = HashSet::new();
    let units: Vec<_> = [plan, &later, &stage]
        .into_iter()
        .flat_map(|p| shard::units(p).into_iter().map(move |u| (p, u)))
        .filter(|(_, u)| seen.insert(u.key.clone()))
        .collect();
    let mut order: Vec<usize> = (0..units.len()).collect();
    let mut x = u64::from_str_radix(&crate::atomic::random_hex()[..16], 16).unwrap_or(1);
    let take = n.min(order.len());
    for i in 0..take {
        // splitmix64: the sample is unpredictable (the generator is seeded by the OS), the
        // results never depend on it.
        x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        let j = i + (z % (order.len() - i) as u64) as usize;
        order.swap(i, j);
    }
    let mut picked = order[..take].to_vec();
    picked.sort_unstable();
    let mut bad: Vec<Mismatch> = picked
        .par_iter()
        .filter_map(|&i| {
            let (p, u) = &units[i];
            let lim = Limits::for_unit(u.config, &u.experiment.indicators);
            let why = match cache.get(&u.key, &lim) {
                Lookup::Hit(o) => {
                    let again = crate::exec::executor::run_repetition_recording(
                        p.suite.seed,
                        &u.experiment.id,
                        u.config,
                        &u.experiment.indicators,
                        u.rep,
                    );
                    (*o != again).then(|| "differs from its recomputation".to_string())
                }
                Lookup::Miss => Some("missing".to_string()),
                Lookup::Invalid(w) => Some(w),
            }?;
            Some(Mismatch {
                experiment: u.experiment.id.clone(),
                label: if u.config.stage.is_tuning() {
                    u.config.label.clone()
                } else {
                    format!("{} (evaluation stage)", u.config.label)
                },
                rep: u.rep,
                why,
            })
        })
        .collect();
    bad.sort_by(|a, b| (&a.experiment, &a.label, a.rep).cmp(&(&b.experiment, &b.label, b.rep)));
    Ok((take, bad))
}

/// The mismatches by configuration: `experiment / label: repetitions 0, 3 (why)`.
pub fn mismatch_text(bad: &[Mismatch]) -> String {
    let mut s = String::new();
    let mut i = 0;
    while i < bad.len() {
        let (e, l) = (&bad[i].experiment, &bad[i].label);
        let group: Vec<&Mismatch> = bad[i..]
            .iter()
            .take_while(|m| &m.experiment == e && &m.label == l)
            .collect();
        let reps: Vec<String> = group.iter().map(|m| m.rep.to_string()).collect();
        s.push_str(&format!(
            "  {e} / {l}: repetition{} {} ({})\n",
            if reps.len() == 1 { "" } else { "s" },
            reps.join(", "),
            group[0].why
        ));
        i += group.len();
    }
    s
}
