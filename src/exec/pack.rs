//! The pack format of the cache ([`crate::exec::cache`]): many entries in one file.
//!
//! A pack is [`MAGIC`] followed by records: [`RECORD`] (4 bytes), the key (32 raw
//! bytes), the payload's length (u32, little-endian), the first 16 bytes of the SHA-256
//! of key and payload ([`checksum`]), and the payload ([`crate::exec::codec`]). Records
//! are only ever appended, each in one `write`; a reader takes the records up to the
//! first one that is malformed or runs past the end of the file (cut short by a full
//! disk or a kill), so a pack being written is always readable.
//!
//! Opening trusts nothing: a pack is opened without following symlinks and without
//! blocking, read only if it is a regular file starting with [`MAGIC`], and a record's
//! length must lie within the file (and [`MAX_ENTRY_BYTES`]) before it is listed; no
//! payload is read here.

use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::{BufReader, Read};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// The first bytes of every pack of this format.
pub const MAGIC: &[u8; 8] = b"rlsp-v3\n";
/// The first bytes of every record.
pub const RECORD: &[u8; 4] = b"rec3";
/// A record's bytes before its payload: marker, key, length, checksum.
pub const RECORD_HEAD: usize = 4 + 32 + 4 + 16;
/// The folder of the packs inside the cache folder.
pub const PACKS: &str = "packs";
/// Entries are never larger than this, whatever the budget says.
pub const MAX_ENTRY_BYTES: u64 = 1 << 30;

/// A raw cache key.
pub type RawKey = [u8; 32];

/// The first 16 bytes of SHA-256 over the key and the payload.
pub fn checksum(key: &RawKey, payload: &[u8]) -> [u8; 16] {
    let mut h = Sha256::new();
    h.update(key);
    h.update(payload);
    let d = h.finalize();
    let mut out = [0u8; 16];
    out.copy_from_slice(&d[..16]);
    out
}

/// One record of a pack: key, payload offset, payload length, checksum.
pub type RecordInfo = (RawKey, u64, u32, [u8; 16]);

/// The packs of `dir` in name order: files named like packs (nothing when `dir` is a
/// symlink or not a folder). Whether each is a pack is for [`read_pack`] to find out.
pub fn pack_paths(dir: &Path) -> Vec<PathBuf> {
    // A symlinked packs folder is not read.
    if !std::fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir()) {
        return Vec::new();
    }
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = rd
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(is_pack_name)
        })
        .collect();
    paths.sort();
    paths
}

/// How a pack's records end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PackEnd {
    /// Complete records.
    pub records: u64,
    /// The offset after the last complete record (the file's size when nothing is cut).
    pub end: u64,
    /// The file's size.
    pub size: u64,
}

/// Open a pack and call `each` with its complete records in order, up to the first
/// malformed or cut one (`None`: not a pack: a symlink, not a regular file, or not
/// starting with [`MAGIC`]). Records are handed over one at a time, so a forged pack of
/// many records costs no memory here.
pub fn read_pack(path: &Path, each: &mut dyn FnMut(RecordInfo)) -> Option<(File, PackEnd)> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)
        .ok()?;
    let meta = file.metadata().ok()?;
    if !meta.is_file() {
        return None;
    }
    let size = meta.len();
    let mut r = BufReader::with_capacity(1 << 16, &file);
    let mut magic = [0u8; 8];
    r.read_exact(&mut magic).ok()?;
    if &magic != MAGIC {
        return None;
    }
    let mut records = 0u64;
    let mut at = MAGIC.len() as u64;
    let mut head = [0u8; RECORD_HEAD];
    while at + RECORD_HEAD as u64 <= size {
        if r.read_exact(&mut head).is_err() || &head[..4] != RECORD {
            break;
        }
        let mut key = [0u8; 32];
        key.copy_from_slice(&head[4..36]);
        let len = u32::from_le_bytes([head[36], head[37], head[38], head[39]]);
        let mut sum = [0u8; 16];
        sum.copy_from_slice(&head[40..56]);
        let offset = at + RECORD_HEAD as u64;
        if offset + u64::from(len) > size || u64::from(len) > MAX_ENTRY_BYTES {
            break;
        }
        each((key, offset, len, sum));
        records += 1;
        at = offset + u64::from(len);
        if r.seek_relative(i64::from(len)).is_err() {
            break;
        }
    }
    drop(r);
    Some((
        file,
        PackEnd {
            records,
            end: at,
            size,
        },
    ))
}

/// Every complete record of a pack (for tests and tools; the cache and `cache prune`
/// use [`read_pack`], which keeps none of them).
pub fn open_pack(path: &Path) -> Option<(File, Vec<RecordInfo>)> {
    let mut v = Vec::new();
    let (file, _) = read_pack(path, &mut |r| v.push(r))?;
    Some((file, v))
}

/// The suffix of a pack being created (`<32 hex>.pack.new`): not yet stamped and locked,
/// so neither read nor pruned; renamed to `<32 hex>.pack` once it is.
pub const NEW_SUFFIX: &str = ".pack.new";

/// Whether a file name is a pack's being created (`<32 hex>.pack.new`).
pub fn is_new_pack_name(name: &str) -> bool {
    name.strip_suffix(".new").is_some_and(is_pack_name)
}

/// Whether a file name is a pack's (`<32 hex>.pack`).
pub fn is_pack_name(name: &str) -> bool {
    name.strip_suffix(".pack").is_some_and(|k| {
        k.len() == 32
            && k.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    })
}

/// The record bytes of one entry .
pub fn record_bytes(key: &RawKey, sum: &[u8; 16], payload: &[u8]) -> Vec<u8> {
    let mut record = Vec::with_capacity(RECORD_HEAD + payload.len());
    record.extend_from_slice(RECORD);
    record.extend_from_slice(key);
    record.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    record.extend_from_slice(sum);
    record.extend_from_slice(payload);
    record
}
