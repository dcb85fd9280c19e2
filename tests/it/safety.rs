//! Safety at the command line: signals, the report lock, suite files that are not
//! regular files, size limits found before computing, outputs replaced as a unit.

use std::path::Path;
use std::process::{Command, Output};

const SNAPSHOT_SUITE: &str = "tests/suites/snapshot.yaml";

fn rlsuite(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Every file under `dir` (skipping the cache and the lock) with its bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if rel.starts_with(".cache") || rel == ".lock" {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[cfg(unix)]
fn interrupt_a_long_run(sig: i32, code: i32) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    assert_eq!(
        rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"])
            .status
            .code(),
        Some(1)
    );
    let before = snapshot(dir.path());
    let child = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args([
            "run",
            "suites/assignment1.yaml",
            "--out",
            d,
            "--quiet",
            "--fresh",
            "--threads",
            "1",
            // Long enough on any machine to be interrupted half-way.
            "--set",
            "repetitions=200",
            // It writes into a folder holding another suite's results on purpose.
            "--force",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let t = std::time::Instant::now();
    // SAFETY: sending a signal to our own child.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
    let out = child.wait_with_output().unwrap();
    assert!(t.elapsed().as_secs() < 5, "the run took long to stop");
    assert_eq!(out.status.code(), Some(code));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted"), "{err}");
    // The previous outputs are unchanged, no temporary files or staging folders remain.
    assert_eq!(snapshot(dir.path()), before);
    for n in names(dir.path()) {
        assert!(!n.contains(".tmp-") && !n.starts_with(".generation"), "{n}");
    }
    let cache = dir.path().join(".cache");
    for e in std::fs::read_dir(&cache).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.contains(".tmp-"), "a temporary cache file: {n}");
    }
    // The repetitions finished before the signal are in the cache's packs.
    let entries: usize = std::fs::read_dir(cache.join("packs"))
        .unwrap()
        .flatten()
        .filter_map(|e| rlsuite::exec::pack::open_pack(&e.path()))
        .map(|(_, records)| records.len())
        .sum();
    assert!(entries > 0);
}

#[cfg(unix)]
#[test]
fn sigint_stops_promptly_and_exits_130() {
    interrupt_a_long_run(libc::SIGINT, 130);
}

#[cfg(unix)]
#[test]
fn sigterm_stops_promptly_and_exits_143() {
    interrupt_a_long_run(libc::SIGTERM, 143);
}

#[test]
fn report_takes_the_runs_lock() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    rlsuite(&["run", SNAPSHOT_SUITE, "--out", d, "--quiet"]);
    let mut first = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args([
            "run",
            "suites/assignment1.yaml",
            "--out",
            d,
            "--quiet",
            "--fresh",
            "--threads",
            "1",
            // Long enough on any machine to be interrupted half-way.
            "--set",
            "repetitions=200",
            // It writes into a folder holding another suite's results on purpose.
            "--force",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let second = rlsuite(&["report", d]);
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&second.stderr).contains("another rlsuite run is writing into")
    );
    assert_eq!(rlsuite(&["report", d]).status.code(), Some(0));
}

#[test]
fn a_folder_as_suite_file_is_refused_without_reading() {
    let o = rlsuite(&["validate", "suites"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a regular file"));
}

#[cfg(unix)]
#[test]
fn a_fifo_as_suite_file_is_refused_without_blocking() {
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("s.yaml");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: creating a FIFO at a fresh path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let t = std::time::Instant::now();
    let o = rlsuite(&["validate", fifo.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a regular file"));
    assert!(t.elapsed().as_secs() < 5);
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("bom.yaml");
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("suites/quick.yaml"))
            .unwrap();
    std::fs::write(&p, format!("\u{feff}{text}")).unwrap();
    let o = rlsuite(&["validate", p.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn huge_grids_are_refused_in_milliseconds_with_their_count() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("huge.yaml");
    let values: Vec<String> = (1..=100)
        .map(|i| format!("{}", i as f64 / 1000.0))
        .collect();
    let list = format!("[{}]", values.join(", "));
    std::fs::write(
        &p,
        format!(
            "name: huge\nseed: 1\nenvironments: {{ w: {{ kind: windy_gridworld }} }}\ndefaults: {{ environment: w, timesteps: 100, repetitions: 1, policy: {{ kind: epsilon_greedy }} }}\nexperiments:\n  - id: g\n    algorithm: {{ kind: q_learning }}\n    grid:\n      algorithm.learning_rate: {list}\n      algorithm.gamma: {list}\n      policy.epsilon: {list}\n      timesteps: [100, 200, 300, 400, 500, 600, 700, 800, 900, 1000]\n"
        ),
    )
    .unwrap();
    for extra in [&[][..], &["--allow-large"][..]] {
        let t = std::time::Instant::now();
        let mut args = vec!["plan", p.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = rlsuite(&args);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("10000000 configurations"), "{err}");
        assert!(err.contains("experiments[0].grid"), "{err}");
        assert!(t.elapsed().as_millis() < 3000, "{:?}", t.elapsed());
    }
}

#[test]
fn greedy_rollouts_count_in_plan_and_threads_are_bounded() {
    let o = rlsuite(&["plan", SNAPSHOT_SUITE]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("greedy rollouts"), "{text}");
    let o = rlsuite(&["run", SNAPSHOT_SUITE, "--threads", "100000"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1..=1024"));
}

#[test]
fn a_suite_templates_folder_outside_the_suite_tree_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    for t in ["../elsewhere", "/etc"] {
        let o = rlsuite(&[
            "run",
            SNAPSHOT_SUITE,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--set",
            &format!("report.templates={t}"),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("inside the suite file's folder"), "{err}");
        assert!(!out.exists());
    }
}
