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

use rlsuite::exec::{codec, pack};
use rlsuite::run::outcome::Outcome;

pub(crate) type Forgery = fn(&mut Vec<(pack::RawKey, Outcome)>);

/// Rewrite the cache `c` by `forge`: every record decoded, changed, encoded again under a
/// checksum recomputed by hand (anyone can), in one pack replacing the old ones.
pub(crate) fn forge(c: &Path, forge: impl FnOnce(&mut Vec<(pack::RawKey, Outcome)>)) {
    let dir = c.join(pack::PACKS);
    let mut records = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        let (_, recs) = pack::open_pack(&e.path()).unwrap();
        let bytes = std::fs::read(e.path()).unwrap();
        for (key, off, len, _) in recs {
            let payload = &bytes[off as usize..(off + u64::from(len)) as usize];
            records.push((key, codec::decode(payload, 1 << 20, 1 << 20).unwrap()));
        }
        std::fs::remove_file(e.path()).unwrap();
    }
    records.sort_by_key(|r| r.0);
    forge(&mut records);
    let mut out = pack::MAGIC.to_vec();
    for (key, o) in &records {
        let payload = codec::encode(o);
        out.extend(pack::record_bytes(
            key,
            &pack::checksum(key, &payload),
            &payload,
        ));
    }
    std::fs::write(dir.join(format!("{}.pack", "f".repeat(32))), out).unwrap();
}

fn learning(r: &mut [(pack::RawKey, Outcome)]) -> Vec<&mut rlsuite::run::outcome::LearningOutcome> {
    r.iter_mut()
        .filter_map(|(_, o)| match o {
            Outcome::Learning(l) => Some(l),
            _ => None,
        })
        .collect()
}

fn dp(r: &mut [(pack::RawKey, Outcome)]) -> Vec<&mut rlsuite::run::outcome::DpOutcome> {
    r.iter_mut()
        .filter_map(|(_, o)| match o {
            Outcome::Dp(d) => Some(d),
            _ => None,
        })
        .collect()
}

/// Forgeries that do not fit their configuration: `run` must recompute them.
const MISFITS: &[(&str, Forgery)] = &[
    ("a step short", |r| {
        for l in learning(r) {
            let last = l.rewards.0.last_mut().unwrap();
            last.1 -= 1;
        }
    }),
    ("a step too many", |r| {
        for l in learning(r) {
            l.rewards.0.push((-1.0, 1));
            let e = l.episodes.last_mut().unwrap();
            e.length += 1;
            e.end += 1;
            e.ret -= 1.0;
        }
    }),
    ("a Q-table of another shape", |r| {
        for l in learning(r) {
            l.q.push(0.0);
        }
    }),
    ("an episode more than the steps allow", |r| {
        for l in learning(r) {
            let mut e = *l.episodes.last().unwrap();
            e.end += 1;
            l.episodes.push(e);
        }
    }),
    (
        "an episode's return that its rewards do not add up to",
        |r| {
            for l in learning(r) {
                l.episodes[0].ret += 10.0;
            }
        },
    ),
    ("a non-finite reward", |r| {
        for l in learning(r) {
            l.rewards.0[0].0 = f64::NAN;
        }
    }),
    ("a Q-value iteration table of another shape", |r| {
        for d in dp(r) {
            d.q.pop();
        }
    }),
    ("a greedy action the environment does not have", |r| {
        for d in dp(r) {
            d.greedy[0] = vec![d.n_actions + 3];
        }
    }),
    ("start values that are not a row of the table", |r| {
        for d in dp(r) {
            d.q_start[0] += 1.0;
            d.v_start = d.q_start.iter().copied().fold(f64::MIN, f64::max);
        }
    }),
    ("a learning entry where Q-value iteration's belongs", |r| {
        let l = r
            .iter()
            .find(|x| matches!(x.1, Outcome::Learning(_)))
            .unwrap()
            .1
            .clone();
        for x in r.iter_mut().filter(|x| matches!(x.1, Outcome::Dp(_))) {
            x.1 = l.clone();
        }
    }),
];

