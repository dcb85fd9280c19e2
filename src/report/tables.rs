//! The sidecar files of large DP results: the recorded Q-tables of a model with more than
//! [`INLINE_TABLE_ENTRIES`] entries, written as NumPy `.npy` files under `tables/`
//! (`numpy.load` reads them) and referenced from `results.json` by path, shape and
//! SHA-256, so `results.json` stays a few MB at any model size.
//!
//! The format is NumPy's version 1.0: the magic `\x93NUMPY`, the version, a
//! little-endian `u16` header length, a Python-literal header padded with spaces to a
//! multiple of 64 bytes and ending in a newline, then the data (`<f8`, C order, shape
//! `[snapshots, states, actions]`).

use std::borrow::Cow;
use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::analysis::{INLINE_TABLE_ENTRIES, Results};
use crate::error::{Error, Result};
use crate::run::outcome::QSnapshot;

/// The folder of the output folder the sidecar files are written in.
pub const FOLDER: &str = "tables";

/// The largest sidecar `rlsuite report` reads (a size named in a results file is checked
/// against it before anything is allocated).
pub const MAX_TABLE_BYTES: u64 = 8 << 30;

/// The sidecar file of configuration `ci` (0-based) of experiment `experiment`.
pub fn file_name(experiment: &str, ci: usize) -> String {
    format!("{FOLDER}/{experiment}-c{}-q.npy", ci + 1)
}

/// `results` with every sidecar reference named and digested, and the sidecar files
/// (borrowed unchanged when no result has one).
pub fn attach(results: &Results) -> (Cow<'_, Results>, Vec<(PathBuf, Vec<u8>)>) {
    let any = results
        .experiments
        .iter()
        .flat_map(|e| &e.configs)
        .any(|c| c.dp.as_ref().is_some_and(|d| d.tables.is_some()));
    if !any {
        return (Cow::Borrowed(results), Vec::new());
    }
    let mut r = results.clone();
    let mut files = Vec::new();
    for e in &mut r.experiments {
        for (ci, c) in e.configs.iter_mut().enumerate() {
            let Some(t) = c.dp.as_mut().and_then(|d| d.tables.as_mut()) else {
                continue;
            };
            let bytes = npy(&t.held, t.shape);
            t.file = file_name(&e.id, ci);
            t.sha256 = crate::suite::seed::sha256_hex(&bytes);
            files.push((PathBuf::from(&t.file), bytes));
        }
    }
    (Cow::Owned(r), files)
}

/// The `.npy` bytes of `snaps`, each `shape[1] x shape[2]` values.
pub fn npy(snaps: &[QSnapshot], shape: [usize; 3]) -> Vec<u8> {
    let mut out = header(shape);
    out.reserve(shape.iter().product::<usize>() * 8);
    for s in snaps {
        for v in &s.q {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

fn header(shape: [usize; 3]) -> Vec<u8> {
    let dict = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {}, {}), }}",
        shape[0], shape[1], shape[2]
    );
    // magic (6) + version (2) + length (2) + dict + padding + '\n', a multiple of 64.
    let unpadded = 10 + dict.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&((dict.len() + pad + 1) as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend(std::iter::repeat_n(b' ', pad));
    out.push(b'\n');
    out
}

