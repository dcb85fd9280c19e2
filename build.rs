//! Fingerprints the code that determines a repetition's numbers (`src/run/` and the seed
//! derivation), so that cache entries written by other code are never reused: the cache
//! key includes `RLSUITE_RUN_CODE`. FNV-1a (64-bit) over the files' relative paths and
//! contents, in sorted order.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn main() {
    let mut list = Vec::new();
    files(Path::new("src/run"), &mut list);
    list.push(PathBuf::from("src/suite/seed.rs"));
    list.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for p in &list {
        eat(p.to_string_lossy().replace('\\', "/").as_bytes());
        eat(&std::fs::read(p).unwrap_or_default());
    }
    println!("cargo:rustc-env=RLSUITE_RUN_CODE={h:016x}");
    println!("cargo:rerun-if-changed=src/run");
    println!("cargo:rerun-if-changed=src/suite/seed.rs");
}
