//! `rlsuite export-model`: the exported model of a Gymnasium environment is Gymnasium's
//! own `P` (the committed fixtures, duplicates merged), and the CSV form lists the same
//! outcomes as the JSON form.

use crate::common::rlsuite;
use serde_json::Value;
use std::collections::BTreeMap;

fn export(env: &str, format: &str) -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = rlsuite(
        root,
        &[
            "export-model",
            "suites/gymnasium_toy_text.yaml",
            "--environment",
            env,
            "--format",
            format,
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// `(next, reward bits, terminated) -> probability` of one `(s, a)`, duplicates summed in
/// the order given.
fn merged(outcomes: &[Value]) -> BTreeMap<(u64, u64, bool), f64> {
    let mut m = BTreeMap::new();
    for o in outcomes {
        let key = (
            o[1].as_u64().unwrap(),
            o[2].as_f64().unwrap().to_bits(),
            o[3].as_bool().unwrap(),
        );
        *m.entry(key).or_insert(0.0) += o[0].as_f64().unwrap();
    }
    m
}

#[test]
fn the_exported_model_is_gymnasiums_p_table() {
    let fixtures: Value = serde_json::from_slice(
        &std::fs::read(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/gymnasium.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let variant = |name: &str| {
        fixtures["variants"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["name"] == name)
            .unwrap()
            .clone()
    };
    for (env, name) in [
        ("frozen_lake_4x4", "frozen_lake_4x4_slippery"),
        ("taxi", "taxi"),
    ] {
        let ours: Value = serde_json::from_str(&export(env, "gymnasium-json")).unwrap();
        let theirs = variant(name);
        let n = theirs["n_states"].as_u64().unwrap() as usize;
        assert_eq!(ours["n_states"].as_u64().unwrap() as usize, n, "{env}");
        let mut compared = 0;
        for s in 0..n {
            for (a, outcomes) in theirs["P"][s].as_array().unwrap().iter().enumerate() {
                let mine = ours["P"][s.to_string()][a.to_string()].as_array().unwrap();
                // A terminal state of rlsuite's: its self-loop, as Gymnasium writes it.
                if mine.len() == 1 && mine[0][3] == true && mine[0][1] == s {
                    continue;
                }
                let (x, y) = (merged(mine), merged(outcomes.as_array().unwrap()));
                assert_eq!(x, y, "{env}: P[{s}][{a}]");
                compared += 1;
            }
        }
        assert!(
            compared >= n,
            "{env}: only {compared} (state, action) pairs compared"
        );
    }
}

#[test]
fn the_csv_form_lists_the_json_forms_outcomes() {
    let json: Value = serde_json::from_str(&export("frozen_lake_8x8", "gymnasium-json")).unwrap();
    let csv = export("frozen_lake_8x8", "csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("state,action,probability,next_state,reward,terminal")
    );
    let mut from_csv: BTreeMap<(String, String), Vec<Value>> = BTreeMap::new();
    let mut start = serde_json::Map::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 6, "{l}");
        if f[0].is_empty() && f[1].is_empty() {
            start.insert(f[3].into(), f[2].parse::<f64>().unwrap().into());
            continue;
        }
        from_csv
            .entry((f[0].into(), f[1].into()))
            .or_default()
            .push(serde_json::json!([
                f[2].parse::<f64>().unwrap(),
                f[3].parse::<u64>().unwrap(),
                f[4].parse::<f64>().unwrap(),
                f[5] == "true"
            ]));
    }
    let mut from_json = BTreeMap::new();
    for (s, actions) in json["P"].as_object().unwrap() {
        for (a, outcomes) in actions.as_object().unwrap() {
            let o = outcomes.as_array().unwrap();
            let self_loop =
                o.len() == 1 && o[0][3] == true && o[0][1].as_u64() == s.parse::<u64>().ok();
            if !self_loop {
                from_json.insert((s.clone(), a.clone()), o.clone());
            }
        }
    }
    assert_eq!(from_csv, from_json);
    assert_eq!(Value::Object(start), json["start"]);
}

#[test]
fn an_unknown_environment_names_those_there_are() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = rlsuite(
        root,
        &[
            "export-model",
            "suites/assignment1.yaml",
            "--environment",
            "nope",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--environment nope") && err.contains("windy"),
        "{err}"
    );
}
