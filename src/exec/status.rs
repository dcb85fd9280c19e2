//! What a cache holds of a plan: repetitions done per experiment, shards with missing
//! repetitions (by name), and pruning the entries no suite refers to.
//!
//! Pruning rewrites each pack (`packs/*.pack`, [`crate::exec::cache`]) without its
//! records that no suite refers to, fail their checksum, or repeat a key already kept;
//! a pack left with nothing is removed, one still being written (locked by its process)
//! is left alone.
//!
//! A shard run leaves a mark `shards/<plan>-of-<N>` in the cache (`<plan>`: a digest of
//! the plan's cache keys), so `rlsuite status` can name the shards of an `N`-way run
//! without being told `N`. Marks are files like entries: copying caches together keeps
//! them.

use crate::exec::cache::{self, Cache, Limits, Lookup, RawKey};
use crate::exec::shard::{self, Shard};
use crate::suite::plan::Plan;
use crate::suite::seed::hex;
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::collections::{BTreeSet, HashSet};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// The cache's name for a plan: a digest of its keys in order (16 hex digits).
pub fn plan_id(plan: &Plan) -> String {
    let mut h = Sha256::new();
    for u in shard::units(plan) {
        h.update(u.key.as_bytes());
    }
    hex(&h.finalize())[..16].to_string()
}

const MARKS: &str = "shards";

/// Record that the plan is being computed in `count` shards.
pub fn mark_shards(cache: &Cache, plan: &Plan, count: u32) -> std::io::Result<()> {
    let dir = cache.dir().join(MARKS);
    std::fs::create_dir_all(cache.dir())?;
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
        let mut total = vec![0u64; count as usize];
        let mut missing = vec![0u64; count as usize];
        let mut seen = HashSet::new();
        for (i, u) in units.iter().enumerate() {
            if seen.insert(u.key.as_str()) {
                total[of[i] as usize] += 1;
                missing[of[i] as usize] += u64::from(!present[i]);
            }
        }
        let list = (0..count)
            .filter(|&s| missing[s as usize] > 0)
            .map(|s| MissingShard {
                shard: Shard { index: s, count },
                missing: missing[s as usize],
                total: total[s as usize],
            })
            .collect();
        shards.push((count, list));
    }
    Status {
        experiments,
        shards,
    }
}

/// What pruning did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Pruned {
    pub removed: u64,
    pub removed_bytes: u64,
    pub kept: u64,
    pub kept_bytes: u64,
}

/// Temporary files younger than this may belong to a running shard and are kept.
const STALE_TEMPORARY: Duration = Duration::from_secs(3600);

/// Remove every entry and shard mark of `dir` that none of `plans` refers to, and stale
/// temporary files. Only files named like the cache's own are touched; symlinks are
/// removed, never followed; anything else is left alone. Entries of the former layout
/// (one file `<2 hex>/<64 hex>.bin` each, not read by this version) are removed.
pub fn prune(dir: &Path, plans: &[&Plan], dry_run: bool) -> std::io::Result<Pruned> {
    let mut keep: HashSet<RawKey> = HashSet::new();
    let mut marks: HashSet<String> = HashSet::new();
    for p in plans {
        for u in shard::units(p) {
            keep.extend(cache::raw_key(&u.key));
        }
        marks.insert(plan_id(p));
    }
    let mut out = Pruned::default();
    let rd = match std::fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(e),
    };
    for top in rd.flatten() {
        let name = top.file_name().to_string_lossy().into_owned();
        let Ok(meta) = std::fs::symlink_metadata(top.path()) else {
            continue;
        };
        if !meta.is_dir() {
            if cache::is_temporary(&name) && stale(&meta) {
                remove(&top.path(), 1, meta.len(), dry_run, &mut out);
            }
            continue;
        }
        if name == cache::PACKS {
            prune_packs(&top.path(), &keep, dry_run, &mut out)?;
            continue;
        }
        let is_sub = name.len() == 2 && name.bytes().all(|b| b.is_ascii_hexdigit());
        if !is_sub && name != MARKS {
            continue;
        }
        let Ok(inner) = std::fs::read_dir(top.path()) else {
            continue;
        };
        for f in inner.flatten() {
            let fname = f.file_name().to_string_lossy().into_owned();
            let Ok(m) = std::fs::symlink_metadata(f.path()) else {
                continue;
            };
            if m.is_dir() {
                continue;
            }
            if cache::is_temporary(&fname) {
                if stale(&m) {
                    remove(&f.path(), 1, m.len(), dry_run, &mut out);
                }
            } else if is_sub && is_entry_name(&fname) {
                remove(&f.path(), 1, m.len(), dry_run, &mut out);
            } else if !is_sub
                && let Some((id, _)) = fname.split_once("-of-")
                && (!marks.contains(id) || !m.is_file())
            {
                remove(&f.path(), 1, m.len(), dry_run, &mut out);
            }
        }
        if !dry_run {
            // Only succeeds when empty.
            let _ = std::fs::remove_dir(top.path());
        }
    }
    Ok(out)
}

