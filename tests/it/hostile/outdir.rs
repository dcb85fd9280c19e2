//! Output folders holding the user's own files: nothing of them is ever deleted or
//! replaced, by `run`, `run --force`, `report`, a killed run or `cache prune`; a folder
//! that is not rlsuite's is refused before any work without `--force`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub(crate) const SUITE: &str = r#"name: t
seed: 1
environments:
  c: { kind: grid_map, rows: ["....", "SCCG"], step_reward: -1 }
defaults:
  environment: c
  policy: { kind: epsilon_greedy, epsilon: 0.1 }
  timesteps: 300
  repetitions: 2
report: { points: 10 }
experiments:
  - id: dp
    algorithm: { kind: q_value_iteration, rollout_episodes: 5, rollout_max_length: 50 }
  - id: td
    algorithm: { kind: q_learning, learning_rate: 0.5 }
"#;

pub(crate) fn bin(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsuite"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

pub(crate) fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every entry under `dir`, not following symlinks: bytes, `<dir>`, or a link's target.
pub(crate) fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(base).unwrap().to_path_buf();
            let t = e.file_type().unwrap();
            if t.is_symlink() {
                let mut v = b"link:".to_vec();
                v.extend(
                    std::fs::read_link(&p)
                        .unwrap()
                        .as_os_str()
                        .as_encoded_bytes(),
                );
                out.insert(rel, v);
            } else if t.is_dir() {
                out.insert(rel, b"<dir>".to_vec());
                walk(base, &p, out);
            } else {
                out.insert(rel, std::fs::read(&p).unwrap_or_default());
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

/// Every entry of `before` is in `after` with the same bytes.
pub(crate) fn kept(
    before: &BTreeMap<PathBuf, Vec<u8>>,
    after: &BTreeMap<PathBuf, Vec<u8>>,
) -> Result<(), String> {
    let lost: Vec<_> = before
        .iter()
        .filter(|(p, b)| after.get(*p) != Some(*b))
        .map(|(p, _)| p.display().to_string())
        .collect();
    if lost.is_empty() {
        Ok(())
    } else {
        Err(format!("changed or lost: {lost:?}"))
    }
}

/// A user's folder: files, folders and symlinks of a shape (relative path, content;
/// `@victim/...` makes a symlink to the victim folder).
struct Shape {
    name: &'static str,
    entries: &'static [(&'static str, &'static str)],
    /// Whether some entry is in the way of rlsuite's outputs (then even `--force` is
    /// refused).
    in_the_way: bool,
}

const SHAPES: &[Shape] = &[
    Shape {
        name: "plain files with rlsuite's names",
        entries: &[
            ("report.md", "# my report"),
            ("curves.csv", "a,b\n1,2\n"),
            ("report.html", "<p>mine</p>"),
        ],
        in_the_way: true,
    },
    Shape {
        name: "a results.json that is not rlsuite's",
        entries: &[("results.json", "{\"mine\": true}")],
        in_the_way: true,
    },
    Shape {
        name: "folders and files named like staging and temporaries",
        entries: &[
            (".generation-0123/MANIFEST", "report.md\nfigures/\n"),
            (".generation-0123/report.md", "mine"),
            (".generation-x/notes", "mine"),
            (".report.md.tmp-0123456789abcdef0123456789abcdef", "mine"),
            (".results.json.tmp-1", "mine"),
            (".probe.tmp-x", "mine"),
        ],
        in_the_way: false,
    },
    Shape {
        name: "figures of the user's, nested",
        entries: &[
            ("figures/mine.svg", "<svg/>"),
            ("figures/td-one.svg", "<svg>mine</svg>"),
            ("figures/sub/deep.svg", "<svg/>"),
        ],
        in_the_way: false,
    },
    Shape {
        name: "a figure of the user's at the name of one of rlsuite's",
        entries: &[("figures/td-1.svg", "<svg>mine</svg>")],
        in_the_way: true,
    },
    Shape {
        name: "symlinks to files outside",
        entries: &[
            ("link.txt", "@victim/secret.txt"),
            ("figures/dp-1.svg", "@victim/a.svg"),
            ("report.md", "@victim/secret.txt"),
        ],
        in_the_way: true,
    },
    Shape {
        name: "a .cache folder of the user's with a symlink in it",
        entries: &[(".cache/packs", "@victim"), (".cache/notes.txt", "mine")],
        in_the_way: false,
    },
    Shape {
        name: "a .cache symlink",
        entries: &[(".cache", "@victim"), ("notes.txt", "mine")],
        in_the_way: false,
    },
    Shape {
        name: "a figures symlink and a .lock of the user's",
        entries: &[("figures", "@victim"), (".lock", "my lock")],
        in_the_way: true,
    },
];

/// A sandbox: `work/s.yaml`, `victim/` with files, `work/out` with the shape.
fn sandbox(shape: &Shape) -> (tempfile::TempDir, PathBuf, PathBuf, PathBuf) {
    let root = tempfile::tempdir().unwrap();
    let work = root.path().join("work");
    let victim = root.path().join("victim");
    let out = work.join("out");
    for d in [&work, &victim, &out] {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(work.join("s.yaml"), SUITE).unwrap();
    std::fs::write(victim.join("secret.txt"), "secret").unwrap();
    std::fs::write(victim.join("a.svg"), "victim").unwrap();
    for (rel, content) in shape.entries {
        let p = out.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        if let Some(t) = content.strip_prefix("@victim/") {
            std::os::unix::fs::symlink(victim.join(t), &p).unwrap();
        } else if *content == "@victim" {
            std::os::unix::fs::symlink(&victim, &p).unwrap();
        } else {
            std::fs::write(&p, content).unwrap();
        }
    }
    (root, work, victim, out)
}

#[test]
fn a_folder_of_the_users_is_refused_and_nothing_of_it_is_ever_replaced() {
    let mut failures = Vec::new();
    for shape in SHAPES {
        let (_root, work, victim, out) = sandbox(shape);
        let (before, victims) = (tree(&out), tree(&victim));
        let o = out.to_str().unwrap();
        let check = |failures: &mut Vec<String>, what: &str, o: &Output, want_refused: bool| {
            let code = o.status.code();
            let e = err(o);
            if e.contains("panicked") {
                failures.push(format!("{}: {what}: panic: {e}", shape.name));
            }
            if want_refused && (code != Some(2) || !e.contains("out")) {
                failures.push(format!(
                    "{}: {what}: not refused ({code:?}): {e}",
                    shape.name
                ));
            }
            if let Err(m) = kept(&before, &tree(&out)).and(kept(&victims, &tree(&victim))) {
                failures.push(format!("{}: {what}: {m}; stderr: {e}", shape.name));
            }
        };
        // Without --force: refused before any work, and nothing is created.
        let r = bin(&work, &["run", "s.yaml", "--out", o, "--quiet"]);
        check(&mut failures, "run", &r, true);
        if tree(&out) != before {
            failures.push(format!(
                "{}: run: created something though refused",
                shape.name
            ));
        }
        if !["did not write", "not an rlsuite cache", "cache folder"]
            .iter()
            .any(|m| err(&r).contains(m))
        {
            failures.push(format!(
                "{}: run: the message says not what the folder holds: {}",
                shape.name,
                err(&r)
            ));
        }
        // With --force: written beside, or refused when a file is in the way.
        let f = bin(&work, &["run", "s.yaml", "--out", o, "--quiet", "--force"]);
        let cache_refused =
            err(&f).contains("not an rlsuite cache") || err(&f).contains("cache folder");
        check(
            &mut failures,
            "run --force",
            &f,
            shape.in_the_way || cache_refused,
        );
        if !shape.in_the_way && !cache_refused && f.status.code() != Some(0) {
            failures.push(format!("{}: run --force failed: {}", shape.name, err(&f)));
        }
        if f.status.code() == Some(0) {
            // Again (now an rlsuite folder), `report`, and a prune of its cache.
            check(
                &mut failures,
                "run again",
                &bin(&work, &["run", "s.yaml", "--out", o, "--quiet"]),
                false,
            );
            check(&mut failures, "report", &bin(&work, &["report", o]), false);
            let c = out.join(".cache");
            let p = bin(
                &work,
                &["cache", "prune", "s.yaml", "--cache", c.to_str().unwrap()],
            );
            check(&mut failures, "cache prune", &p, false);
            if !out.join("results.json").is_file() {
                failures.push(format!("{}: no results written", shape.name));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn report_keeps_the_users_figures_and_asks_before_replacing_an_edited_report() {
    let (_root, work, _victim, out) = sandbox(&SHAPES[0]);
    std::fs::remove_dir_all(&out).unwrap();
    let o = out.to_str().unwrap();
    assert_eq!(
        bin(&work, &["run", "s.yaml", "--out", o, "--quiet"])
            .status
            .code(),
        Some(0)
    );
    let user: &[(&str, &str)] = &[
        ("figures/mine.svg", "<svg>mine</svg>"),
        ("figures/notes/a.txt", "mine"),
        ("notes.md", "mine"),
        (".generation-1/report.md", "mine"),
        (".x.tmp-1", "mine"),
    ];
    for (rel, c) in user {
        std::fs::create_dir_all(out.join(rel).parent().unwrap()).unwrap();
        std::fs::write(out.join(rel), c).unwrap();
    }
    let before = tree(&out);
    let r = bin(&work, &["report", o]);
    assert_eq!(r.status.code(), Some(0), "{}", err(&r));
    kept(&before, &tree(&out)).unwrap();
    // A report.md edited by hand is the user's now: `report` asks for --force.
    std::fs::write(out.join("report.md"), "my notes on the results").unwrap();
    for args in [
        &["report", o][..],
        &["run", "s.yaml", "--out", o, "--quiet"][..],
    ] {
        let r = bin(&work, args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", err(&r));
        assert!(
            err(&r).contains("report.md") && err(&r).contains("--force"),
            "{}",
            err(&r)
        );
        assert_eq!(
            std::fs::read(out.join("report.md")).unwrap(),
            b"my notes on the results"
        );
    }
    let r = bin(&work, &["report", o, "--force"]);
    assert_eq!(r.status.code(), Some(0), "{}", err(&r));
    assert_ne!(
        std::fs::read(out.join("report.md")).unwrap(),
        b"my notes on the results"
    );
    let mut before = before;
    before.remove(Path::new("report.md"));
    kept(&before, &tree(&out)).unwrap();
}

#[test]
fn a_killed_run_loses_nothing_of_the_users() {
    let shape = &SHAPES[3];
    for delay_ms in [30u64, 120, 300, 700] {
        let (_root, work, _victim, out) = sandbox(shape);
        let before = tree(&out);
        let o = out.to_str().unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_rlsuite"))
            .current_dir(&work)
            .args([
                "run",
                "s.yaml",
                "--out",
                o,
                "--quiet",
                "--force",
                "--threads",
                "1",
            ])
            .args([
                "--set",
                "repetitions=40",
                "--set",
                "defaults.timesteps=20000",
            ])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
        kept(&before, &tree(&out)).unwrap_or_else(|m| panic!("killed at {delay_ms} ms: {m}"));
        // The next run recovers and finishes; the user's files are still there.
        let r = bin(
            &work,
            &[
                "run",
                "s.yaml",
                "--out",
                o,
                "--quiet",
                "--force",
                "--set",
                "repetitions=60",
            ],
        );
        assert_eq!(r.status.code(), Some(0), "{}", err(&r));
        kept(&before, &tree(&out)).unwrap_or_else(|m| panic!("after the next run: {m}"));
        assert!(!out.join(".rlsuite/staging").exists());
    }
}

#[test]
fn a_run_in_which_a_configuration_failed_says_so_and_exits_4() {
    // External agents that fail in several ways, in a suite without checks, beside one
    // built-in learner that works.
    let agents = [
        ("exits at once", r#"[sh, -c, "exit 5"]"#),
        ("answers nonsense", r#"[sh, -c, "echo nonsense; sleep 1"]"#),
        ("never answers", r#"[sh, -c, "sleep 3"]"#),
    ];
    for (what, command) in agents {
        let root = tempfile::tempdir().unwrap();
        let suite = format!(
            "name: f\nseed: 1\nenvironments:\n  w: {{kind: windy_gridworld}}\ndefaults:\n  environment: w\n  timesteps: 100\n  repetitions: 2\n  policy: {{kind: epsilon_greedy, epsilon: 0.1}}\nexperiments:\n  - id: agent\n    algorithm: {{kind: external, command: {command}, timeout: 0.5}}\n  - id: builtin\n    algorithm: {{kind: q_learning, learning_rate: 0.5}}\n"
        );
        std::fs::write(root.path().join("s.yaml"), suite).unwrap();
        let o = bin(root.path(), &["run", "s.yaml", "--out", "out", "--quiet"]);
        let e = err(&o);
        assert_eq!(o.status.code(), Some(4), "{what}: {e}");
        assert!(e.contains("configuration failed: agent /"), "{what}: {e}");
        assert!(e.contains("1 configuration failed"), "{what}: {e}");
        // The report is written all the same, and says why.
        let md = std::fs::read_to_string(root.path().join("out/report.md")).unwrap();
        assert!(md.contains("failed"), "{what}: {md}");
    }
}

#[test]
fn a_folder_written_before_manifests_is_rlsuites_by_its_results_and_nothing_more() {
    let (_root, work, _victim, out) = sandbox(&SHAPES[0]);
    std::fs::remove_dir_all(&out).unwrap();
    let o = out.to_str().unwrap();
    assert_eq!(
        bin(&work, &["run", "s.yaml", "--out", o, "--quiet"])
            .status
            .code(),
        Some(0)
    );
    // As an earlier version left it: no .rlsuite/, an empty .lock; and files of the user's.
    std::fs::remove_dir_all(out.join(".rlsuite")).unwrap();
    std::fs::write(out.join(".lock"), "").unwrap();
    std::fs::write(out.join("figures/mine.svg"), "<svg>mine</svg>").unwrap();
    std::fs::write(out.join("notes.md"), "mine").unwrap();
    let mine = tree(&out)
        .into_iter()
        .filter(|(p, _)| p.ends_with("mine.svg") || p.ends_with("notes.md"))
        .collect();
    for args in [
        &["report", o][..],
        &["run", "s.yaml", "--out", o, "--quiet"][..],
    ] {
        let r = bin(&work, args);
        assert_eq!(r.status.code(), Some(0), "{args:?}: {}", err(&r));
        kept(&mine, &tree(&out)).unwrap();
        assert!(out.join(".rlsuite/manifest").is_file());
        std::fs::remove_dir_all(out.join(".rlsuite")).unwrap();
    }
    // A results.json that is not rlsuite's makes the folder someone else's.
    std::fs::write(out.join("results.json"), "{\"mine\": 1}").unwrap();
    let r = bin(&work, &["report", o]);
    assert_eq!(r.status.code(), Some(2), "{}", err(&r));
    assert!(err(&r).contains("invalid results file"), "{}", err(&r));
}
