//! The limits of model files (`tabular_mdp: { from }`), each refused or accepted as a
//! class: a JSON key given twice at any level is refused at the second, naming the
//! first; every JSON content error names the line and column of the offending value;
//! nesting 100 000 deep is refused by the binary at once, not by a crash; CSV fields may
//! be quoted (RFC 4180); and the identity of a file-based environment, hence its seeds,
//! is the file's content, not its path.

use crate::common::rlsuite;
use rlsuite::error::Error;
use rlsuite::suite::{LoadOptions, load_plan};
use std::path::Path;

/// A suite on the model file `from`: a DP experiment and a learner with 2 repetitions.
fn suite(from: &str) -> String {
    format!(
        "name: m\nseed: 11\nenvironments:\n  fl: {{ kind: tabular_mdp, from: \"{from}\" }}\nexperiments:\n  - id: dp\n    environment: fl\n    algorithm: {{ kind: q_value_iteration, gamma: 0.9, threshold: 0.000001, max_sweeps: 1000 }}\n  - id: learn\n    environment: fl\n    algorithm: {{ kind: q_learning, learning_rate: 0.1, gamma: 0.9 }}\n    policy: {{ kind: epsilon_greedy, epsilon: 0.1 }}\n    timesteps: 2000\n    max_episode_length: 50\n    repetitions: 2\n"
    )
}

/// A three-state chain as `json.dump(..., indent=2)` writes it: from 0 and 1, action 0
/// moves right with probability 0.8 (else stays), action 1 stays; state 2 is terminal.
const CHAIN: &str = r#"{
  "P": {
    "0": {
      "0": [[0.8, 1, 0.0, false], [0.2, 0, 0.0, false]],
      "1": [[1.0, 0, 0.0, false]]
    },
    "1": {
      "0": [[0.8, 2, 1.0, true], [0.2, 1, 0.0, false]],
      "1": [[1.0, 1, 0.0, false]]
    },
    "2": {
      "0": [[1.0, 2, 0.0, true]],
      "1": [[1.0, 2, 0.0, true]]
    }
  },
  "start": {"0": 1.0}
}
"#;

/// The messages of refusing the suite `s.yaml` on the model file `name` holding `text`,
/// at the suite path `environments.fl.from`.
fn refusal(d: &Path, name: &str, text: &str) -> String {
    std::fs::write(d.join(name), text).unwrap();
    std::fs::write(d.join("s.yaml"), suite(name)).unwrap();
    match load_plan(d.join("s.yaml").to_str().unwrap(), &LoadOptions::default()) {
        Ok(_) => panic!("accepted {name}: {text}"),
        Err(Error::Invalid(ds)) => {
            let at: Vec<_> = ds
                .iter()
                .filter(|x| x.path == "environments.fl.from")
                .map(|x| x.message.clone())
                .collect();
            assert!(!at.is_empty(), "{ds:?}");
            at.join("\n")
        }
        Err(e) => panic!("{e}"),
    }
}

/// `CHAIN` with the first `from` replaced by `to`.
fn chain(from: &str, to: &str) -> String {
    assert!(CHAIN.contains(from), "{from}");
    CHAIN.replacen(from, to, 1)
}

#[test]
fn the_chain_is_a_valid_model() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("c.json"), CHAIN).unwrap();
    std::fs::write(dir.path().join("s.yaml"), suite("c.json")).unwrap();
    let p = load_plan(
        dir.path().join("s.yaml").to_str().unwrap(),
        &LoadOptions::default(),
    )
    .unwrap();
    let (m, starts) = p.experiments[0].configs[0].environment.model_and_starts();
    assert_eq!(starts, vec![(0, 1.0)]);
    assert_eq!(m.outcomes(1, 0)[0].prob, 0.8);
}

#[test]
fn a_json_key_given_twice_is_refused_at_the_second_naming_the_first() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (what, from, to, message) in [
        // `"P": {"0": {...}, "0": {...}}`: serde_json would have kept the last.
        (
            "a state",
            "    \"2\": {",
            "    \"0\": {",
            "dup.json:11:5: at `P`: key \"0\" appears twice, first at line 3, column 5",
        ),
        (
            "an action",
            "      \"1\": [[1.0, 1, 0.0, false]]",
            "      \"0\": [[1.0, 1, 0.0, false]]",
            "dup.json:9:7: at `P.1`: key \"0\" appears twice, first at line 8, column 7",
        ),
        (
            "a top-level key",
            "  \"start\": {\"0\": 1.0}\n",
            "  \"start\": {\"0\": 1.0},\n  \"start\": {\"1\": 1.0}\n",
            "dup.json:17:3: key \"start\" appears twice, first at line 16, column 3",
        ),
        (
            "a start state",
            "{\"0\": 1.0}",
            "{\"0\": 0.5, \"0\": 0.5}",
            "dup.json:16:23: at `start`: key \"0\" appears twice, first at line 16, column 13",
        ),
    ] {
        let m = refusal(d, "dup.json", &chain(from, to));
        assert_eq!(m, format!("model file `dup.json`: {message}"), "{what}");
    }
}