/// Remove `path`, counting `entries` entries of `bytes` bytes (only counted on a dry run).
fn remove(path: &Path, entries: u64, bytes: u64, dry_run: bool, out: &mut Pruned) {
    if dry_run || std::fs::remove_file(path).is_ok() {
        out.removed += entries;
        out.removed_bytes += bytes;
    }
}

/// Prune the packs of `dir` (in name order: the first valid copy of a key is kept).
fn prune_packs(
    dir: &Path,
    keep: &HashSet<RawKey>,
    dry_run: bool,
    out: &mut Pruned,
) -> std::io::Result<()> {
    let mut names: Vec<(String, PathBuf)> = std::fs::read_dir(dir)?
        .flatten()
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
        .collect();
    names.sort();
    let mut kept_keys: HashSet<RawKey> = HashSet::new();
    for (name, path) in names {
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        if cache::is_temporary(&name) {
            if meta.is_file() && stale(&meta) {
                remove(&path, 0, meta.len(), dry_run, out);
            }
            continue;
        }
        if !cache::is_pack_name(&name) || meta.is_dir() {
            continue;
        }
        let Some((file, records)) = cache::open_pack(&path) else {
            // Named like a pack but not one (a symlink, a FIFO, foreign bytes).
            remove(&path, 0, meta.len(), dry_run, out);
            continue;
        };
        // A pack its process is still writing is left alone.
        if matches!(file.try_lock(), Err(std::fs::TryLockError::WouldBlock)) {
            for r in &records {
                kept_keys.insert(r.0);
            }
            out.kept += records.len() as u64;
            out.kept_bytes += meta.len();
            continue;
        }
        let mut kept = Vec::new();
        for &(key, offset, len, sum) in &records {
            if !keep.contains(&key) || kept_keys.contains(&key) {
                continue;
            }
            let mut payload = vec![0u8; len as usize];
            if file.read_exact_at(&mut payload, offset).is_err()
                || cache::record_checksum(&key, &payload) != sum
            {
                continue;
            }
            kept_keys.insert(key);
            kept.push(cache::record_bytes(&key, &sum, &payload));
        }
        let end = records
            .last()
            .map_or(cache::MAGIC.len() as u64, |r| r.1 + u64::from(r.2));
        let n = records.len() as u64;
        if kept.len() == records.len() && end == meta.len() {
            out.kept += n;
            out.kept_bytes += meta.len();
        } else if kept.is_empty() {
            remove(&path, n, meta.len(), dry_run, out);
        } else {
            let mut bytes = cache::MAGIC.to_vec();
            for r in &kept {
                bytes.extend_from_slice(r);
            }
            if !dry_run {
                let new = dir.join(format!("{}.pack", crate::atomic::random_hex()));
                cache::write_exclusive(dir, &new, &bytes)?;
            }
            let size = bytes.len() as u64;
            remove(
                &path,
                n - kept.len() as u64,
                meta.len() - size.min(meta.len()),
                dry_run,
                out,
            );
            out.kept += kept.len() as u64;
            out.kept_bytes += size;
        }
    }
    Ok(())
}

fn stale(meta: &std::fs::Metadata) -> bool {
    meta.modified()
        .ok()
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .is_some_and(|age| age >= STALE_TEMPORARY)
}

fn is_entry_name(name: &str) -> bool {
    name.strip_suffix(".bin").is_some_and(|k| {
        k.len() == 64
            && k.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    })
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
