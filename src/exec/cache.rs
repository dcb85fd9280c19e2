//! The per-repetition, content-addressed result cache.
//!
//! Each finished (configuration, repetition) is one file `<dir>/<k[0..2]>/<k>.bin`, where
//! `k` is the hex SHA-256 of everything that determines the repetition's numbers: the
//! cache format, the crate version, a fingerprint of the code of `src/run/` and the seed
//! derivation (made by `build.rs`), the seed derivation, the suite seed, the experiment
//! id, the configuration's canonical parameters (the environment, algorithm, policy and
//! budget) and the repetition index. The folder is `<out>/.cache` unless `--cache DIR`
//! names another; since entries are files named by their key, shards on many machines
//! can write into one folder, and separate folders merge by copying (a union).
//!
//! An entry is [`MAGIC`] (8 bytes), the key (32 raw bytes), the SHA-256 of the payload
//! (32 bytes) and the payload, encoded compactly by [`crate::exec::codec`] (a 50 000-step
//! gridworld repetition takes about 3 KB), with the experiment's indicator series if it
//! records any. The indicators are part of the key ([`crate::exec::shard::units`]): they
//! change what is recorded, not the numbers.
//!
//! Reading trusts nothing: the entry is opened without following symlinks and without
//! blocking, and ignored unless it is a regular file no larger than its configuration's
//! budget allows ([`Limits`]), checked on the open handle before anything is read; then
//! the magic, the key, the checksum and the payload are checked, and the decoded outcome
//! must fit the budget (the timesteps or episodes it asks for, the Q-table's size). An
//! entry failing any of these is [`Lookup::Invalid`] and recomputed, never trusted.
//!
//! Writing is atomic: the entry goes to a temporary file with an unpredictable name,
//! created exclusively without following symlinks, then renamed into place; the cache
//! folder gets a `CACHEDIR.TAG` so backup tools skip it.

