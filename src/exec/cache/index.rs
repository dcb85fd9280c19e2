//! The index of a cache's packs (which records hold each key a run asks about, built on
//! the first lookup) and one record read back and checked before it is trusted.

use super::{Cache, Limits, lock};
use crate::exec::codec;
use crate::exec::pack::{self, RawKey, checksum};
use crate::run::outcome::Outcome;
use std::collections::HashMap;
use std::os::unix::fs::{FileExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// Copies of one key indexed at most (a forged cache may repeat a key endlessly).
const MAX_COPIES: usize = 4;

/// Where a record's payload lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Loc {
    pub(super) pack: usize,
    pub(super) offset: u64,
    pub(super) len: u32,
    pub(super) sum: [u8; 16],
}

/// The records of the packs, by key.
#[derive(Default)]
pub(super) struct Index {
    /// Pack paths, opened for each lookup (a cache of many packs would otherwise hold a
    /// descriptor per pack).
    pub(super) packs: Vec<PathBuf>,
    map: HashMap<RawKey, Vec<Loc>>,
}

impl Index {
    pub(super) fn add(&mut self, key: RawKey, loc: Loc) {
        let copies = self.map.entry(key).or_default();
        if copies.len() < MAX_COPIES && !copies.contains(&loc) {
            copies.push(loc);
        }
    }
}

impl Cache {
    /// The copies of `key` in the packs, building the index on first use.
    pub(super) fn locate(&self, key: &RawKey) -> (Vec<Loc>, Vec<PathBuf>) {
        let mut index = lock(&self.index);
        let index = index.get_or_insert_with(|| {
            let mut ix = Index::default();
            for path in pack::pack_paths(&self.packs_dir()) {
                let pack = ix.packs.len();
                let mut any = false;
                let read = pack::read_pack(&path, &mut |(key, offset, len, sum)| {
                    if self.wanted.as_ref().is_none_or(|w| w.contains(&key)) {
                        ix.add(
                            key,
                            Loc {
                                pack,
                                offset,
                                len,
                                sum,
                            },
                        );
                        any = true;
                    }
                });
                if read.is_some() && any {
                    ix.packs.push(path);
                }
            }
            // This process's own pack, if it was begun before the index.
            if let Some(w) = lock(&self.writer).as_mut() {
                w.pack = ix.packs.iter().position(|p| *p == w.path);
                if w.pack.is_none() {
                    w.pack = Some(ix.packs.len());
                    ix.packs.push(w.path.clone());
                }
            }
            ix
        });
        let locs = index.map.get(key).cloned().unwrap_or_default();
        let files = locs.iter().map(|l| index.packs[l.pack].clone()).collect();
        (locs, files)
    }
}

/// Read, check and decode one record's payload.
pub(super) fn read_entry(
    path: &Path,
    key: &RawKey,
    loc: &Loc,
    limits: &Limits,
) -> Result<Outcome, String> {
    let max = limits.max_bytes();
    if u64::from(loc.len) > max {
        return Err(format!(
            "{} bytes, more than this configuration's entries can take ({max}); ignored unread",
            loc.len
        ));
    }
    // Opened again, as when it was indexed: no symlink followed, no FIFO blocked on.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| format!("cannot open: {e}"))?;
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Err("not a regular file".into());
    }
    let mut payload = vec![0u8; loc.len as usize];
    file.read_exact_at(&mut payload, loc.offset)
        .map_err(|e| format!("cannot read: {e}"))?;
    if checksum(key, &payload) != loc.sum {
        return Err("checksum mismatch (corrupt)".into());
    }
    let o = codec::decode(&payload, limits.max_steps, limits.q_len)
        .ok_or_else(|| "unreadable payload".to_string())?;
    match limits.misfit(&o) {
        Some(why) => Err(format!("{why}; recomputed")),
        None => Ok(o),
    }
}
