//! Peak memory does not grow with the number of repetitions (issue: one-step episodes,
//! whose outcomes hold an episode record per step). Its own test binary: it reads the
//! peak resident size of its child processes, which other tests' children would blur.

use std::process::Command;

const SUITE: &str = "\
name: sg
seed: 1
environments:
  sg: {kind: grid_map, rows: ['SG']}
defaults:
  environment: sg
  algorithm: {kind: q_learning, learning_rate: 0.25}
  policy: {kind: epsilon_greedy, epsilon: 0.05}
  timesteps: 100000
  repetitions: 4
experiments:
  - id: sg
";

/// The largest peak resident size (bytes) of any child waited for so far.
fn children_peak() -> u64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) }, 0);
    u.ru_maxrss as u64 * 1024
}

#[test]
fn peak_memory_does_not_grow_with_repetitions() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("sg.yaml"), SUITE).unwrap();
    let run = |reps: u32| {
        let o = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .current_dir(d.path())
            .args([
                "run",
                "sg.yaml",
                "--quiet",
                "--threads",
                "2",
                "--allow-large",
            ])
            .args([
                "--set",
                &format!("repetitions={reps}"),
                "--out",
                &format!("o{reps}"),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        children_peak()
    };
    let small = run(4);
    // 16 times the repetitions. Holding every outcome (an episode record of 32 bytes per
    // step) would take 64 x 100 000 x 32 bytes = 200 MB more.
    let large = run(64);
    assert!(
        large < small + 40_000_000,
        "peak {small} bytes with 4 repetitions, {large} with 64"
    );
}
