//! MDPs read from files (`tabular_mdp: { from }`): a model exported by `rlsuite
//! export-model` and read back is the same environment (the same exact model and start
//! distribution, the same numbers from the same seed: Q-tables, rewards, episodes, DP
//! values), its own export is the file byte for byte, and each kind of bad file is
//! refused with a message that names the file and the place in it.

use crate::common::rlsuite;
use rlsuite::error::Error;
use rlsuite::exec::executor::run_repetition;
use rlsuite::suite::{LoadOptions, load_plan};
use std::path::Path;

/// A suite on environment `fl` with a DP experiment and a learner (episodes capped at
/// 100 steps, Gymnasium's 4x4 limit, written out so both suites have the same budget).
fn suite(env: &str) -> String {
    format!(
        "name: m\nseed: 7\nenvironments:\n  fl: {env}\nexperiments:\n  - id: dp\n    environment: fl\n    algorithm: {{ kind: q_value_iteration, gamma: 0.99, threshold: 0.000001, max_sweeps: 10000 }}\n  - id: learn\n    environment: fl\n    algorithm: {{ kind: q_learning, learning_rate: 0.1, gamma: 0.99 }}\n    policy: {{ kind: epsilon_greedy, epsilon: 0.1 }}\n    timesteps: 3000\n    max_episode_length: 100\n    repetitions: 2\n"
    )
}