use crate::exec::codec;
use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::{EnvSpec, EnvVisitor, Environment};
use crate::run::indicator::{IndicatorSpec, Per};
use crate::run::outcome::Outcome;
use crate::suite::plan::RunConfig;
use crate::suite::seed::{SEED_DERIVATION, hex};
use sha2::{Digest, Sha256};
use std::io::{Read, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The first bytes of every entry of this format.
pub const MAGIC: &[u8; 8] = b"rlsc-v2\n";
const HEAD: usize = MAGIC.len() + 32 + 32;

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

/// What a configuration's entries may hold, from its budget and environment.
#[derive(Clone, Debug)]
pub struct Limits {
    budget: Budget,
    dp: bool,
    /// The most timesteps a repetition can take.
    max_steps: u64,
    /// The Q-table's exact length (states x actions).
    q_len: usize,
    /// Whether the Q-table may be empty (an external agent need not report one).
    q_optional: bool,
    /// The experiment's indicators: how each series is counted.
    indicators: Vec<Per>,
}

/// Entries are never larger than this, whatever the budget says.
const MAX_ENTRY_BYTES: u64 = 1 << 30;

impl Limits {
    pub fn for_config(c: &RunConfig) -> Self {
        let b = &c.budget;
        let by_episodes = match (b.episodes, b.max_episode_length) {
            (Some(e), Some(l)) => e.saturating_mul(l),
            _ => u64::MAX,
        };
        Limits {
            budget: *b,
            dp: matches!(c.algorithm, AlgorithmSpec::QValueIteration(_)),
            max_steps: b.timesteps.unwrap_or(u64::MAX).min(by_episodes),
            q_len: table_len(&c.environment),
            q_optional: c.algorithm.external().is_some(),
            indicators: Vec::new(),
        }
    }

    /// The limits of a configuration of an experiment recording `indicators`.
    pub fn for_unit(c: &RunConfig, indicators: &[IndicatorSpec]) -> Self {
        Limits {
            indicators: indicators.iter().map(|i| i.per).collect(),
            ..Self::for_config(c)
        }
    }

    /// The largest entry an honest repetition of this configuration can produce.
    pub fn max_bytes(&self) -> u64 {
        let q = self.q_len as u64;
        let body = if self.dp {
            // JSON of a few Q-tables, greedy actions and scalars.
            (1u64 << 20).saturating_add(q.saturating_mul(1024))
        } else {
            // At most a run and an episode per step (about 60 bytes in the worst form),
            // and a run per step of each indicator (a varint each).
            let per_step = 60u64.saturating_add(10u64.saturating_mul(self.indicators.len() as u64));
            self.max_steps
                .saturating_mul(per_step)
                .saturating_add(q.saturating_mul(9))
                .saturating_add(4096)
        };
        (HEAD as u64).saturating_add(body).min(MAX_ENTRY_BYTES)
    }

    /// Why a decoded outcome does not fit the budget, if it does not.
    fn misfit(&self, o: &Outcome) -> Option<String> {
        match o {
            Outcome::Dp(d) if self.dp => (d.q.len() != self.q_len)
                .then(|| format!("a Q-table of {} values, expected {}", d.q.len(), self.q_len)),
            Outcome::Learning(l) if !self.dp => {
                let (t, e) = (l.rewards.len(), l.episodes.len() as u64);
                let b = &self.budget;
                let ok = match (b.timesteps, b.episodes) {
                    (Some(bt), None) => t == bt,
                    (None, Some(be)) => e == be && t <= self.max_steps,
                    (Some(bt), Some(be)) => t <= bt && e <= be && (t == bt || e == be),
                    (None, None) => false,
                };
                if !ok {
                    Some(format!(
                        "{t} timesteps and {e} episodes do not fit the budget"
                    ))
                } else if l.q.len() != self.q_len && !(self.q_optional && l.q.is_empty()) {
                    Some(format!(
                        "a Q-table of {} values, expected {}",
                        l.q.len(),
                        self.q_len
                    ))
                } else if l.indicators.len() != self.indicators.len() {
                    Some(format!(
                        "{} indicator series, expected {}",
                        l.indicators.len(),
                        self.indicators.len()
                    ))
                } else if let Some((i, s)) = l
                    .indicators
                    .iter()
                    .zip(&self.indicators)
                    .map(|(s, per)| (s.len(), if *per == Per::Step { t } else { e }))
                    .enumerate()
                    .find(|(_, (n, want))| n != want)
                {
                    Some(format!(
                        "indicator series {} has {} values, expected {}",
                        i + 1,
                        s.0,
                        s.1
                    ))
                } else {
                    None
                }
            }
            _ => Some("the entry is of another kind of algorithm".into()),
        }
    }
}

/// States x actions of an environment.
fn table_len(env: &EnvSpec) -> usize {
    struct Size;
    impl EnvVisitor for Size {
        type Output = usize;
        fn visit<E: Environment>(self, env: &E) -> usize {
            env.n_states().saturating_mul(env.n_actions())
        }
    }
    env.visit(Size)
}

/// The result of looking a key up.
#[derive(Debug)]
pub enum Lookup {
    Hit(Box<Outcome>),
    Miss,
    /// An entry exists but cannot be trusted; it will be overwritten.
    Invalid(String),
}

/// A cache folder.
#[derive(Clone, Debug)]
pub struct Cache {
    dir: PathBuf,
    /// Folders already checked to be real folders: the 256 subfolders, then the root.
    checked: Arc<[AtomicBool; 257]>,
}

impl Cache {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Cache {
            dir: dir.into(),
            checked: Arc::new(std::array::from_fn(|_| AtomicBool::new(false))),
        }
    }

    /// Make sure `dir` (slot `i` of `checked`) is a real folder, once per process.
    fn ensure(&self, i: usize, dir: &Path) -> std::io::Result<()> {
        if self.checked[i].load(Ordering::Relaxed) {
            return Ok(());
        }
        real_dir(dir)?;
        if i == 256 {
            tag(dir);
        }
        self.checked[i].store(true, Ordering::Relaxed);
        Ok(())
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn path_of(&self, key: &str) -> PathBuf {
        self.dir.join(&key[..2]).join(format!("{key}.bin"))
    }

    /// Look an entry up, checking it against `limits`.
    pub fn get(&self, key: &str, limits: &Limits) -> Lookup {
        let path = self.path_of(key);
        let bytes = match read_bounded(&path, limits.max_bytes()) {
            Ok(Some(b)) => b,
            Ok(None) => return Lookup::Miss,
            Err(why) => return Lookup::Invalid(format!("{}: {why}", path.display())),
        };
        match decode(&bytes, key, limits) {
            Ok(o) => Lookup::Hit(Box::new(o)),
            Err(why) => Lookup::Invalid(format!("{}: {why}", path.display())),
        }
    }

    /// Store an entry atomically.
    pub fn put(&self, key: &str, outcome: &Outcome) -> std::io::Result<()> {
        self.put_encoded(key, &codec::encode(outcome))
    }

    /// Store an already encoded payload ([`codec::encode`]) atomically.
    pub fn put_encoded(&self, key: &str, payload: &[u8]) -> std::io::Result<()> {
        let raw = raw_key(key).ok_or_else(|| std::io::Error::other("malformed cache key"))?;
        let mut bytes = Vec::with_capacity(payload.len() + HEAD);
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&raw);
        bytes.extend_from_slice(&Sha256::digest(payload));
        bytes.extend_from_slice(payload);
        let path = self.path_of(key);
        let sub = self.dir.join(&key[..2]);
        self.ensure(256, &self.dir)?;
        self.ensure(usize::from(raw[0]), &sub)?;
        write_exclusive(&sub, &path, &bytes)
    }
}

