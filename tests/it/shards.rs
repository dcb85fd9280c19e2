//! Scaling out: shards run as separate processes (directly and through GNU parallel) and
//! merged give the bytes of a single run; missing shards are named; the shard assignment
//! is balanced; status, prune and the emitted scripts; the cache's entry size.

use crate::common;

use common::{outputs, rlsuite};
use rlsuite::exec::executor::run_repetition;
use rlsuite::exec::shard::{self, Shard};
use rlsuite::suite::{self, LoadOptions};
use std::path::Path;
use std::process::{Command, Output};

const SUITE: &str = "\
name: shards
seed: 11
environments:
  windy: {kind: windy_gridworld}
  lake: {kind: grid_map, rows: ['S..', '.C.', '..G']}
defaults:
  environment: windy
  algorithm: {kind: q_learning, learning_rate: 0.25}
  policy: {kind: epsilon_greedy, epsilon: 0.1}
  repetitions: 5
report:
  smoothing: {window: 101}
  points: 50
experiments:
  - id: dp
    algorithm: {kind: q_value_iteration}
  - id: td
    timesteps: 4000
    grid:
      algorithm.kind: [q_learning, sarsa]
      repetitions: [2, 5]
  - id: episodes
    environment: lake
    episodes: 200
    max_episode_length: 100
    repetitions: 3
";

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rlsuite")
}

fn suite_dir() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("s.yaml"), SUITE).unwrap();
    d
}