/// Forgeries that fit: only a recomputation finds them.
pub(crate) const FITS: &[(&str, Forgery)] = &[
    ("two repetitions' keys swapped", |r| {
        let mut ls = learning(r);
        assert!(ls.len() >= 2);
        let (a, b) = ls.split_at_mut(1);
        std::mem::swap(a[0], b[0]);
    }),
    ("rewards changed and the returns made to agree", |r| {
        for l in learning(r) {
            let (rw, n) = l.rewards.0[0];
            l.rewards.0[0] = (rw + 5.0, n);
            l.episodes[0].ret += 5.0 * n.min(l.episodes[0].length) as f64;
            // Only when the first run lies within the first episode do the returns agree.
            if n > l.episodes[0].length {
                l.rewards.0[0] = (rw, n);
                l.episodes[0].ret -= 5.0 * l.episodes[0].length as f64;
            }
        }
    }),
];

#[test]
fn forged_entries_that_do_not_fit_are_recomputed_never_served() {
    let (_root, work) = work();
    let clean = bin(&work, &["run", "s.yaml", "--out", "clean", "--quiet"]);
    assert_eq!(clean.status.code(), Some(0), "{}", err(&clean));
    let want = std::fs::read(work.join("clean/results.json")).unwrap();
    let mut failures = Vec::new();
    for (i, (what, f)) in MISFITS.iter().enumerate() {
        let c = work.join(format!("c{i}"));
        let cs = c.to_str().unwrap();
        assert_eq!(
            bin(
                &work,
                &[
                    "run", "s.yaml", "--out", "o", "--cache", cs, "--quiet", "--force"
                ]
            )
            .status
            .code(),
            Some(0)
        );
        forge(&c, *f);
        let o = bin(
            &work,
            &[
                "run", "s.yaml", "--out", "o", "--cache", cs, "--quiet", "--force",
            ],
        );
        if o.status.code() != Some(0) || !err(&o).contains("invalid cache entries recomputed") {
            failures.push(format!("{what}: {:?}: {}", o.status.code(), err(&o)));
        }
        if std::fs::read(work.join("o/results.json")).unwrap() != want {
            failures.push(format!("{what}: results differ from a clean run"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn merge_with_a_verified_sample_names_forged_entries_that_fit() {
    let (_root, work) = work();
    let mut failures = Vec::new();
    for (i, (what, f)) in FITS.iter().enumerate() {
        let c = work.join(format!("c{i}"));
        let cs = c.to_str().unwrap();
        let o = bin(&work, &["run", "s.yaml", "--shard", "0/1", "--cache", cs]);
        assert_eq!(o.status.code(), Some(0), "{}", err(&o));
        // Honest: verified and merged.
        let m = bin(
            &work,
            &[
                "run",
                "s.yaml",
                "--merge",
                "1",
                "--verify-sample",
                "100",
                "--cache",
                cs,
                "--out",
                "m",
                "--force",
            ],
        );
        if m.status.code() != Some(0) || !err(&m).contains("verified: 3 cache entries") {
            failures.push(format!(
                "honest cache {i}: {:?}: {}",
                m.status.code(),
                err(&m)
            ));
        }
        forge(&c, *f);
        let before = tree(&work.join("m"));
        let m = bin(
            &work,
            &[
                "run",
                "s.yaml",
                "--merge",
                "1",
                "--verify-sample",
                "100",
                "--cache",
                cs,
                "--out",
                "m",
                "--force",
            ],
        );
        let e = err(&m);
        if m.status.code() != Some(1)
            || !e.contains("td / ")
            || !e.contains("differs from its recomputation")
        {
            failures.push(format!("{what}: {:?}: {e}", m.status.code()));
        }
        if tree(&work.join("m")) != before {
            failures.push(format!("{what}: a report was written"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
