//! The per-repetition, content-addressed result cache.
//!
//! Each finished (configuration, repetition) is one *entry* keyed by `k`, the SHA-256 of
//! everything that determines the repetition's numbers: the cache format, the crate
//! version, a fingerprint of the code of `src/run/` and the seed derivation (made by
//! `build.rs`), the seed derivation, the suite seed, the experiment id, the
//! configuration's canonical parameters (the environment, algorithm, policy and budget)
//! and the repetition index. The folder is `<out>/.cache` unless `--cache DIR` names
//! another.
//!
//! ## Packs
//! Entries live in *packs* ([`crate::exec::pack`]), `<dir>/packs/<32 hex>.pack`: a
//! process appends the entries it computes to a pack of its own, created exclusively
//! under a random name (as `<name>.pack.new`, renamed once locked and stamped) and held
//! under an advisory lock while it is written; each entry
//! is one record of one `write`, checksummed, and a record cut short (a full disk, a
//! kill) is the pack's end for every reader (the writer truncates it away and continues
//! in a new pack).
//!
//! So shards on many machines write into one folder without contending for anything
//! (each has its own packs), separate folders merge by copying (`cp -r`, `rsync`: packs
//! have unique names, a merge is a union), and the disk holds the bytes of the entries
//! rather than a file-system block and a directory slot per repetition. A key found in
//! several packs (merged caches, an entry recomputed after it failed its checks) is
//! served by the first copy that passes them. `rlsuite cache prune` rewrites packs
//! without their unreferenced records ([`crate::exec::prune`]).
//!
//! Reading trusts nothing: packs are opened without following symlinks and without
//! blocking, and skipped unless they are regular files starting with [`pack::MAGIC`]; a
//! record's length must lie within the file and within what its configuration's budget
//! allows ([`Limits`]) before anything is read; then the checksum and the payload are
//! checked, and the decoded outcome must fit the budget (the timesteps or episodes it
//! asks for, the Q-table's size). An entry failing any of these is [`Lookup::Invalid`]
//! and recomputed, never trusted ([`crate::exec::limits`]: what the key's configuration can
//! produce). The checksum detects accidents, not forgery (anyone can recompute it): an
//! entry that fits is served, and `--merge --verify-sample` recomputes a random sample
//! ([`crate::exec::status::verify_sample`]). Only the keys a run asks about are indexed
//! ([`Cache::for_keys`]), so a forged pack of many records costs no memory.
//!
//! The cache folder gets a `CACHEDIR.TAG` so backup tools skip it; it is also how
//! rlsuite knows a folder is its cache ([`is_rlsuite_cache`]): none other that holds
//! anything is written into or pruned.
//!
//! The parts: `index.rs` (which records hold each key, and one record read and checked),
//! `writer.rs` (this process's pack, begun and closed), `folder.rs` (the folder, its tag
//! and the small files written into it whole); the key, the lookup and the append here.

mod folder;
mod index;
mod writer;

pub use folder::{TAG_NAME, is_rlsuite_cache, is_temporary_tail};
pub(crate) use folder::{is_temporary, tag, write_exclusive};
use index::{Index, Loc, read_entry};
use writer::{PACK_MAX, Writer};

use crate::exec::codec;
pub use crate::exec::limits::Limits;
use crate::exec::pack::{self, MAX_ENTRY_BYTES, PACKS, RECORD_HEAD, RawKey, checksum};
use crate::run::outcome::Outcome;
use crate::suite::seed::{SEED_DERIVATION, hex};
use sha2::{Digest, Sha256};
use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The cache key of one repetition (64 hex digits).
pub fn key(suite_seed: u64, experiment_id: &str, canonical: &str, rep: u32) -> String {
    let mut h = Sha256::new();
    for part in [
        "rlsuite/cache/v2",
        env!("CARGO_PKG_VERSION"),
        env!("RLSUITE_RUN_CODE"),
        SEED_DERIVATION,
        &suite_seed.to_string(),
        experiment_id,
        canonical,
        &rep.to_string(),
    ] {
        h.update(part.as_bytes());
        h.update(b"\n");
    }
    hex(&h.finalize())
}

