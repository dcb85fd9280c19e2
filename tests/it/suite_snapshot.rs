//! Snapshot tests of a whole run: the Markdown report, the HTML report and results.json
//! of `tests/suites/snapshot.yaml` (a suite that runs in well under a second). Any change
//! to a number or the layout shows up as a reviewable diff (`cargo insta review`).

use std::process::Command;

fn run_snapshot_suite() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .args(["run", "tests/suites/snapshot.yaml", "--quiet", "--out"])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    // One of the suite's checks is meant to fail, so the run exits 1.
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn read(dir: &tempfile::TempDir, name: &str) -> String {
    std::fs::read_to_string(dir.path().join(name)).unwrap()
}

#[test]
fn snapshot_suite_outputs() {
    let dir = run_snapshot_suite();
    insta::assert_snapshot!("report_md", read(&dir, "report.md"));
    insta::assert_snapshot!("report_html", read(&dir, "report.html"));
    insta::assert_snapshot!("results_json", read(&dir, "results.json"));
    insta::assert_snapshot!("curves_csv", read(&dir, "curves.csv"));
}
