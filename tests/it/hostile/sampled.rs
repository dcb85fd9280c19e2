//! `run --merge N --verify-sample K` draws its sample from every cache entry the merged
//! run reads: an adaptive experiment's later batches and the evaluation stages too, not
//! only the plan's first repetitions. A forgery that fits (only a recomputation finds it)
//! placed in those entries alone is found, and no report is written.

use super::cache::{FITS, forge};
use super::outdir::{bin, err, tree};
use rlsuite::exec::{cache, pack, shard};
use rlsuite::run::outcome::Outcome;
use std::collections::HashSet;
use std::path::Path;

/// The keys of the plan's own units: the tuning repetitions and each adaptive
/// experiment's first batch.
fn first_keys(suite: &Path) -> HashSet<pack::RawKey> {
    let plan = rlsuite::suite::load_plan(suite.to_str().unwrap(), &Default::default()).unwrap();
    shard::units(&plan)
        .iter()
        .filter_map(|u| cache::raw_key(&u.key))
        .collect()
}

/// A learning entry's shape: its Q-table's length and its steps.
fn shape(o: &Outcome) -> Option<(usize, u64)> {
    match o {
        Outcome::Learning(l) => Some((l.q.len(), l.rewards.0.iter().map(|r| r.1).sum())),
        _ => None,
    }
}

/// The number in `verified: N cache entries`.
fn verified(stderr: &str) -> Option<usize> {
    let rest = stderr.split("verified: ").nth(1)?;
    rest.split(' ').next()?.parse().ok()
}

#[test]
fn a_verified_sample_reaches_later_adaptive_batches_and_evaluation_stages() {
    let suites = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/suites");
    let mut failures = Vec::new();
    for (name, beyond) in [("adaptive", None), ("evaluate", Some("(evaluation stage)"))] {
        for (what, f) in FITS {
            let root = tempfile::tempdir().unwrap();
            let work = root.path();
            let suite = work.join("s.yaml");
            std::fs::copy(suites.join(format!("{name}.yaml")), &suite).unwrap();
            let first = first_keys(&suite);
            let cs = "c";
            let o = bin(work, &["run", "s.yaml", "--shard", "0/1", "--cache", cs]);
            assert_eq!(o.status.code(), Some(0), "{name}: {}", err(&o));
            let merge = ["run", "s.yaml", "--merge", "1", "--verify-sample", "100000"];
            let merge: Vec<&str> = merge
                .iter()
                .copied()
                .chain(["--cache", cs, "--out", "m", "--force", "--quiet"])
                .collect();
            // Honest: every entry is checked, more than the plan's own units.
            let m = bin(work, &merge);
            let n = verified(&err(&m));
            if m.status.code() != Some(0) || n.is_none_or(|n| n <= first.len()) {
                failures.push(format!(
                    "{name}, honest: {:?}, {n:?} checked of more than {}: {}",
                    m.status.code(),
                    first.len(),
                    err(&m)
                ));
            }
            // Forged: only the entries beyond the plan's units.
            forge(&work.join(cs), |records| {
                let (later, mut kept): (Vec<_>, Vec<_>) =
                    records.drain(..).partition(|r| !first.contains(&r.0));
                // A forgery that fits keeps to entries of one shape (one configuration's
                // Q-table and steps): the commonest shape among them.
                let shapes: Vec<_> = later.iter().map(|r| shape(&r.1)).collect();
                let common = shapes
                    .iter()
                    .max_by_key(|s| shapes.iter().filter(|t| t == s).count())
                    .copied()
                    .flatten();
                let (mut later, other): (Vec<_>, Vec<_>) = later
                    .into_iter()
                    .partition(|r| common.is_some() && shape(&r.1) == common);
                kept.extend(other);
                assert!(
                    later.len() >= 2,
                    "{name}: no entries beyond the plan's units"
                );
                f(&mut later);
                records.extend(kept);
                records.extend(later);
                records.sort_by_key(|r| r.0);
            });
            let before = tree(&work.join("m"));
            let m = bin(work, &merge);
            let e = err(&m);
            if m.status.code() != Some(1)
                || !e.contains("differs from its recomputation")
                || !e.contains("no report written")
                || beyond.is_some_and(|b| !e.contains(b))
            {
                failures.push(format!("{name}, {what}: {:?}: {e}", m.status.code()));
            }
            if tree(&work.join("m")) != before {
                failures.push(format!("{name}, {what}: a report was written"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