/// The result of looking a key up.
#[derive(Debug)]
pub enum Lookup {
    Hit(Box<Outcome>),
    Miss,
    /// An entry exists but cannot be trusted; it will be recomputed.
    Invalid(String),
}

/// A cache folder.
pub struct Cache {
    dir: PathBuf,
    /// The keys to index (all when `None`).
    wanted: Option<HashSet<RawKey>>,
    index: Mutex<Option<Index>>,
    writer: Mutex<Option<Writer>>,
    /// The keys this process has written (units sharing a key, computed at the same time
    /// by two workers, are written once).
    written: Mutex<HashSet<RawKey>>,
}

impl std::fmt::Debug for Cache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cache").field("dir", &self.dir).finish()
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Cache {
    /// The cache in `dir`, indexing every key it holds.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Cache {
            dir: dir.into(),
            wanted: None,
            index: Mutex::new(None),
            writer: Mutex::new(None),
            written: Mutex::new(HashSet::new()),
        }
    }

    /// The cache in `dir`, indexing only `keys` (the keys a run will look up).
    pub fn for_keys<'a>(dir: impl Into<PathBuf>, keys: impl IntoIterator<Item = &'a str>) -> Self {
        Cache {
            wanted: Some(keys.into_iter().filter_map(raw_key).collect()),
            ..Self::new(dir)
        }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The folder of the packs.
    pub fn packs_dir(&self) -> PathBuf {
        self.dir.join(PACKS)
    }

    /// Look an entry up, checking it against `limits`.
    pub fn get(&self, key: &str, limits: &Limits) -> Lookup {
        let Some(raw) = raw_key(key) else {
            return Lookup::Miss;
        };
        let (locs, files) = self.locate(&raw);
        let mut why = None;
        for (loc, path) in locs.iter().zip(&files) {
            match read_entry(path, &raw, loc, limits) {
                Ok(o) => return Lookup::Hit(Box::new(o)),
                Err(w) => {
                    why.get_or_insert_with(|| format!("{} (entry {key}): {w}", path.display()));
                }
            }
        }
        match why {
            Some(w) => Lookup::Invalid(w),
            None => Lookup::Miss,
        }
    }

    /// Store an entry.
    pub fn put(&self, key: &str, outcome: &Outcome) -> std::io::Result<()> {
        self.put_encoded(key, &codec::encode(outcome))
    }

    /// Store an already encoded payload ([`codec::encode`]): one record appended to this
    /// process's pack.
    pub fn put_encoded(&self, key: &str, payload: &[u8]) -> std::io::Result<()> {
        let raw = raw_key(key).ok_or_else(|| std::io::Error::other("malformed cache key"))?;
        let len = u32::try_from(payload.len())
            .ok()
            .filter(|&l| u64::from(l) <= MAX_ENTRY_BYTES)
            .ok_or_else(|| std::io::Error::other("cache entry too large"))?;
        let sum = checksum(&raw, payload);
        let record = pack::record_bytes(&raw, &sum, payload);
        let mut guard = lock(&self.writer);
        if lock(&self.written).contains(&raw) {
            return Ok(());
        }
        if guard.as_ref().is_some_and(|w| w.len >= PACK_MAX) {
            *guard = None;
        }
        if guard.is_none() {
            *guard = Some(self.begin_pack()?);
        }
        let Some(w) = guard.as_mut() else {
            return Err(std::io::Error::other("no pack"));
        };
        let offset = w.len + RECORD_HEAD as u64;
        if let Err(e) = w.file.write_all(&record) {
            // Cut the partial record away (readers stop there anyway) and begin anew.
            let _ = w.file.set_len(w.len);
            *guard = None;
            return Err(e);
        }
        w.len += record.len() as u64;
        lock(&self.written).insert(raw);
        let (path, pack) = (w.path.clone(), w.pack);
        drop(guard);
        // Make the entry visible to this process's later lookups.
        if let Some(ix) = lock(&self.index).as_mut() {
            let pack = pack.unwrap_or_else(|| {
                ix.packs.push(path);
                ix.packs.len() - 1
            });
            if let Some(w) = lock(&self.writer).as_mut()
                && w.pack.is_none()
            {
                w.pack = Some(pack);
            }
            if self.wanted.as_ref().is_none_or(|k| k.contains(&raw)) {
                ix.add(
                    raw,
                    Loc {
                        pack,
                        offset,
                        len,
                        sum,
                    },
                );
            }
        }
        Ok(())
    }
}

