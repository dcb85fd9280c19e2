//! `rlsuite verify`: compare results on disk with a fresh run of the suite.

use crate::analysis::Results;
use crate::error::{Error, Result};
use serde_json::Value;
use std::path::Path;

/// At most this many number differences are listed (a screenful), then a count.
const MAX_LISTED: usize = 20;

/// The differences between `results` and `dir/results.json`, as readable lines
/// (`experiments[1].configs[0].metrics.final_mean: expected 0.52, found 0.61`).
/// Empty when they are identical.
///
/// The suite file's name and the command line (`file`, `command`) say how the suite was
/// invoked, not what it computed, and are not compared; the suite's digest is.
pub fn compare(results: &Results, dir: &Path) -> Result<Vec<String>> {
    let mut found = read_results(dir)?;
    // The large DP tables as results.json names them: by file and digest.
    let (named, _) = crate::report::tables::attach(results);
    let mut expected =
        serde_json::to_value(named.as_ref()).map_err(|e| Error::Internal(e.to_string()))?;
    for v in [&mut found, &mut expected] {
        if let Some(m) = v.as_object_mut() {
            m.remove("file");
            m.remove("command");
        }
    }
    // What matters first: the results may come from another suite or other overrides, and
    // then every number differing is a consequence, not a reproducibility failure.
    let mut out = suite_differences(&expected, &found);
    for v in [&mut found, &mut expected] {
        if let Some(m) = v.as_object_mut() {
            for k in ["digest", "overrides"] {
                if !out.is_empty() {
                    m.remove(k);
                }
            }
        }
    }
    let mut numbers = Vec::new();
    diff(&expected, &found, String::new(), &mut numbers);
    // Name the configuration (for a class of agents: the agent) each difference is in.
    for line in &mut numbers {
        if let Some(label) = config_label(results, line) {
            line.push_str(&format!(" ({label})"));
        }
    }
    // A summary line per agent whose results changed, before the numbers.
    let mut per_agent: Vec<(String, usize)> = Vec::new();
    for line in &numbers {
        if let Some(a) = agent_of(results, line) {
            match per_agent.iter_mut().find(|(x, _)| *x == a) {
                Some((_, n)) => *n += 1,
                None => per_agent.push((a, 1)),
            }
        }
    }
    for (a, n) in per_agent {
        let s = if n == 1 { "" } else { "s" };
        out.push(format!("agent {a}: {n} difference{s}"));
    }
    let total = numbers.len();
    if total > MAX_LISTED {
        numbers.truncate(MAX_LISTED);
        numbers.push(format!(
            "... and {} more ({total} differences in all)",
            total - MAX_LISTED
        ));
    } else if total > 1 {
        numbers.push(format!("({total} differences in all)"));
    }
    out.extend(numbers);
    Ok(out)
}

/// The label of the configuration a difference's path `experiments[i].configs[j]...` is in.
fn config_label<'a>(results: &'a Results, line: &str) -> Option<&'a str> {
    let rest = line.strip_prefix("experiments[")?;
    let (i, rest) = rest.split_once(']')?;
    let rest = rest.strip_prefix(".configs[")?;
    let (j, _) = rest.split_once(']')?;
    let e = results.experiments.get(i.parse::<usize>().ok()?)?;
    Some(e.configs.get(j.parse::<usize>().ok()?)?.label.as_str())
}

/// The agent a difference's path is about: the agent of a configuration of external
/// agents, of a row of the grading table, or of a per-agent check.
fn agent_of(results: &Results, line: &str) -> Option<String> {
    let index = |rest: &str| -> Option<(usize, String)> {
        let (i, tail) = rest.split_once(']')?;
        Some((i.parse().ok()?, tail.to_string()))
    };
    if let Some(rest) = line.strip_prefix("experiments[") {
        let (i, rest) = index(rest)?;
        let (j, _) = index(rest.strip_prefix(".configs[")?)?;
        let c = results.experiments.get(i)?.configs.get(j)?;
        let command: Vec<String> = c
            .params
            .get("algorithm.command")?
            .as_array()?
            .iter()
            .map(|x| x.as_str().map(str::to_string))
            .collect::<Option<_>>()?;
        return Some(crate::run::algo::external::agent_name(&command));
    }
    if let Some(rest) = line.strip_prefix("checks[") {
        let (k, _) = index(rest)?;
        return results.checks.get(k)?.agent.clone();
    }
    let g = results.grading.as_ref()?;
    for field in ["cells", "passed", "earned"] {
        if let Some(rest) = line.strip_prefix(&format!("grading.{field}[")) {
            let (i, _) = index(rest)?;
            return g.agents.get(i).cloned();
        }
    }
    None
}