/// Read back into `results` the sidecar files its DP results name, from the output
/// folder `dir` (`rlsuite report DIR`). Each must be a regular file (not a link) at the
/// path rlsuite gives such files, of the size its shape implies, with its digest.
pub fn load(dir: &Path, results: &mut Results) -> Result<()> {
    let results_json = dir.join("results.json");
    for (ei, e) in results.experiments.iter_mut().enumerate() {
        for (ci, c) in e.configs.iter_mut().enumerate() {
            let Some(t) = c.dp.as_mut().and_then(|d| d.tables.as_mut()) else {
                continue;
            };
            let at = format!("experiments[{ei}].configs[{ci}].dp.tables");
            let bad = |what: String| {
                Error::Usage(format!(
                    "{}: {at}: {what}; run the suite again to write it anew",
                    results_json.display()
                ))
            };
            let expected = file_name(&e.id, ci);
            if t.file != expected {
                return Err(bad(format!(
                    "expected the file `{expected}`, found `{}`",
                    t.file
                )));
            }
            let [k, states, actions] = t.shape;
            let entries = states.checked_mul(actions);
            if k == 0
                || k != t.sweeps.len()
                || actions == 0
                || entries.is_none_or(|n| n <= INLINE_TABLE_ENTRIES || n > 1 << 32)
                || k > 1 << 16
            {
                return Err(bad(format!("a table shape it cannot have: {:?}", t.shape)));
            }
            let size = header(t.shape).len() as u64 + (k * states * actions * 8) as u64;
            if size > MAX_TABLE_BYTES {
                return Err(bad(format!(
                    "its shape {:?} implies {size} bytes, more than the {MAX_TABLE_BYTES} a table file may have",
                    t.shape
                )));
            }
            let bytes = read_own(dir, &t.file, size).map_err(&bad)?;
            if crate::suite::seed::sha256_hex(&bytes) != t.sha256 {
                return Err(bad(format!("`{}` does not match its SHA-256", t.file)));
            }
            let data = &bytes[header(t.shape).len()..];
            let per = states * actions;
            let held = t
                .sweeps
                .iter()
                .enumerate()
                .map(|(i, &sweep)| QSnapshot {
                    sweep,
                    q: data[i * per * 8..(i + 1) * per * 8]
                        .chunks_exact(8)
                        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                        .collect(),
                })
                .collect();
            t.held = Arc::new(held);
        }
    }
    Ok(())
}

/// The bytes of `dir/rel` (`tables/NAME`): the folder and the file regular, no link
/// followed, exactly `size` bytes.
fn read_own(dir: &Path, rel: &str, size: u64) -> std::result::Result<Vec<u8>, String> {
    let folder = dir.join(FOLDER);
    match std::fs::symlink_metadata(&folder) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(format!("`{FOLDER}` is not a folder (a link or a file)")),
        Err(e) => return Err(format!("cannot read `{rel}`: {e}")),
    }
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_CLOEXEC)
        .open(dir.join(rel))
        .map_err(|e| format!("cannot read `{rel}`: {e}"))?;
    let m = f
        .metadata()
        .map_err(|e| format!("cannot read `{rel}`: {e}"))?;
    if !m.is_file() {
        return Err(format!("`{rel}` is not a regular file"));
    }
    if m.len() != size {
        return Err(format!(
            "`{rel}` has {} bytes, its shape implies {size}",
            m.len()
        ));
    }
    let mut out = Vec::with_capacity(size as usize);
    f.take(size + 1)
        .read_to_end(&mut out)
        .map_err(|e| format!("cannot read `{rel}`: {e}"))?;
    if out.len() as u64 != size {
        return Err(format!("`{rel}` changed while it was read"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_numpys_version_1_padded_to_64_bytes() {
        let h = header([2, 100_000, 4]);
        assert_eq!(h.len() % 64, 0);
        assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
        assert_eq!(u16::from_le_bytes([h[8], h[9]]) as usize, h.len() - 10);
        let dict = std::str::from_utf8(&h[10..]).unwrap();
        assert!(
            dict.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 100000, 4), }")
        );
        assert!(dict.ends_with(" \n"));
    }

    #[test]
    fn the_data_follows_the_header_in_c_order() {
        let snaps = [
            QSnapshot {
                sweep: 1,
                q: vec![1.0, 2.0],
            },
            QSnapshot {
                sweep: 3,
                q: vec![-0.5, f64::NAN],
            },
        ];
        let b = npy(&snaps, [2, 1, 2]);
        let data = &b[header([2, 1, 2]).len()..];
        let v: Vec<f64> = data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(&v[..3], &[1.0, 2.0, -0.5]);
        assert!(v[3].is_nan());
    }
}
