//! The per-repetition result cache.
//!
//! Each finished (configuration, repetition) is stored under the output folder as
//! `.cache/<k[0..2]>/<k>.bin`, where `k` is the hex SHA-256 of everything that determines
//! the repetition's numbers: the cache format, the crate version, a fingerprint of the
//! code of `src/run/` and the seed derivation (made by `build.rs`), the seed derivation,
//! the suite seed, the experiment id, the configuration's canonical parameters (the
//! environment, algorithm, policy and budget) and the repetition index.
//!
//! An entry is `MAGIC`, the key (64 hex bytes), the SHA-256 of the payload (32 bytes) and
//! the payload: for a learning repetition a compact little-endian binary encoding (the
//! reward runs, the episodes, the final Q-table, then the indicator series if there are
//! any: a few kilobytes), for anything else (Q-value iteration) JSON. On read, the magic, the key and the checksum are
//! checked and the payload parsed; an entry failing any of these (corrupt, truncated,
//! foreign) is reported as [`Lookup::Invalid`] and recomputed, never trusted. Entries are
//! written atomically ([`crate::atomic`]).

use crate::run::indicator::IndicatorSeries;
use crate::run::outcome::{EpisodeRecord, LearningOutcome, Outcome, RewardRuns};
use crate::suite::seed::{SEED_DERIVATION, hex};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 16] = b"rlsuite-cache-1\n";

/// The cache key of one repetition.
pub fn key(suite_seed: u64, experiment_id: &str, canonical: &str, rep: u32) -> String {
    let mut h = Sha256::new();
    for part in [
        "rlsuite/cache/v1",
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
    /// An entry exists but cannot be trusted; it will be overwritten.
    Invalid(String),
}

/// A cache folder.
#[derive(Clone, Debug)]
pub struct Cache {
    dir: PathBuf,
}

impl Cache {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Cache { dir: dir.into() }
    }

    pub fn path_of(&self, key: &str) -> PathBuf {
        self.dir.join(&key[..2]).join(format!("{key}.bin"))
    }

    pub fn get(&self, key: &str) -> Lookup {
        let path = self.path_of(key);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Lookup::Miss,
            Err(e) => return Lookup::Invalid(format!("{}: {e}", path.display())),
        };
        match decode(&bytes, key) {
            Ok(o) => Lookup::Hit(Box::new(o)),
            Err(why) => Lookup::Invalid(format!("{}: {why}", path.display())),
        }
    }

    pub fn put(&self, key: &str, outcome: &Outcome) -> std::io::Result<()> {
        let path = self.path_of(key);
        let dir = path.parent().expect("cache entries live in a subfolder");
        std::fs::create_dir_all(dir)?;
        let payload = encode(outcome)?;
        let mut bytes = Vec::with_capacity(payload.len() + 112);
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(key.as_bytes());
        bytes.extend_from_slice(&Sha256::digest(&payload));
        bytes.extend_from_slice(&payload);
        crate::atomic::write(&path, &bytes, false)
    }
}

fn decode(bytes: &[u8], key: &str) -> Result<Outcome, String> {
    let head = MAGIC.len() + 64 + 32;
    if bytes.len() < head || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an rlsuite cache entry of this format".into());
    }
    if &bytes[MAGIC.len()..MAGIC.len() + 64] != key.as_bytes() {
        return Err("the entry belongs to another key".into());
    }
    let sum = &bytes[MAGIC.len() + 64..head];
    let payload = &bytes[head..];
    if Sha256::digest(payload).as_slice() != sum {
        return Err("checksum mismatch (corrupt or truncated)".into());
    }
    decode_payload(payload).ok_or_else(|| "unreadable payload".to_string())
}

fn encode(outcome: &Outcome) -> std::io::Result<Vec<u8>> {
    let Outcome::Learning(l) = outcome else {
        let mut out = vec![b'J'];
        out.extend(serde_json::to_vec(outcome).map_err(std::io::Error::other)?);
        return Ok(out);
    };
    let mut out =
        Vec::with_capacity(16 + l.rewards.0.len() * 16 + l.episodes.len() * 17 + l.q.len() * 8);
    out.push(b'L');
    out.extend((l.rewards.0.len() as u64).to_le_bytes());
    for &(r, n) in &l.rewards.0 {
        out.extend(r.to_bits().to_le_bytes());
        out.extend(n.to_le_bytes());
    }
    out.extend((l.episodes.len() as u64).to_le_bytes());
    for e in &l.episodes {
        out.extend(e.end.to_le_bytes());
        out.extend(e.length.to_le_bytes());
        out.extend(e.ret.to_bits().to_le_bytes());
        out.push(u8::from(e.terminated));
    }
    out.extend((l.q.len() as u64).to_le_bytes());
    for q in &l.q {
        out.extend(q.to_bits().to_le_bytes());
    }
    if !l.indicators.is_empty() {
        out.extend((l.indicators.len() as u64).to_le_bytes());
        for s in &l.indicators {
            out.extend((s.runs.len() as u64).to_le_bytes());
            for n in &s.runs {
                out.extend(n.to_le_bytes());
            }
        }
    }
    Ok(out)
}