/// Create `dir` if needed and refuse it unless it is a real folder (not a symlink).
fn real_dir(dir: &Path) -> std::io::Result<()> {
    match std::fs::create_dir(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            if std::fs::symlink_metadata(dir)?.is_dir() {
                Ok(())
            } else {
                Err(std::io::Error::other(format!(
                    "{} is not a folder (a symlink or a file); refusing to write through it",
                    dir.display()
                )))
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(dir)?;
            real_dir(dir)
        }
        Err(e) => Err(e),
    }
}

/// Mark the folder as a cache (<https://bford.info/cachedir/>), once.
fn tag(dir: &Path) {
    let p = dir.join("CACHEDIR.TAG");
    if std::fs::symlink_metadata(&p).is_err() {
        let _ = write_exclusive(
            dir,
            &p,
            b"Signature: 8a477f597d28d172789f06886806bc55\n# rlsuite's result cache: entries are recomputed when missing.\n",
        );
    }
}

/// Write `bytes` to a fresh, exclusively created temporary file of `dir` with an
/// unpredictable name, then rename it to `path`.
pub(crate) fn write_exclusive(dir: &Path, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp-{}", crate::atomic::random_hex()));
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&tmp)?;
        f.write_all(bytes)?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Whether a file name is one of the temporary files [`write_exclusive`] makes.
pub(crate) fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp-")
}

/// Read a regular file of at most `max` bytes without following a symlink or blocking on
/// a FIFO; `Ok(None)` when there is none. Metadata is checked on the open handle first.
fn read_bounded(path: &Path, max: u64) -> Result<Option<Vec<u8>>, String> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path);
    let mut file = match file {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => return Err("a symlink, ignored".into()),
        Err(e) => return Err(e.to_string()),
    };
    let meta = file.metadata().map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file, ignored".into());
    }
    if meta.len() > max {
        return Err(format!(
            "{} bytes, more than this configuration's entries can take ({max}); ignored unread",
            meta.len()
        ));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // Never more than `max` (the file may grow after the check).
    Read::by_ref(&mut file)
        .take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > max {
        return Err("grew past its limit while being read; ignored".into());
    }
    Ok(Some(bytes))
}

fn raw_key(key: &str) -> Option<[u8; 32]> {
    if key.len() != 64 {
        return None;
    }
    let mut raw = [0u8; 32];
    for (i, b) in raw.iter_mut().enumerate() {
        *b = u8::from_str_radix(key.get(2 * i..2 * i + 2)?, 16).ok()?;
    }
    Some(raw)
}

fn decode(bytes: &[u8], key: &str, limits: &Limits) -> Result<Outcome, String> {
    if bytes.len() < HEAD || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an rlsuite cache entry of this format".into());
    }
    if raw_key(key).as_ref().map(|k| &k[..]) != Some(&bytes[MAGIC.len()..MAGIC.len() + 32]) {
        return Err("the entry belongs to another key".into());
    }
    let sum = &bytes[MAGIC.len() + 32..HEAD];
    let payload = &bytes[HEAD..];
    if Sha256::digest(payload).as_slice() != sum {
        return Err("checksum mismatch (corrupt or truncated)".into());
    }
    let o = codec::decode(payload, limits.max_steps, limits.q_len)
        .ok_or_else(|| "unreadable payload".to_string())?;
    match limits.misfit(&o) {
        Some(why) => Err(format!("{why}; recomputed")),
        None => Ok(o),
    }
}