#[test]
fn every_json_content_error_names_the_line_and_column_of_its_value() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (from, to, message) in [
        // A probability out of range (the action's sum too, at its list).
        (
            "[[0.8, 2, 1.0, true]",
            "[[1.8, 2, 1.0, true]",
            "m.json:8:14: at `P.1.0[0]`: expected a probability in [0, 1], found 1.8; m.json:8:12: at `P.1.0`: the probabilities of action 0 in state 1 sum to 2",
        ),
        // A next state out of range.
        (
            "[0.2, 1, 0.0, false]]",
            "[0.2, 3, 0.0, false]]",
            "m.json:8:40: at `P.1.0[1]`: next state 3 is out of range: the states are 0 .. 2",
        ),
        // A reward that is not finite after reading (1e400 is infinite).
        (
            "[0.8, 2, 1.0, true]",
            "[0.8, 2, 1e400, true]",
            "m.json:8:22: at `P.1.0[0]`: expected a finite reward of magnitude at most 1e12, found inf",
        ),
        // `terminated` against the other outcomes into the same state.
        (
            "[[1.0, 1, 0.0, false]]\n    },\n    \"2\"",
            "[[1.0, 2, 0.0, false]]\n    },\n    \"2\"",
            "m.json:9:27: at `P.1.1[0]`: says `terminated` false for next state 2, but state 2 is terminal",
        ),
        // Wrong types, at the value.
        (
            "[0.2, 0, 0.0, false]",
            "[0.2, \"0\", 0.0, false]",
            "m.json:4:41: at `P.0.0[1][1]`: expected a next state (a whole number >= 0), found a string",
        ),
        (
            "[0.2, 0, 0.0, false]",
            "[0.2, 0, null, false]",
            "m.json:4:44: at `P.0.0[1][2]`: expected a reward, found null",
        ),
        (
            "\"1\": [[1.0, 0, 0.0, false]]",
            "\"1\": {\"x\": 1}",
            "m.json:5:12: at `P.0.1`: expected a list of outcomes",
        ),
        (
            "\"start\": {\"0\": 1.0}",
            "\"start\": {\"0\": \"1\"}",
            "m.json:16:18: at `start.0`: expected a probability, found a string",
        ),
        // A start state out of range, and the start's sum.
        (
            "{\"0\": 1.0}",
            "{\"0\": 0.5, \"7\": 0.5}",
            "m.json:16:23: at `start.7`: start state 7 is out of range: the states are 0 .. 2",
        ),
        (
            "{\"0\": 1.0}",
            "{\"0\": 0.25}",
            "m.json:16:12: the start probabilities sum to 0.25, expected 1",
        ),
        // Keys that are not the states' numbers.
        (
            "    \"2\": {",
            "    \"02\": {",
            "m.json:11:5: at `P`: expected states numbered 0 .. 2 (one key each), found the key `02`",
        ),
        // Syntax, as before, now with its place.
        (
            "false]],\n      \"1\"",
            "false]]\n      \"1\"",
            "m.json:5:7: not the JSON expected: expected `,` or `}`, found `\"`",
        ),
    ] {
        let m = refusal(d, "m.json", &chain(from, to));
        assert!(
            m.starts_with("model file `m.json`: ") && m.contains(message),
            "{message:?} not in {m:?}"
        );
    }
}

#[test]
fn nesting_100000_deep_is_refused_by_the_binary_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let deep = format!("{}0{}", "[".repeat(100_000), "]".repeat(100_000));
    for (name, text, message) in [
        (
            "top.json",
            deep.clone(),
            "top.json:1:1: expected an object with `P`",
        ),
        (
            "outcome.json",
            CHAIN.replacen("[[0.8, 1, 0.0, false]", &format!("[{deep}"), 1),
            "outcome.json:4:14: at `P.0.0[0][0]`: expected a probability, found a list",
        ),
        (
            "start.json",
            CHAIN.replacen("{\"0\": 1.0}", &deep, 1),
            "start.json:16:13: at `start[0]`: expected a probability, found a list",
        ),
    ] {
        std::fs::write(d.join(name), &text).unwrap();
        std::fs::write(d.join("s.yaml"), suite(name)).unwrap();
        let t = std::time::Instant::now();
        let o = rlsuite(d, &["validate", "s.yaml"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(message), "{name}: {message:?} not in {err}");
        assert!(t.elapsed().as_secs_f64() < 10.0, "{name}");
    }
}