/// A cursor over a payload; every read checks the length.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn u64(&mut self) -> Option<u64> {
        let (head, rest) = self.0.split_first_chunk::<8>()?;
        self.0 = rest;
        Some(u64::from_le_bytes(*head))
    }
    fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }
    fn u8(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }
    /// A count of items of `size` bytes each that must fit in what is left.
    fn count(&mut self, size: usize) -> Option<usize> {
        let n = usize::try_from(self.u64()?).ok()?;
        (n.checked_mul(size)? <= self.0.len()).then_some(n)
    }
}

fn decode_payload(payload: &[u8]) -> Option<Outcome> {
    let (&tag, rest) = payload.split_first()?;
    match tag {
        b'J' => serde_json::from_slice(rest).ok(),
        b'L' => {
            let mut r = Reader(rest);
            let n = r.count(16)?;
            let mut runs = Vec::with_capacity(n);
            for _ in 0..n {
                runs.push((r.f64()?, r.u64()?));
            }
            let n = r.count(25)?;
            let mut episodes = Vec::with_capacity(n);
            for _ in 0..n {
                let end = r.u64()?;
                let length = r.u64()?;
                let ret = r.f64()?;
                let terminated = match r.u8()? {
                    0 => false,
                    1 => true,
                    _ => return None,
                };
                episodes.push(EpisodeRecord {
                    end,
                    ret,
                    length,
                    terminated,
                });
            }
            let n = r.count(8)?;
            let mut q = Vec::with_capacity(n);
            for _ in 0..n {
                q.push(r.f64()?);
            }
            let mut indicators = Vec::new();
            if !r.0.is_empty() {
                let k = r.count(8)?;
                for _ in 0..k {
                    let n = r.count(8)?;
                    let mut runs = Vec::with_capacity(n);
                    for _ in 0..n {
                        runs.push(r.u64()?);
                    }
                    indicators.push(IndicatorSeries { runs });
                }
            }
            if !r.0.is_empty() {
                return None;
            }
            Some(Outcome::Learning(LearningOutcome {
                rewards: RewardRuns(runs),
                episodes,
                q,
                indicators,
            }))
        }
        _ => None,
    }
}

/// The default cache folder of an output folder.
pub fn dir_for(out: &Path) -> PathBuf {
    out.join(".cache")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::outcome::{LearningOutcome, RewardRuns};

    fn outcome() -> Outcome {
        Outcome::Learning(LearningOutcome {
            rewards: RewardRuns(vec![(-1.0, 9), (35.0, 1)]),
            episodes: vec![],
            q: vec![0.5; 4],
            indicators: Vec::new(),
        })
    }

    #[test]
    fn indicator_series_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let k = key(1, "e", "{}", 0);
        let Outcome::Learning(mut l) = outcome() else {
            unreachable!()
        };
        l.indicators = vec![
            IndicatorSeries {
                runs: vec![0, 3, 2],
            },
            IndicatorSeries { runs: vec![5] },
        ];
        let o = Outcome::Learning(l);
        cache.put(&k, &o).unwrap();
        match cache.get(&k) {
            Lookup::Hit(h) => assert_eq!(*h, o),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn round_trips_and_rejects_corruption_and_foreign_entries() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let k = key(1, "e", "{}", 0);
        assert!(matches!(cache.get(&k), Lookup::Miss));
        cache.put(&k, &outcome()).unwrap();
        match cache.get(&k) {
            Lookup::Hit(o) => assert_eq!(*o, outcome()),
            other => panic!("{other:?}"),
        }
        // Flip one payload byte: the checksum catches it.
        let p = cache.path_of(&k);
        let mut b = std::fs::read(&p).unwrap();
        let last = b.len() - 2;
        b[last] ^= 1;
        std::fs::write(&p, &b).unwrap();
        assert!(matches!(cache.get(&k), Lookup::Invalid(_)));
        // An entry copied from another key is foreign.
        let k2 = key(1, "e", "{}", 1);
        cache.put(&k2, &outcome()).unwrap();
        std::fs::copy(cache.path_of(&k2), &p).unwrap();
        assert!(matches!(cache.get(&k), Lookup::Invalid(m) if m.contains("another key")));
        // Truncated.
        std::fs::write(&p, b"rlsuite").unwrap();
        assert!(matches!(cache.get(&k), Lookup::Invalid(_)));
    }

    #[test]
    fn keys_depend_on_every_part() {
        let k = key(1, "e", "{}", 0);
        assert_ne!(k, key(2, "e", "{}", 0));
        assert_ne!(k, key(1, "f", "{}", 0));
        assert_ne!(k, key(1, "e", "{\"a\":1}", 0));
        assert_ne!(k, key(1, "e", "{}", 1));
        assert_eq!(k.len(), 64);
    }
}
