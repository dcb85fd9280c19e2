//! A newcomer's first contact with the command line: results of another suite file or of
//! other `--set` overrides are never replaced by accident, `rlsuite report` takes a
//! results file as well as its folder, and `verify` leads with what matters.

use std::process::{Command, Output};

const SUITE: &str = "tests/suites/snapshot.yaml";

fn rlsuite(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run rlsuite")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn results_of_another_suite_file_or_other_overrides_are_not_replaced_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("snapshot");
    let d = out.to_str().unwrap();
    let first = rlsuite(&["run", SUITE, "--out", d, "--quiet"]);
    assert_ne!(first.status.code(), Some(2), "{}", stderr(&first));
    let results = std::fs::read(out.join("results.json")).unwrap();

    // Other overrides: refused, saying where to write instead.
    let o = rlsuite(&[
        "run",
        SUITE,
        "--out",
        d,
        "--quiet",
        "--set",
        "repetitions=1",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("holds the results of tests/suites/snapshot.yaml (no overrides)"),
        "{e}"
    );
    assert!(e.contains("(--set repetitions=1)"), "{e}");
    assert!(
        e.contains("--out ") && e.contains("snapshot-repetitions-1"),
        "{e}"
    );
    assert!(e.contains("--force"), "{e}");

    // A copy of the suite file (same `name`): refused too.
    let copy = dir.path().join("mine.yaml");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/suites/snapshot.yaml"),
        &copy,
    )
    .unwrap();
    let o = rlsuite(&["run", copy.to_str().unwrap(), "--out", d, "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("mine"), "{}", stderr(&o));
    assert_eq!(results, std::fs::read(out.join("results.json")).unwrap());

    // The same suite and overrides rerun as usual; `--force` replaces.
    let o = rlsuite(&["run", SUITE, "--out", d, "--quiet"]);
    assert_ne!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = rlsuite(&[
        "run",
        SUITE,
        "--out",
        d,
        "--quiet",
        "--set",
        "repetitions=1",
        "--force",
    ]);
    assert_ne!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_ne!(results, std::fs::read(out.join("results.json")).unwrap());
}

#[test]
fn report_accepts_a_results_file_and_refuses_other_files_with_a_hint() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    rlsuite(&["run", SUITE, "--out", d, "--quiet"]);
    let file = dir.path().join("results.json");
    let o = rlsuite(&["report", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = rlsuite(&["report", SUITE]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("takes the output folder"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("Not a directory"), "{}", stderr(&o));
}

#[test]
fn verify_says_that_the_overrides_differ_before_recomputing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    rlsuite(&["run", SUITE, "--out", d, "--quiet"]);
    let o = rlsuite(&[
        "verify",
        SUITE,
        "--against",
        d,
        "--quiet",
        "--set",
        "repetitions=1",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[1].contains("computed with no overrides, this verification with --set repetitions=1"),
        "{out}"
    );
    // Said before recomputing anything: no run, no list of numbers.
    assert_eq!(lines.len(), 2, "{out}");
    assert!(!stderr(&o).contains("environment steps"), "{}", stderr(&o));
}

/// A `results.json` that is not a regular file (a planted FIFO) is not read: the run
/// neither hangs on it nor replaces it without `--force`.
#[cfg(unix)]
#[test]
fn a_fifo_in_place_of_the_results_is_refused_without_reading_it() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("results.json");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: plain system call on a path we own.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let start = std::time::Instant::now();
    let o = rlsuite(&[
        "run",
        SUITE,
        "--out",
        dir.path().to_str().unwrap(),
        "--quiet",
    ]);
    assert!(start.elapsed().as_secs() < 30, "the run hung on the FIFO");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
}