/// Every field of an exported CSV quoted: `"`, doubled for a quote inside (none here).
fn quote_all(csv: &str) -> String {
    csv.lines()
        .map(|l| {
            l.split(',')
                .map(|f| format!("\"{}\"", f.replace('"', "\"\"")))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect::<Vec<_>>()
        .join("\r\n")
        + "\r\n"
}

#[test]
fn quoted_csv_fields_give_the_same_model_as_unquoted_ones() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("a.yaml"),
        suite("x").replace(
            "{ kind: tabular_mdp, from: \"x\" }",
            "{ kind: frozen_lake, map_name: \"4x4\", is_slippery: true }",
        ),
    )
    .unwrap();
    let o = rlsuite(
        d,
        &[
            "export-model",
            "a.yaml",
            "--environment",
            "fl",
            "--format",
            "csv",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plain = String::from_utf8(o.stdout).unwrap();
    let quoted = quote_all(&plain);
    assert!(quoted.starts_with("\"state\",\"action\",") && quoted.contains(",\"\",\"\"\r\n"));
    let mut got = Vec::new();
    for (name, text) in [("plain.csv", &plain), ("quoted.csv", &quoted)] {
        std::fs::write(d.join(name), text).unwrap();
        std::fs::write(d.join("s.yaml"), suite(name)).unwrap();
        let p = load_plan(d.join("s.yaml").to_str().unwrap(), &LoadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (m, s) = p.experiments[0].configs[0].environment.model_and_starts();
        got.push((format!("{m:?}"), s));
    }
    assert!(got[0].0.len() > 1000);
    assert_eq!(got[0], got[1]);
    // A closing quote left out: the field runs on to the next quote, and the text after
    // it is refused at its place, naming where the field's quote opened.
    let third = "\"0.3333333333333333\"";
    let (line, text) = quoted
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(third))
        .unwrap();
    let col = text.find(third).unwrap() + 1;
    let cut = quoted.replacen(third, &third[..third.len() - 1], 1);
    let m = refusal(d, "cut.csv", &cut);
    let after = col + third.len() + 1;
    assert!(
        m.contains(&format!(
            "cut.csv:{}:{after}: expected `,` or the end of the line after the closing quote of the field opened at line {}, column {col}",
            line + 1,
            line + 1
        )),
        "{m}"
    );
    // A quote never closed: refused at its opening.
    let lines = quoted.lines().count();
    let m = refusal(d, "open.csv", &format!("{quoted}\"0,0,1,0,0,false\r\n"));
    assert!(
        m.contains(&format!(
            "open.csv:{}:1: the quote opened here is not closed",
            lines + 1
        )),
        "{m}"
    );
}

/// `results.json` of running `s.yaml` in `d` on the model file `from`.
fn results(d: &Path, from: &str, out: &str) -> String {
    std::fs::write(d.join("s.yaml"), suite(from)).unwrap();
    let o = rlsuite(d, &["run", "s.yaml", "--out", out, "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(d.join(out).join("results.json")).unwrap()
}

#[test]
fn a_model_file_is_identified_by_its_content_not_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("models/moved")).unwrap();
    std::fs::write(d.join("models/a.json"), CHAIN).unwrap();
    let a = results(d, "models/a.json", "ra");
    // Moved and renamed: the same bytes but for the path the results name.
    std::fs::rename(d.join("models/a.json"), d.join("models/moved/b.json")).unwrap();
    let b = results(d, "models/moved/b.json", "rb");
    assert!(a.contains("models/a.json") && b.contains("models/moved/b.json"));
    // The suite's own digest differs with its text (it names the path); the rest is the
    // same bytes.
    let without_suite_digest = |r: &str| -> String {
        r.lines()
            .filter(|l| !l.starts_with("  \"digest\": "))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        a.lines().count(),
        without_suite_digest(&a).lines().count() + 1
    );
    assert_eq!(
        without_suite_digest(&a.replace("models/a.json", "models/moved/b.json")),
        without_suite_digest(&b)
    );
    // One probability changed: other numbers (and other configuration ids).
    std::fs::write(
        d.join("models/a.json"),
        CHAIN.replacen(
            "[[0.8, 1, 0.0, false], [0.2, 0",
            "[[0.7, 1, 0.0, false], [0.3, 0",
            1,
        ),
    )
    .unwrap();
    let c = results(d, "models/a.json", "rc");
    assert_ne!(a, c);
    let ids = |r: &str| -> Vec<String> {
        let v: serde_json::Value = serde_json::from_str(r).unwrap();
        v["experiments"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|e| e["configs"].as_array().unwrap().iter())
            .map(|c| c["id"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(ids(&a), ids(&b));
    assert!(ids(&a).iter().zip(ids(&c)).all(|(x, y)| *x != y));
    // The learner's seeds are the content's: its returns differ with the model.
    let returns = |r: &str| {
        let v: serde_json::Value = serde_json::from_str(r).unwrap();
        v["experiments"][1]["configs"][0]["metrics"].to_string()
    };
    assert_ne!(returns(&a), returns(&c));
}

#[test]
fn the_seeds_of_a_model_file_come_from_its_digest() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("a.json"), CHAIN).unwrap();
    std::fs::write(d.join("s.yaml"), suite("a.json")).unwrap();
    let p = load_plan(d.join("s.yaml").to_str().unwrap(), &LoadOptions::default()).unwrap();
    let c = &p.experiments[1].configs[0];
    let digest = rlsuite::suite::seed::sha256_hex(CHAIN.as_bytes());
    assert!(
        c.canonical
            .contains(&format!("\"environment.from\":\"sha256:{digest}\"")),
        "{}",
        c.canonical
    );
    assert!(!c.canonical.contains("a.json"), "{}", c.canonical);
    // The results still name the file as the suite wrote it.
    assert_eq!(c.params["environment.from"], "a.json");
}