/// The default cache folder of an output folder.
pub fn dir_for(out: &Path) -> PathBuf {
    out.join(".cache")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::indicator::IndicatorSeries;
    use crate::run::outcome::Recorder;

    fn limits(timesteps: u64, q_len: usize) -> Limits {
        Limits {
            budget: Budget::timesteps(timesteps),
            dp: false,
            max_steps: timesteps,
            q_len,
            q_optional: false,
            indicators: Vec::new(),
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
    fn round_trips_and_rejects_corruption_and_foreign_entries() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let lim = limits(10, 4);
        let k = key(1, "e", "{}", 0);
        assert!(matches!(cache.get(&k, &lim), Lookup::Miss));
        cache.put(&k, &outcome(10)).unwrap();
        match cache.get(&k, &lim) {
            Lookup::Hit(o) => assert_eq!(*o, outcome(10)),
            other => panic!("{other:?}"),
        }
        assert!(dir.path().join("CACHEDIR.TAG").is_file());
        // Flip one payload byte: the checksum catches it.
        let p = cache.path_of(&k);
        let mut b = std::fs::read(&p).unwrap();
        let last = b.len() - 2;
        b[last] ^= 1;
        std::fs::write(&p, &b).unwrap();
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(m) if m.contains("checksum")));
        // An entry copied from another key is foreign.
        let k2 = key(1, "e", "{}", 1);
        cache.put(&k2, &outcome(10)).unwrap();
        std::fs::copy(cache.path_of(&k2), &p).unwrap();
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(m) if m.contains("another key")));
        // Truncated.
        std::fs::write(&p, b"rlsuite").unwrap();
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(_)));
        // No temporary file is left behind.
        let leftovers = std::fs::read_dir(p.parent().unwrap())
            .unwrap()
            .filter(|e| is_temporary(&e.as_ref().unwrap().file_name().to_string_lossy()))
            .count();
        assert_eq!(leftovers, 0);
    }

    #[test]
    fn an_entry_that_does_not_fit_its_budget_is_recomputed_though_its_checksum_matches() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let k = key(1, "e", "{}", 0);
        // A well-formed entry with 9 timesteps where the budget asks for 10.
        cache.put(&k, &outcome(9)).unwrap();
        assert!(
            matches!(cache.get(&k, &limits(10, 4)), Lookup::Invalid(m) if m.contains("do not fit the budget"))
        );
        // The right length but a Q-table of the wrong size.
        cache.put(&k, &outcome(10)).unwrap();
        assert!(
            matches!(cache.get(&k, &limits(10, 5)), Lookup::Invalid(m) if m.contains("Q-table"))
        );
        // An episode budget: the number of episodes must match (outcome(10) has a
        // terminated episode of 9 steps and a truncated one of 1).
        let mut lim = limits(10, 4);
        lim.budget = Budget::episodes(3);
        lim.max_steps = 1000;
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(_)));
        lim.budget = Budget::episodes(1);
        cache.put(&k, &outcome(9)).unwrap();
        assert!(matches!(cache.get(&k, &lim), Lookup::Hit(_)));
    }

    #[test]
    fn non_regular_and_oversized_entries_are_ignored_unread() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let lim = limits(10, 4);
        let k = key(1, "e", "{}", 0);
        let p = cache.path_of(&k);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        // A symlink to a valid entry elsewhere is not followed.
        let elsewhere = dir.path().join("elsewhere.bin");
        cache.put(&k, &outcome(10)).unwrap();
        std::fs::rename(&p, &elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, &p).unwrap();
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(m) if m.contains("symlink")));
        std::fs::remove_file(&p).unwrap();
        // A FIFO neither blocks nor is read.
        let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert!(
            matches!(cache.get(&k, &lim), Lookup::Invalid(m) if m.contains("not a regular file"))
        );
        std::fs::remove_file(&p).unwrap();
        // A folder.
        std::fs::create_dir(&p).unwrap();
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(_)));
        std::fs::remove_dir(&p).unwrap();
        // A sparse file far larger than the budget allows: refused from its metadata.
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(50 << 30).unwrap();
        let t = std::time::Instant::now();
        assert!(matches!(cache.get(&k, &lim), Lookup::Invalid(m) if m.contains("ignored unread")));
        assert!(t.elapsed() < std::time::Duration::from_secs(1));
        // put replaces whatever is there (the sparse file) atomically.
        cache.put(&k, &outcome(10)).unwrap();
        assert!(matches!(cache.get(&k, &lim), Lookup::Hit(_)));
    }

    #[test]
    fn writing_refuses_a_symlinked_subfolder() {
        let dir = tempfile::tempdir().unwrap();
        let outside = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path().join("c"));
        let k = key(1, "e", "{}", 0);
        std::fs::create_dir_all(dir.path().join("c")).unwrap();
        std::os::unix::fs::symlink(outside.path(), dir.path().join("c").join(&k[..2])).unwrap();
        assert!(cache.put(&k, &outcome(10)).is_err());
        assert_eq!(std::fs::read_dir(outside.path()).unwrap().count(), 0);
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