fn single_run(d: &Path) -> Vec<(String, Vec<u8>)> {
    let o = rlsuite(d, &["run", "s.yaml", "--out", "single", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let files = outputs(&d.join("single"));
    let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
    for want in ["results.json", "curves.csv", "report.md", "report.html"] {
        assert!(names.contains(&want), "{names:?}");
    }
    files
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn shards_run_as_separate_processes_merge_byte_identically() {
    let d = suite_dir();
    let single = single_run(d.path());
    // Four shards at once, as separate processes, into one cache.
    let children: Vec<_> = (0..4)
        .map(|i| {
            Command::new(bin())
                .current_dir(d.path())
                .args([
                    "run",
                    "s.yaml",
                    "--shard",
                    &format!("{i}/4"),
                    "--cache",
                    "c",
                    "--quiet",
                ])
                .output()
        })
        .collect();
    for c in children {
        let c = c.unwrap();
        assert!(c.status.success(), "{}", stderr(&c));
        assert!(stderr(&c).contains("shard "), "{}", stderr(&c));
    }
    // A shard writes no report.
    assert!(!d.path().join("reports").exists());
    let m = rlsuite(
        d.path(),
        &[
            "run", "s.yaml", "--cache", "c", "--merge", "4", "--out", "merged", "--quiet",
        ],
    );
    assert!(m.status.success(), "{}", stderr(&m));
    assert!(stderr(&m).contains("0 computed"), "{}", stderr(&m));
    assert_eq!(outputs(&d.path().join("merged")), single);
    // Rerunning a finished shard computes nothing.
    let again = rlsuite(
        d.path(),
        &["run", "s.yaml", "--shard", "2/4", "--cache", "c", "--quiet"],
    );
    assert!(stderr(&again).contains("(0 computed"), "{}", stderr(&again));
}

#[test]
fn separate_caches_merge_by_copying_folders() {
    let d = suite_dir();
    let single = single_run(d.path());
    for (i, cache) in [(0, "a"), (1, "b"), (2, "b")] {
        let o = rlsuite(
            d.path(),
            &[
                "run",
                "s.yaml",
                "--shard",
                &format!("{i}/3"),
                "--cache",
                cache,
                "--quiet",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // `cp -r b/. a/`: a union of files named by their keys.
    let cp = Command::new("cp")
        .current_dir(d.path())
        .args(["-r", "b/.", "a/"])
        .status()
        .unwrap();
    assert!(cp.success());
    let m = rlsuite(
        d.path(),
        &[
            "run", "s.yaml", "--cache", "a", "--merge", "3", "--out", "merged", "--quiet",
        ],
    );
    assert!(m.status.success(), "{}", stderr(&m));
    assert_eq!(outputs(&d.path().join("merged")), single);
}

#[test]
fn a_missing_shard_is_reported_by_name_and_no_report_is_written() {
    let d = suite_dir();
    for i in [0, 2] {
        let o = rlsuite(
            d.path(),
            &[
                "run",
                "s.yaml",
                "--shard",
                &format!("{i}/3"),
                "--cache",
                "c",
                "--quiet",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let m = rlsuite(
        d.path(),
        &[
            "run", "s.yaml", "--cache", "c", "--merge", "3", "--out", "merged", "--quiet",
        ],
    );
    assert_eq!(m.status.code(), Some(1), "{}", stderr(&m));
    let err = stderr(&m);
    assert!(err.contains("missing: shard 1/3"), "{err}");
    assert!(!err.contains("shard 0/3 ("), "{err}");
    assert!(err.contains("--shard 1/3"), "{err}");
    assert!(err.contains("no report written"), "{err}");
    assert!(!d.path().join("merged/results.json").exists());
    // status names it too, from the shards' own marks (no --shards needed), and exits 1.
    let s = rlsuite(d.path(), &["status", "s.yaml", "--cache", "c"]);
    assert_eq!(s.status.code(), Some(1));
    let out = String::from_utf8_lossy(&s.stdout);
    assert!(out.contains("missing: shard 1/3"), "{out}");
    assert!(out.contains("shards: 1 of 3 incomplete"), "{out}");
    // After the missing shard, status is complete and the merge works.
    let o = rlsuite(
        d.path(),
        &["run", "s.yaml", "--shard", "1/3", "--cache", "c", "--quiet"],
    );
    assert!(o.status.success());
    let s = rlsuite(
        d.path(),
        &["status", "s.yaml", "--cache", "c", "--shards", "5"],
    );
    assert_eq!(
        s.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&s.stdout)
    );
    let out = String::from_utf8_lossy(&s.stdout);
    assert!(out.contains("shards: all 3 complete"), "{out}");
    assert!(out.contains("shards: all 5 complete"), "{out}");
}

#[test]
fn gnu_parallel_runs_the_emitted_command_line() {
    let have = Command::new("parallel")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        eprintln!("skipped: GNU parallel is not installed (.ci/run installs it)");
        return;
    }
    let d = suite_dir();
    let single = single_run(d.path());
    let e = rlsuite(
        d.path(),
        &[
            "plan", "s.yaml", "--emit", "parallel", "--shards", "3", "--cache", "c", "--out",
            "merged",
        ],
    );
    assert!(e.status.success(), "{}", stderr(&e));
    let line = String::from_utf8(e.stdout).unwrap();
    let path = format!(
        "{}:{}",
        Path::new(bin()).parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = Command::new("bash")
        .current_dir(d.path())
        .env("PATH", path)
        .args(["-c", &line])
        .output()
        .unwrap();
    assert!(o.status.success(), "{line}\n{}", stderr(&o));
    assert_eq!(outputs(&d.path().join("merged")), single);
}

#[test]
fn the_slurm_script_is_valid_bash_with_an_array_and_a_dependent_merge() {
    let d = suite_dir();
    let e = rlsuite(
        d.path(),
        &[
            "plan",
            "s.yaml",
            "--emit",
            "slurm",
            "--shards",
            "6",
            "--cache",
            "/shared/c",
            "--set",
            "repetitions=2",
        ],
    );
    assert!(e.status.success(), "{}", stderr(&e));
    let script = String::from_utf8(e.stdout).unwrap();
    assert!(script.contains("--array=0-5"), "{script}");
    assert!(script.contains("--dependency=afterok:$array"), "{script}");
    assert!(
        script.contains("--shard slurm --cache /shared/c"),
        "{script}"
    );
    assert!(script.contains("--merge 6"), "{script}");
    assert!(script.contains("--set repetitions=2"), "{script}");
    std::fs::write(d.path().join("submit.sh"), &script).unwrap();
    let n = Command::new("bash")
        .args(["-n"])
        .arg(d.path().join("submit.sh"))
        .status()
        .unwrap();
    assert!(n.success());
}

#[test]
fn shard_slurm_reads_the_array_variables() {
    let d = suite_dir();
    let o = Command::new(bin())
        .current_dir(d.path())
        .args([
            "run", "s.yaml", "--shard", "slurm", "--cache", "c", "--quiet",
        ])
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("shard 1/2"), "{}", stderr(&o));
    let o = Command::new(bin())
        .current_dir(d.path())
        .args(["run", "s.yaml", "--shard", "slurm", "--cache", "c"])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("SLURM_ARRAY_TASK_ID"), "{}", stderr(&o));
}

fn load(text: &str, overrides: &[&str]) -> rlsuite::suite::plan::Plan {
    let opts = LoadOptions {
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        allow_large: true,
    };
    suite::load_plan_from_str("s.yaml", text, &opts).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn shards_are_balanced_by_steps_and_cover_every_key_once() {
    let plan = load(
        &std::fs::read_to_string("suites/assignment1.yaml").unwrap(),
        &[],
    );
    let units = shard::units(&plan);
    let biggest = units.iter().map(|u| shard::cost(u.config)).max().unwrap();
    for n in [1u32, 2, 7, 32] {
        let of = shard::assign(&units, n);
        assert_eq!(of, shard::assign(&units, n), "deterministic");
        let mut load = vec![0u64; n as usize];
        let mut seen = std::collections::HashMap::new();
        for (u, &s) in units.iter().zip(&of) {
            // Units sharing a key share a shard and count once.
            if let Some(&prev) = seen.get(&u.key) {
                assert_eq!(prev, s);
                continue;
            }
            seen.insert(u.key.clone(), s);
            load[s as usize] += shard::cost(u.config);
        }
        let (lo, hi) = (load.iter().min().unwrap(), load.iter().max().unwrap());
        assert!(hi - lo <= biggest, "{n} shards: {load:?}");
    }
}

#[test]
fn prune_removes_only_unreferenced_entries() {
    let d = suite_dir();
    let o = rlsuite(
        d.path(),
        &["run", "s.yaml", "--cache", "c", "--out", "o", "--quiet"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let foreign = d.path().join("c/notes.txt");
    std::fs::write(&foreign, "mine").unwrap();
    // Entries: the records of the packs.
    let count = |dir: &Path| -> usize {
        std::fs::read_dir(dir.join("packs"))
            .unwrap()
            .flatten()
            .filter_map(|e| rlsuite::exec::pack::open_pack(&e.path()))
            .map(|(_, records)| records.len())
            .sum()
    };
    let before = count(&d.path().join("c"));
    // Pruning against the same suite keeps everything.
    let p = rlsuite(d.path(), &["cache", "prune", "s.yaml", "--cache", "c"]);
    assert!(p.status.success(), "{}", stderr(&p));
    assert_eq!(count(&d.path().join("c")), before);
    // Against the suite with fewer repetitions: repetitions 2.. go (dry run first).
    let p = rlsuite(
        d.path(),
        &[
            "cache",
            "prune",
            "s.yaml",
            "--cache",
            "c",
            "--set",
            "repetitions=2",
            "--dry-run",
        ],
    );
    assert!(String::from_utf8_lossy(&p.stdout).contains("would be removed"));
    assert_eq!(count(&d.path().join("c")), before);
    let p = rlsuite(
        d.path(),
        &[
            "cache",
            "prune",
            "s.yaml",
            "--cache",
            "c",
            "--set",
            "repetitions=2",
        ],
    );
    assert!(p.status.success());
    let after = count(&d.path().join("c"));
    assert!(after < before && after > 0, "{before} -> {after}");
    assert!(
        foreign.exists(),
        "files not named like entries are left alone"
    );
    // The kept entries still serve the smaller suite entirely.
    let s = rlsuite(
        d.path(),
        &["status", "s.yaml", "--cache", "c", "--set", "repetitions=2"],
    );
    assert_eq!(
        s.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&s.stdout)
    );
}

#[test]
fn a_gridworld_repetition_of_the_assignment_takes_under_four_kilobytes() {
    // The assignment's 2363 repetitions at this size stay under 10 MB; packed, the disk
    // holds about these bytes (not a 4 KB block per repetition).
    let plan = load(
        &std::fs::read_to_string("suites/assignment1.yaml").unwrap(),
        &[],
    );
    // Learning entries: the mean sampled size times the learning repetitions; Q-value
    // iteration entries (JSON, one per configuration) counted as they are.
    let (mut learn_bytes, mut learn_n, mut learn_runs, mut dp_bytes) = (0u64, 0u64, 0u64, 0u64);
    for e in &plan.experiments {
        let c = &e.configs[0];
        let dp = c.budget.timesteps.is_none() && c.budget.episodes.is_none();
        if !dp {
            learn_runs += e.configs.iter().map(|c| c.repetitions as u64).sum::<u64>();
        }
        // The first configuration of each experiment, two repetitions each.
        for rep in 0..2.min(c.repetitions) {
            let o = run_repetition(plan.suite.seed, &e.id, c, rep);
            let len =
                (rlsuite::exec::codec::encode(&o).len() + rlsuite::exec::pack::RECORD_HEAD) as u64;
            if dp {
                dp_bytes += len * e.configs.len() as u64;
            } else {
                assert!(len < 4096, "{}: {len} bytes", c.label);
                learn_bytes += len;
                learn_n += 1;
            }
        }
    }
    let estimate = learn_bytes / learn_n * learn_runs + dp_bytes;
    assert!(
        estimate < 10_000_000,
        "about {estimate} bytes for the suite"
    );
}

#[test]
fn a_run_writes_one_pack_whose_disk_usage_is_its_bytes() {
    let d = suite_dir();
    let o = rlsuite(
        d.path(),
        &[
            "run",
            "s.yaml",
            "--cache",
            "c",
            "--out",
            "o",
            "--quiet",
            "--threads",
            "2",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let packs: Vec<_> = std::fs::read_dir(d.path().join("c/packs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(packs.len(), 1, "one pack per process, whatever the threads");
    let (_, records) = rlsuite::exec::pack::open_pack(&packs[0]).unwrap();
    let keys: std::collections::HashSet<_> = records.iter().map(|r| r.0).collect();
    let plan = load(SUITE, &[]);
    let distinct: std::collections::HashSet<_> =
        shard::units(&plan).into_iter().map(|u| u.key).collect();
    assert_eq!(keys.len(), distinct.len(), "every repetition once");
    assert_eq!(records.len(), distinct.len());
    // Blocks on disk: the pack's bytes rounded up, not a block per entry.
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(&packs[0]).unwrap();
    assert!(
        m.blocks() * 512 <= m.len() + 65536,
        "{} blocks for {} bytes",
        m.blocks(),
        m.len()
    );
    // A rerun computes nothing and writes no pack.
    let o = rlsuite(
        d.path(),
        &["run", "s.yaml", "--cache", "c", "--out", "o", "--quiet"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_dir(d.path().join("c/packs")).unwrap().count(),
        1
    );
}

#[test]
fn shard_parse_rejects_nonsense_with_exit_2() {
    let d = suite_dir();
    for bad in ["3/3", "a/b", "1"] {
        let o = rlsuite(d.path(), &["run", "s.yaml", "--shard", bad, "--cache", "c"]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(stderr(&o).contains("--shard"), "{}", stderr(&o));
    }
    assert!(Shard::parse("0/1").is_ok());
    // A cache "folder" that is a file.
    std::fs::write(d.path().join("file"), "x").unwrap();
    for args in [
        &["run", "s.yaml", "--cache", "file", "--shard", "0/2"][..],
        &["status", "s.yaml", "--cache", "file"][..],
        &["cache", "prune", "s.yaml", "--cache", "file"][..],
    ] {
        let o = rlsuite(d.path(), args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains("not a folder"), "{}", stderr(&o));
    }
}