/// A key's 32 raw bytes (`None` unless 64 lowercase or uppercase hex digits).
pub fn raw_key(key: &str) -> Option<RawKey> {
    if key.len() != 64 {
        return None;
    }
    let mut raw = [0u8; 32];
    for (i, b) in raw.iter_mut().enumerate() {
        *b = u8::from_str_radix(key.get(2 * i..2 * i + 2)?, 16).ok()?;
    }
    Some(raw)
}

/// The default cache folder of an output folder.
pub fn dir_for(out: &Path) -> PathBuf {
    out.join(".cache")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exec::pack::{MAGIC, RECORD};
    use crate::run::algo::Budget;
    use crate::run::indicator::IndicatorSeries;
    use crate::run::indicator::Per;
    use crate::run::outcome::Recorder;

    fn limits(timesteps: u64, q_len: usize) -> Limits {
        Limits {
            budget: Budget::timesteps(timesteps),
            dp: false,
            max_steps: timesteps,
            q_len,
            q_optional: false,
            indicators: Vec::new(),
            n_states: q_len,
            n_actions: 1,
            max_sweeps: u32::MAX,
            predicts: false,
        }
    }

    fn outcome(steps: u64) -> Outcome {
        let mut rec = Recorder::new();
        for t in 0..steps {
            rec.step(0, 0, if t % 9 == 8 { 35.0 } else { -1.0 });
            if t % 9 == 8 {
                rec.end_episode(true);
            }
        }
        Outcome::Learning(rec.finish(vec![0.5; 4]))
    }

    /// The packs of a cache folder, in name order.
    fn packs(dir: &Path) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join(PACKS))
            .map(|rd| rd.flatten().map(|e| e.path()).collect())
            .unwrap_or_default();
        v.sort();
        v
    }

    #[test]
    fn indicator_series_round_trip_and_must_fit_the_experiment() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let k = key(1, "e", "{}", 0);
        let Outcome::Learning(mut l) = outcome(10) else {
            unreachable!()
        };
        // per step: 10 values; per episode: 2 (one closed, one truncated)
        l.indicators = vec![
            IndicatorSeries {
                runs: vec![0, 3, 7],
            },
            IndicatorSeries { runs: vec![1, 1] },
        ];
        let o = Outcome::Learning(l);
        cache.put(&k, &o).unwrap();
        let mut lim = limits(10, 4);
        lim.indicators = vec![Per::Step, Per::Episode];
        match cache.get(&k, &lim) {
            Lookup::Hit(h) => assert_eq!(*h, o),
            other => panic!("{other:?}"),
        }
        // The same entry read for an experiment with other indicators does not fit.
        lim.indicators = vec![Per::Step];
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(m) if m.contains("indicator")));
        lim.indicators = vec![Per::Episode, Per::Step];
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(m) if m.contains("indicator")));
    }

    #[test]
    fn entries_are_appended_to_one_pack_and_read_back_by_another_process() {
        let dir = tempfile::tempdir().unwrap();
        let lim = limits(10, 4);
        let keys: Vec<String> = (0..5).map(|r| key(1, "e", "{}", r)).collect();
        {
            let cache = Cache::new(dir.path());
            assert!(matches!(cache.get(&keys[0], &lim), Lookup::Miss));
            for k in &keys {
                cache.put(k, &outcome(10)).unwrap();
            }
            // Visible at once to the process that wrote them.
            assert!(matches!(cache.get(&keys[4], &lim), Lookup::Hit(_)));
            // A key written again by the same process (units sharing it) is written once.
            cache.put(&keys[0], &outcome(10)).unwrap();
        }
        let p = packs(dir.path()).remove(0);
        assert_eq!(pack::open_pack(&p).unwrap().1.len(), 5);
        assert!(dir.path().join("CACHEDIR.TAG").is_file());
        assert_eq!(packs(dir.path()).len(), 1, "one pack per process");
        // A later process (here: a new Cache) indexes only the keys it asks for.
        let later = Cache::for_keys(dir.path(), keys[..2].iter().map(String::as_str));
        assert!(matches!(later.get(&keys[1], &lim), Lookup::Hit(o) if *o == outcome(10)));
        assert!(matches!(later.get(&keys[3], &lim), Lookup::Miss));
        // A second writer begins its own pack: no shared file between processes.
        Cache::new(dir.path())
            .put(&key(1, "e", "{}", 9), &outcome(10))
            .unwrap();
        assert_eq!(packs(dir.path()).len(), 2);
    }

    #[test]
    fn corrupt_records_are_invalid_a_cut_pack_ends_early_and_a_good_copy_wins() {
        let dir = tempfile::tempdir().unwrap();
        let lim = limits(10, 4);
        let (k0, k1) = (key(1, "e", "{}", 0), key(1, "e", "{}", 1));
        {
            let cache = Cache::new(dir.path());
            cache.put(&k0, &outcome(10)).unwrap();
            cache.put(&k1, &outcome(10)).unwrap();
        }
        let p = packs(dir.path()).remove(0);
        let good = std::fs::read(&p).unwrap();
        // Flip a payload byte of the first record: the checksum catches it.
        let mut b = good.clone();
        b[MAGIC.len() + RECORD_HEAD + 3] ^= 1;
        std::fs::write(&p, &b).unwrap();
        let cache = Cache::new(dir.path());
        assert!(matches!(cache.get(&k0, &lim), Lookup::Invalid(m) if m.contains("checksum")));
        assert!(matches!(cache.get(&k1, &lim), Lookup::Hit(_)));
        // Recomputed: the new copy, in this process's pack, is served from now on.
        cache.put(&k0, &outcome(10)).unwrap();
        assert!(matches!(cache.get(&k0, &lim), Lookup::Hit(_)));
        drop(cache);
        assert!(matches!(
            Cache::new(dir.path()).get(&k0, &lim),
            Lookup::Hit(_)
        ));
        // A pack cut inside its second record: the first still reads, the second is missing.
        std::fs::write(&p, &good[..good.len() - 5]).unwrap();
        let cache = Cache::for_keys(dir.path(), [k1.as_str()]);
        assert!(matches!(cache.get(&k1, &lim), Lookup::Miss));
        // A record whose key was altered belongs to another key.
        let mut b = good.clone();
        b[MAGIC.len() + 4] ^= 0x10;
        std::fs::write(&p, &b).unwrap();
        let mut raw = raw_key(&k0).unwrap();
        raw[0] ^= 0x10;
        let forged = hex(&raw);
        assert!(
            matches!(Cache::new(dir.path()).get(&forged, &lim), Lookup::Invalid(m) if m.contains("checksum"))
        );
        // Foreign bytes under a pack's name, and an old-format entry, are not packs.
        std::fs::write(&p, b"rlsc-v2\ngarbage").unwrap();
        assert!(matches!(
            Cache::new(dir.path()).get(&k1, &lim),
            Lookup::Miss
        ));
    }

    #[test]
    fn an_entry_that_does_not_fit_its_budget_is_recomputed_though_its_checksum_matches() {
        let dir = tempfile::tempdir().unwrap();
        let k = key(1, "e", "{}", 0);
        // A well-formed entry with 9 timesteps where the budget asks for 10.
        Cache::new(dir.path()).put(&k, &outcome(9)).unwrap();
        let cache = Cache::new(dir.path());
        assert!(
            matches!(cache.get(&k, &limits(10, 4)), Lookup::Invalid(m) if m.contains("do not fit the budget"))
        );
        // An episode budget: the number of episodes must match (outcome(9) has one
        // terminated episode of 9 steps).
        let mut lim = limits(10, 4);
        lim.budget = Budget::episodes(1);
        lim.max_steps = 1000;
        assert!(matches!(cache.get(&k, &lim), Lookup::Hit(_)));
        lim.budget = Budget::episodes(3);
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(_)));
        // The right length but a Q-table of the wrong size.
        let k2 = key(1, "e", "{}", 1);
        cache.put(&k2, &outcome(10)).unwrap();
        assert!(
            matches!(cache.get(&k2, &limits(10, 5)), Lookup::Invalid(m) if m.contains("Q-table"))
        );
    }

    #[test]
    fn non_regular_and_oversized_records_are_ignored_unread() {
        let dir = tempfile::tempdir().unwrap();
        let lim = limits(10, 4);
        let k = key(1, "e", "{}", 0);
        Cache::new(dir.path()).put(&k, &outcome(10)).unwrap();
        let p = packs(dir.path()).remove(0);
        // A symlink to a valid pack elsewhere is not followed.
        let elsewhere = dir.path().join("elsewhere");
        std::fs::rename(&p, &elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, &p).unwrap();
        assert!(matches!(Cache::new(dir.path()).get(&k, &lim), Lookup::Miss));
        std::fs::remove_file(&p).unwrap();
        // A FIFO neither blocks nor is read.
        let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let t = std::time::Instant::now();
        assert!(matches!(Cache::new(dir.path()).get(&k, &lim), Lookup::Miss));
        std::fs::remove_file(&p).unwrap();
        // A folder.
        std::fs::create_dir(&p).unwrap();
        assert!(matches!(Cache::new(dir.path()).get(&k, &lim), Lookup::Miss));
        std::fs::remove_dir(&p).unwrap();
        // A record claiming far more bytes than the budget allows, in a sparse pack that
        // holds them: refused from its length, unread.
        let mut head = MAGIC.to_vec();
        let raw = raw_key(&k).unwrap();
        head.extend_from_slice(RECORD);
        head.extend_from_slice(&raw);
        head.extend_from_slice(&(1u32 << 30).to_le_bytes());
        head.extend_from_slice(&[0u8; 16]);
        std::fs::write(&p, &head).unwrap();
        std::fs::OpenOptions::new()
            .write(true)
            .open(&p)
            .unwrap()
            .set_len(head.len() as u64 + (1 << 30))
            .unwrap();
        assert!(
            matches!(Cache::new(dir.path()).get(&k, &lim), Lookup::Invalid(m) if m.contains("ignored unread"))
        );
        assert!(t.elapsed() < std::time::Duration::from_secs(2));
        // A length beyond the end of the pack: the pack ends before it.
        head.truncate(MAGIC.len() + RECORD_HEAD);
        std::fs::write(&p, &head).unwrap();
        assert!(matches!(Cache::new(dir.path()).get(&k, &lim), Lookup::Miss));
    }

    #[test]
    fn writing_refuses_a_symlinked_packs_folder() {
        let dir = tempfile::tempdir().unwrap();
        let outside = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path().join("c"));
        let k = key(1, "e", "{}", 0);
        std::fs::create_dir_all(dir.path().join("c")).unwrap();
        std::os::unix::fs::symlink(outside.path(), dir.path().join("c").join(PACKS)).unwrap();
        assert!(cache.put(&k, &outcome(10)).is_err());
        assert_eq!(std::fs::read_dir(outside.path()).unwrap().count(), 0);
        // Nor is it read.
        std::fs::write(
            outside.path().join(format!("{}.pack", "a".repeat(32))),
            MAGIC,
        )
        .unwrap();
        assert!(matches!(cache.get(&k, &limits(10, 4)), Lookup::Miss));
    }

    #[test]
    fn a_cache_of_more_packs_than_open_files_allowed_is_read_whole() {
        // Packs are opened per lookup, not held open: 1100 packs (the usual soft limit
        // of open files is 1024) all serve their entries.
        let dir = tempfile::tempdir().unwrap();
        let keys: Vec<String> = (0..1100).map(|r| key(1, "e", "{}", r)).collect();
        for k in &keys {
            Cache::new(dir.path()).put(k, &outcome(10)).unwrap();
        }
        assert_eq!(packs(dir.path()).len(), keys.len());
        let cache = Cache::for_keys(dir.path(), keys.iter().map(String::as_str));
        let lim = limits(10, 4);
        assert!(
            keys.iter()
                .all(|k| matches!(cache.get(k, &lim), Lookup::Hit(_)))
        );
    }

    #[test]
    fn keys_depend_on_every_part() {
        let k = key(1, "e", "{}", 0);
        assert_ne!(k, key(2, "e", "{}", 0));
        assert_ne!(k, key(1, "f", "{}", 0));
        assert_ne!(k, key(1, "e", "{\"a\":1}", 0));
        assert_ne!(k, key(1, "e", "{}", 1));
        assert_eq!(k.len(), 64);
        assert!(raw_key(&k).is_some());
    }
}
