//! `rlsuite cache prune`: removing what no suite refers to.
//!
//! Each pack (`packs/*.pack`, [`crate::exec::pack`]) is rewritten without its records
//! that no suite refers to, fail their checksum, or repeat a key kept already (packs in
//! name order); a pack left with nothing is removed, a pack still being written (locked
//! by its process) is left alone, and a pack being created is not yet a pack
//! (`<name>.pack.new`, renamed only once locked). Shard marks of other plans, stale
//! temporary files, and entries of the former one-file-per-entry layout go too. Only a
//! folder holding rlsuite's `CACHEDIR.TAG` is pruned ([`cache::is_rlsuite_cache`]), and
//! in it only files named like the cache's own are touched; symlinks are removed, never
//! followed.

use crate::exec::cache;
use crate::exec::pack::{self, RawKey};
use crate::exec::shard;
use crate::exec::status::{MARKS, plan_id};
use crate::suite::plan::Plan;
use std::collections::{HashMap, HashSet};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// Copies of one key read from a pack at most (a forged pack may repeat a key endlessly).
const MAX_COPIES: usize = 4;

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
        // Evaluation stages' entries, whatever they select; adaptive experiments' later
        // batches, whatever their tests decide.
        for k in crate::exec::evaluate::possible_keys(p)
            .into_iter()
            .chain(crate::exec::adaptive::possible_keys(p))
        {
            keep.extend(cache::raw_key(&k));
        }
        marks.insert(plan_id(p));
    }
    let mut out = Pruned::default();
    let rd = match std::fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(e),
    };
    // Only rlsuite's own caches are pruned: a folder without its CACHEDIR.TAG is left
    // alone, whatever its files are named.
    if !cache::is_rlsuite_cache(dir) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} is not an rlsuite cache (no CACHEDIR.TAG of rlsuite's); nothing removed",
                dir.display()
            ),
        ));
    }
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
        if name == pack::PACKS {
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
        // A pack being created (not yet locked): never a candidate; one a killed process
        // left (stale, and holding at most the magic bytes) goes.
        if pack::is_new_pack_name(&name) {
            if meta.is_file() && stale(&meta) && meta.len() <= pack::MAGIC.len() as u64 {
                remove(&path, 0, meta.len(), dry_run, out);
            }
            continue;
        }
        if !pack::is_pack_name(&name) || meta.is_dir() {
            continue;
        }
        // The records of referenced keys, a few copies of each at most.
        let mut copies: HashMap<RawKey, usize> = HashMap::new();
        let mut records = Vec::new();
        let read = pack::read_pack(&path, &mut |r| {
            if keep.contains(&r.0) {
                let c = copies.entry(r.0).or_default();
                if *c < MAX_COPIES {
                    *c += 1;
                    records.push(r);
                }
            }
        });
        let Some((file, end)) = read else {
            // Named like a pack but not one (a symlink, a FIFO, foreign bytes).
            remove(&path, 0, meta.len(), dry_run, out);
            continue;
        };
        // A pack its process is still writing is left alone.
        if matches!(file.try_lock(), Err(std::fs::TryLockError::WouldBlock)) {
            kept_keys.extend(records.iter().map(|r| r.0));
            out.kept += end.records;
            out.kept_bytes += meta.len();
            continue;
        }
        let mut kept = Vec::new();
        for &(key, offset, len, sum) in &records {
            if kept_keys.contains(&key) {
                continue;
            }
            let mut payload = vec![0u8; len as usize];
            if file.read_exact_at(&mut payload, offset).is_err()
                || pack::checksum(&key, &payload) != sum
            {
                continue;
            }
            kept_keys.insert(key);
            kept.push(pack::record_bytes(&key, &sum, &payload));
        }
        let n = end.records;
        if kept.len() as u64 == n && end.end == end.size {
            out.kept += n;
            out.kept_bytes += meta.len();
        } else if kept.is_empty() {
            remove(&path, n, meta.len(), dry_run, out);
        } else {
            let mut bytes = pack::MAGIC.to_vec();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exec::cache::Cache;
    use crate::exec::status::scan;
    use crate::suite::{self, LoadOptions};

    fn plan(reps: u32) -> Plan {
        let text = format!(
            "name: p\nseed: 1\nenvironments: {{w: {{kind: windy_gridworld}}}}\ndefaults: {{environment: w, algorithm: {{kind: q_learning}}, policy: {{kind: epsilon_greedy, epsilon: 0.1}}, timesteps: 10, repetitions: {reps}}}\nexperiments: [{{id: e}}]\n"
        );
        let opts = LoadOptions {
            overrides: Vec::new(),
            allow_large: false,
        };
        suite::load_plan_from_str("p.yaml", &text, &opts).unwrap()
    }

    fn records(dir: &Path) -> Vec<(String, usize)> {
        let mut v: Vec<(String, usize)> = std::fs::read_dir(dir.join(pack::PACKS))
            .unwrap()
            .flatten()
            .filter_map(|e| {
                let (_, r) = pack::open_pack(&e.path())?;
                Some((e.file_name().to_string_lossy().into_owned(), r.len()))
            })
            .collect();
        v.sort();
        v
    }

    #[test]
    fn prune_rewrites_packs_and_leaves_a_pack_being_written_alone() {
        let dir = tempfile::tempdir().unwrap();
        let big = plan(4);
        let small = plan(2);
        let units = shard::units(&big);
        let keys: Vec<&str> = units.iter().map(|u| u.key.as_str()).collect();
        let outcome = |rep: usize| {
            let u = &units[rep];
            crate::exec::executor::run_repetition(big.suite.seed, &u.experiment.id, u.config, u.rep)
        };
        // A finished pack with all four repetitions, twice (a merged copy).
        for _ in 0..2 {
            let c = Cache::new(dir.path());
            for (rep, k) in keys.iter().enumerate() {
                c.put(k, &outcome(rep)).unwrap();
            }
        }
        // A pack still being written (its process holds it): repetition 3 only.
        let running = Cache::new(dir.path());
        running.put(keys[3], &outcome(3)).unwrap();
        assert_eq!(records(dir.path()).len(), 3);
        let dry = prune(dir.path(), &[&small], true).unwrap();
        assert_eq!(records(dir.path()).len(), 3, "a dry run changes nothing");
        let p = prune(dir.path(), &[&small], false).unwrap();
        assert_eq!(p, dry);
        // Kept: repetitions 0 and 1 once, and the locked pack's record; removed: the
        // rest of the first pack and all of the duplicate.
        assert_eq!((p.kept, p.removed), (3, 6), "{p:?}");
        let left = records(dir.path());
        let mut counts: Vec<usize> = left.iter().map(|r| r.1).collect();
        counts.sort();
        assert_eq!(counts, vec![1, 2], "{left:?}");
        let st = scan(&small, &Cache::new(dir.path()), &[]);
        assert!(st.complete());
        // Once its writer is gone, the unreferenced pack goes too.
        drop(running);
        let p = prune(dir.path(), &[&small], false).unwrap();
        assert_eq!((p.kept, p.removed), (2, 1), "{p:?}");
        assert_eq!(records(dir.path()).len(), 1);
    }
}