fn export(dir: &Path, suite: &str, format: &str) -> Vec<u8> {
    let o = rlsuite(
        dir,
        &[
            "export-model",
            suite,
            "--environment",
            "fl",
            "--format",
            format,
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o.stdout
}

fn plan(dir: &Path, name: &str) -> rlsuite::suite::plan::Plan {
    load_plan(dir.join(name).to_str().unwrap(), &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Every repetition of every configuration of `b` run with the seeds of `a`'s, and the
/// models and start distributions, are identical.
fn same_numbers(a: &rlsuite::suite::plan::Plan, b: &rlsuite::suite::plan::Plan, what: &str) {
    let mut compared = 0;
    for (ea, eb) in a.experiments.iter().zip(&b.experiments) {
        for (ca, cb) in ea.configs.iter().zip(&eb.configs) {
            let (ma, sa) = ca.environment.model_and_starts();
            let (mb, sb) = cb.environment.model_and_starts();
            assert_eq!(format!("{ma:?}"), format!("{mb:?}"), "{what}: models");
            assert_eq!(sa, sb, "{what}: start distributions");
            // The same seeds: the file-based configuration under the other's identity.
            let mut cb = cb.clone();
            cb.canonical = ca.canonical.clone();
            for rep in 0..ca.repetitions {
                let x = run_repetition(a.suite.seed, &ea.id, ca, rep);
                let y = run_repetition(a.suite.seed, &ea.id, &cb, rep);
                assert_eq!(x, y, "{what}: {} repetition {rep}", ea.id);
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 3, "{what}");
}

#[test]
fn exported_models_read_back_give_identical_numbers_and_export_identically() {
    for (name, env) in [
        (
            "frozen_lake",
            "{ kind: frozen_lake, map_name: \"4x4\", is_slippery: true }",
        ),
        // 300 start states: the start distribution's order and probabilities carry over.
        ("taxi", "{ kind: taxi }"),
        ("blackjack", "{ kind: blackjack, sab: true }"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("a.yaml"), suite(env)).unwrap();
        let json = export(d, "a.yaml", "gymnasium-json");
        let csv = export(d, "a.yaml", "csv");
        std::fs::create_dir(d.join("models")).unwrap();
        std::fs::write(d.join("models/fl.json"), &json).unwrap();
        std::fs::write(d.join("models/fl.csv"), &csv).unwrap();
        let mut written = suite("{ kind: tabular_mdp, from: models/fl.json }");
        // Gymnasium's time limits are not the file's: the suite says them.
        if name != "frozen_lake" {
            written = written.replace("max_episode_length: 100", "max_episode_length: 200");
            std::fs::write(
                d.join("a.yaml"),
                suite(env).replace("max_episode_length: 100", "max_episode_length: 200"),
            )
            .unwrap();
        }
        std::fs::write(d.join("b.yaml"), &written).unwrap();
        std::fs::write(d.join("c.yaml"), written.replace("fl.json", "fl.csv")).unwrap();
        let a = plan(d, "a.yaml");
        for (file, bytes, format) in [("b.yaml", &json, "gymnasium-json"), ("c.yaml", &csv, "csv")]
        {
            same_numbers(&a, &plan(d, file), &format!("{name} {file}"));
            // The file-based environment exports as the file it was read from.
            assert!(
                export(d, file, format) == *bytes,
                "{name}: the export of {file} differs from the file"
            );
        }
    }
}

#[test]
fn the_dp_values_of_a_suite_on_a_model_file_are_those_of_the_environment() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("a.yaml"),
        suite("{ kind: frozen_lake, map_name: \"4x4\" }"),
    )
    .unwrap();
    std::fs::write(d.join("fl.json"), export(d, "a.yaml", "gymnasium-json")).unwrap();
    std::fs::write(
        d.join("b.yaml"),
        suite("{ kind: tabular_mdp, from: fl.json }"),
    )
    .unwrap();
    let mut dp = Vec::new();
    for s in ["a", "b"] {
        let o = rlsuite(d, &["run", &format!("{s}.yaml"), "--out", s, "--quiet"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join(s).join("results.json")).unwrap())
                .unwrap();
        let mut e = r["experiments"][0]["configs"][0]["dp"].clone();
        // Rollouts are seeded from the configuration's identity, and only a grid has a
        // layout: the rest is the model's.
        for k in [
            "avg_reward_per_step_rollouts",
            "rollout_steps",
            "rollouts_agree",
            "layout",
        ] {
            e.as_object_mut().unwrap().remove(k);
        }
        dp.push(serde_json::to_string(&e).unwrap());
    }
    assert!(dp[0].len() > 100, "{}", dp[0]);
    assert_eq!(dp[0], dp[1]);
    // The optimal start value every FrozenLake tutorial quotes (gamma 0.99).
    assert!(dp[0].contains("0.542"), "{}", &dp[0][..200]);
}

/// The problems of loading `suite` in `d`: (suite path, message) of each.
fn refused(d: &Path, suite: &str) -> Vec<(String, String)> {
    std::fs::write(d.join("s.yaml"), suite).unwrap();
    match load_plan(d.join("s.yaml").to_str().unwrap(), &LoadOptions::default()) {
        Ok(_) => panic!("accepted: {suite}"),
        Err(Error::Invalid(ds)) => ds.into_iter().map(|x| (x.path, x.message)).collect(),
        Err(e) => panic!("{e}"),
    }
}

fn one_env(from: &str) -> String {
    suite(&format!("{{ kind: tabular_mdp, from: \"{from}\" }}"))
}

#[test]
fn bad_model_files_are_refused_with_their_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = r#"{"P": {"0": {"0": [[0.5, 0, -1, false], [0.5, 1, 1.0, true]], "1": [[1.0, 1, 0, true]]}, "1": {"0": [[1.0, 1, 0, true]], "1": [[1.0, 1, 0, true]]}}, "start": {"0": 1.0}}"#;
    let header = "state,action,probability,next_state,reward,terminal\n";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "bad.json",
            good.replace("]]}}", "]]}}}"),
            "bad.json:1:149: not the JSON expected: expected the end of the file after the value, found `,`",
        ),
        (
            "gap.json",
            good.replace(
                r#""1": [[1.0, 1, 0, true]]}, "1""#,
                r#""2": [[1.0, 1, 0, true]]}, "1""#,
            ),
            "gap.json:1:63: at `P.0`: expected actions numbered 0 .. 1",
        ),
        (
            "sum.json",
            good.replace("0.5, 1, 1.0", "0.4, 1, 1.0"),
            "sum.json:1:19: at `P.0.0`: the probabilities of action 0 in state 0 sum to 0.9, expected 1",
        ),
        (
            "range.json",
            good.replace("[0.5, 0, -1, false]", "[0.5, 9, -1, false]"),
            "range.json:1:26: at `P.0.0[0]`: next state 9 is out of range: the states are 0 .. 1",
        ),
        (
            "nostart.json",
            good.replace(r#", "start": {"0": 1.0}"#, ""),
            "nostart.json:1:1: missing field `start`",
        ),
        (
            "field.csv",
            format!("{header},,1,0,,\n0,0,1,0,-1,maybe\n"),
            "field.csv:3:12: `terminal` expected true or false, found `maybe`",
        ),
        (
            "header.csv",
            "s,a,p,next,r,done\n0,0,1,0,0,false\n".into(),
            "header.csv:1:1: expected the header `state,action,probability,next_state,reward,terminal`",
        ),
        (
            "terminated.csv",
            format!("{header},,1,0,,\n0,0,0.5,1,0,true\n0,0,0.5,1,0,false\n"),
            "terminated.csv:4:13: says `terminated` false for next state 1, but state 1 is terminal",
        ),
    ];
    for (name, text, needle) in &cases {
        std::fs::write(d.join(name), text).unwrap();
        let ps = refused(d, &one_env(name));
        assert!(
            ps.iter().any(|(p, m)| p == "environments.fl.from"
                && m.contains(&format!("model file `{name}`"))
                && m.contains(needle)),
            "{name}: {needle:?} not in {ps:?}"
        );
    }
    // Outside the folder, through a link, a folder, too large, not a model format.
    std::fs::create_dir(d.join("sub")).unwrap();
    std::fs::write(d.join("ok.json"), good).unwrap();
    std::os::unix::fs::symlink(d.join("ok.json"), d.join("link.json")).unwrap();
    std::os::unix::fs::symlink(d, d.join("sub/up")).unwrap();
    let big = std::fs::File::create(d.join("big.json")).unwrap();
    big.set_len(rlsuite::suite::limits::MAX_MODEL_FILE_BYTES + 1)
        .unwrap();
    for (from, needle) in [
        (
            "../ok.json",
            "expected a path inside the suite's folder, found `../ok.json`",
        ),
        (
            "/etc/passwd.json",
            "expected a path relative to the suite's folder",
        ),
        (
            "link.json",
            "`link.json` is a symbolic link, and links are not followed",
        ),
        ("sub/up/ok.json", "`sub/up` is a symbolic link"),
        ("missing.json", "cannot read the model file `missing.json`"),
        ("big.json", "a model file may have at most 67108864"),
        (
            "ok.txt",
            "expected a `.json` file (Gymnasium's P) or a `.csv` file",
        ),
    ] {
        let ps = refused(d, &one_env(from));
        assert!(
            ps.iter()
                .any(|(p, m)| p == "environments.fl.from" && m.contains(needle)),
            "{from}: {needle:?} not in {ps:?}"
        );
    }
    // The good file is accepted, and `states` beside `from` is not.
    std::fs::write(d.join("g.yaml"), one_env("ok.json")).unwrap();
    plan(d, "g.yaml");
    let ps = refused(
        d,
        &suite(
            "{ kind: tabular_mdp, from: ok.json, start: A, states: [{ name: A, terminal: true }] }",
        ),
    );
    assert!(
        ps.iter()
            .any(|(p, m)| p == "environments.fl.states" && m.contains("not both")),
        "{ps:?}"
    );
    assert!(
        ps.iter()
            .any(|(p, m)| p == "environments.fl.start" && m.contains("remove `start`")),
        "{ps:?}"
    );
}

#[test]
fn editing_the_model_file_changes_the_cache_key_and_the_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = r#"{"P": {"0": {"0": [[0.5, 0, -1, false], [0.5, 1, 1.0, true]]}, "1": {"0": [[1.0, 1, 0, true]]}}, "start": {"0": 1.0}}"#;
    std::fs::write(d.join("m.json"), good).unwrap();
    std::fs::write(d.join("s.yaml"), one_env("m.json")).unwrap();
    let key = |d: &Path| {
        let p = plan(d, "s.yaml");
        let c = &p.experiments[1].configs[0];
        (c.cache_identity().into_owned(), c.canonical.clone())
    };
    let before = key(d);
    std::fs::write(d.join("m.json"), good.replace("-1", "-2")).unwrap();
    let after = key(d);
    // The file's content is the environment's identity (`model_files_limits.rs`).
    assert_ne!(before.0, after.0);
    assert_ne!(before.1, after.1);
    assert!(before.0.contains("\nmodel="), "{}", before.0);
}

#[test]
fn the_committed_model_files_are_what_export_model_writes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (format, ext) in [("gymnasium-json", "json"), ("csv", "csv")] {
        let o = rlsuite(
            root,
            &[
                "export-model",
                "suites/gymnasium_toy_text.yaml",
                "--environment",
                "frozen_lake_4x4",
                "--format",
                format,
            ],
        );
        assert!(o.status.success());
        let file = root.join(format!("suites/models/frozen_lake_4x4.{ext}"));
        assert!(
            std::fs::read(&file).unwrap() == o.stdout,
            "{} is stale: rewrite it with `cargo run -- export-model suites/gymnasium_toy_text.yaml --environment frozen_lake_4x4 --format {format}`",
            file.display()
        );
    }
}
