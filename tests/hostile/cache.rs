//! Caches: `cache prune` never takes a pack being created, and neither `run` nor `prune`
//! writes into or deletes from a folder that is not an rlsuite cache.

use super::outdir::{SUITE, bin, err, tree};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn work() -> (tempfile::TempDir, std::path::PathBuf) {
    let root = tempfile::tempdir().unwrap();
    let work = root.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(work.join("s.yaml"), SUITE).unwrap();
    (root, work)
}

fn names(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn prune_never_takes_a_pack_being_created() {
    // The pack's creation is held open for a while (a test seam), and prune runs in that
    // window, keeping the run's keys and keeping none of them (another seed).
    for prune_args in [&[][..], &["--set", "seed=2"][..]] {
        let (_root, work) = work();
        let c = work.join("c");
        let cs = c.to_str().unwrap();
        let mut run = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .current_dir(&work)
            .args(["run", "s.yaml", "--out", "out", "--cache", cs, "--quiet"])
            .env("RLSUITE_TEST_PACK_DELAY_MS", "1500")
            .spawn()
            .unwrap();
        let t = Instant::now();
        while !names(&c.join("packs"))
            .iter()
            .any(|n| n.ends_with(".pack.new"))
        {
            assert!(t.elapsed() < Duration::from_secs(20), "no pack was begun");
            std::thread::sleep(Duration::from_millis(5));
        }
        let mut args = vec!["cache", "prune", "s.yaml", "--cache", cs];
        args.extend_from_slice(prune_args);
        for _ in 0..3 {
            let p = bin(&work, &args);
            assert_eq!(p.status.code(), Some(0), "{}", err(&p));
        }
        assert!(
            t.elapsed() < Duration::from_millis(1400),
            "prune ran after the window; the test shows nothing"
        );
        assert_eq!(run.wait().unwrap().code(), Some(0));
        // Every entry of the run is in the cache.
        let st = bin(&work, &["status", "s.yaml", "--cache", cs]);
        assert_eq!(
            st.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&st.stdout)
        );
        let again = bin(&work, &["run", "s.yaml", "--out", "out", "--cache", cs]);
        assert!(err(&again).contains("0 computed"), "{}", err(&again));
    }
}

#[test]
fn prune_and_run_refuse_a_folder_that_is_not_an_rlsuite_cache() {
    let rlsuite_tag = b"Signature: 8a477f597d28d172789f06886806bc55\n# rlsuite's result cache: entries are recomputed when missing.\n";
    let cache_like: &[(&str, &[u8])] = &[
        (
            "packs/0123456789abcdef0123456789abcdef.pack",
            b"rlsp-v3\nmine",
        ),
        ("packs/0123456789abcdef0123456789abcdef.pack.new", b""),
        (
            "ab/abababababababababababababababababababababababababababababababab.bin",
            b"mine",
        ),
        (".notes.tmp-0123456789abcdef0123456789abcdef", b"mine"),
        ("shards/0123456789abcdef-of-2", b"mine"),
        ("thesis.tex", b"mine"),
    ];
    let tags: &[(&str, Option<&[u8]>)] = &[
        ("no tag", None),
        (
            "another tool's tag",
            Some(b"Signature: 8a477f597d28d172789f06886806bc55\n# made by another tool\n"),
        ),
        ("rlsuite's words without the signature", Some(b"rlsuite\n")),
        ("a symlink to rlsuite's tag", None),
        ("a folder as the tag", None),
    ];
    let mut failures = Vec::new();
    for (name, tag) in tags {
        let (_root, work) = work();
        let c = work.join("c");
        for (rel, bytes) in cache_like {
            std::fs::create_dir_all(c.join(rel).parent().unwrap()).unwrap();
            std::fs::write(c.join(rel), bytes).unwrap();
        }
        let elsewhere = work.join("real-tag");
        std::fs::write(&elsewhere, rlsuite_tag).unwrap();
        match (*name, tag) {
            (_, Some(t)) => std::fs::write(c.join("CACHEDIR.TAG"), t).unwrap(),
            ("a symlink to rlsuite's tag", _) => {
                std::os::unix::fs::symlink(&elsewhere, c.join("CACHEDIR.TAG")).unwrap()
            }
            ("a folder as the tag", _) => std::fs::create_dir(c.join("CACHEDIR.TAG")).unwrap(),
            _ => {}
        }
        let before = tree(&c);
        let cs = c.to_str().unwrap();
        for args in [
            &["cache", "prune", "s.yaml", "--cache", cs][..],
            &["cache", "prune", "s.yaml", "--cache", cs, "--dry-run"][..],
            &["run", "s.yaml", "--out", "out", "--cache", cs, "--quiet"][..],
            &["status", "s.yaml", "--cache", cs][..],
        ] {
            let o = bin(&work, args);
            if o.status.code() != Some(2) || !err(&o).contains("not an rlsuite cache") {
                failures.push(format!(
                    "{name}: {args:?}: {:?}: {}",
                    o.status.code(),
                    err(&o)
                ));
            }
            if tree(&c) != before {
                failures.push(format!("{name}: {args:?} changed the folder"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // rlsuite's own cache, emptied by hand to its tag, is pruned as before.
    let (_root, work) = work();
    let o = bin(&work, &["run", "s.yaml", "--out", "out", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    let p = bin(
        &work,
        &[
            "cache",
            "prune",
            "s.yaml",
            "--cache",
            "out/.cache",
            "--set",
            "seed=2",
        ],
    );
    assert_eq!(p.status.code(), Some(0), "{}", err(&p));
    assert!(String::from_utf8_lossy(&p.stdout).contains("0 entries (0 bytes) kept"));
}