/// Sentences for differences of the suite itself (file digest, `--set` overrides, name,
/// seed, crate version): expected is the fresh run, found the results on disk.
fn suite_differences(expected: &Value, found: &Value) -> Vec<String> {
    let get = |v: &Value, k: &str| v.get(k).cloned().unwrap_or(Value::Null);
    let mut out = Vec::new();
    let list = |v: &Value| match v.as_array() {
        Some(a) if !a.is_empty() => a
            .iter()
            .map(|x| format!("--set {}", x.as_str().unwrap_or_default()))
            .collect::<Vec<_>>()
            .join(" "),
        _ => "no overrides".to_string(),
    };
    let (eo, fo) = (get(expected, "overrides"), get(found, "overrides"));
    if eo != fo {
        out.push(format!(
            "the results on disk were computed with {}, this verification with {}: pass the same --set options to compare like with like",
            list(&fo),
            list(&eo)
        ));
    }
    let (ed, fd) = (get(expected, "digest"), get(found, "digest"));
    if ed != fd {
        out.push(format!(
            "the suite file is not the one the results on disk were computed from (its SHA-256 is {}, theirs {}): verify with that suite file, or rerun `rlsuite run` to refresh the results; the number differences below follow from this",
            short(&ed),
            short(&fd)
        ));
    }
    for (k, what) in [
        ("suite", "suite name"),
        ("seed", "seed"),
        ("rlsuite_version", "rlsuite version"),
    ] {
        let (e, f) = (get(expected, k), get(found, k));
        if e != f {
            out.push(format!(
                "the {what} differs: expected {}, found {}",
                short(&e),
                short(&f)
            ));
        }
    }
    out
}

/// Before recomputing anything: the sentence saying that `dir`'s results were computed
/// with other overrides (`--set`, `--agents`) than `overrides`, if they were (`None`
/// when they match or the results record none).
pub fn other_overrides(overrides: &[String], dir: &Path) -> Result<Option<String>> {
    let found = read_results(dir)?;
    let ours = serde_json::json!({ "overrides": overrides });
    let Some(theirs) = found.get("overrides") else {
        return Ok(None);
    };
    let theirs = serde_json::json!({ "overrides": theirs });
    Ok(suite_differences(&ours, &theirs).into_iter().next())
}

/// Read `dir/results.json` as JSON (a usage error when missing or unreadable).
pub fn read_results(dir: &Path) -> Result<Value> {
    let file = dir.join("results.json");
    // A FIFO, a device or a huge file is refused without reading it.
    if let Ok(m) = std::fs::metadata(&file)
        && (!m.is_file() || m.len() > crate::report::MAX_RESULTS_BYTES)
    {
        return Err(Error::Usage(format!(
            "cannot read {}: not a regular file of at most {} bytes",
            file.display(),
            crate::report::MAX_RESULTS_BYTES
        )));
    }
    let text = std::fs::read_to_string(&file)
        .map_err(|e| Error::Usage(format!("cannot read {}: {e}", file.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::Usage(format!("{}: not a results file: {e}", file.display())))
}

fn diff(expected: &Value, found: &Value, path: String, out: &mut Vec<String>) {
    let at = |p: &str| {
        if p.is_empty() {
            "(root)".to_string()
        } else {
            p.to_string()
        }
    };
    match (expected, found) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match b.get(k) {
                    Some(vb) => diff(va, vb, p, out),
                    None => out.push(format!("{}: missing (expected {})", p, short(va))),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                out.push(format!("{p}: unexpected key"));
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                out.push(format!(
                    "{}: expected {} items, found {}",
                    at(&path),
                    a.len(),
                    b.len()
                ));
            }
            for (i, (va, vb)) in a.iter().zip(b).enumerate() {
                diff(va, vb, format!("{path}[{i}]"), out);
            }
        }
        (a, b) if a == b => {}
        (Value::String(a), Value::String(b)) => {
            // Where two strings part: the character and a little of each from there.
            let at_char = a.chars().zip(b.chars()).take_while(|(x, y)| x == y).count();
            let from = |s: &str| s.chars().skip(at_char).take(40).collect::<String>();
            out.push(format!(
                "{}: the strings differ from character {}: expected {:?}, found {:?}",
                at(&path),
                at_char + 1,
                from(a),
                from(b)
            ));
        }
        (a, b) => out.push(format!(
            "{}: expected {}, found {}",
            at(&path),
            short(a),
            short(b)
        )),
    }
}

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(57).collect::<String>())
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn suite_differences_come_first_in_sentences() {
        let e = json!({"digest": "aa", "overrides": ["repetitions=2"], "seed": 1});
        let f = json!({"digest": "bb", "overrides": [], "seed": 1});
        let out = suite_differences(&e, &f);
        assert_eq!(out.len(), 2, "{out:?}");
        assert!(
            out[0]
                .contains("computed with no overrides, this verification with --set repetitions=2")
        );
        assert!(out[1].contains("not the one the results on disk were computed from"));
    }

    #[test]
    fn strings_say_where_they_part_and_long_values_are_cut_at_characters() {
        let mut out = Vec::new();
        diff(
            &json!({"m": "agent failed: ε at line 3"}),
            &json!({"m": "agent failed: ε at line 4"}),
            String::new(),
            &mut out,
        );
        assert_eq!(
            out,
            ["m: the strings differ from character 25: expected \"3\", found \"4\""]
        );
        let long = json!("ε".repeat(100));
        assert_eq!(short(&long).chars().count(), 60);
    }

    #[test]
    fn lists_changed_missing_and_extra_values() {
        let mut out = Vec::new();
        diff(
            &json!({"a": [1, 2], "b": {"c": 0.5}, "d": 1}),
            &json!({"a": [1, 3], "b": {"c": 0.5}, "e": 1}),
            String::new(),
            &mut out,
        );
        assert_eq!(
            out,
            vec![
                "a[1]: expected 2, found 3",
                "d: missing (expected 1)",
                "e: unexpected key"
            ]
        );
    }
}
