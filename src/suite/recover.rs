//! Going on after schema errors, so that one pass reports every independent problem.
//!
//! A schema violation makes a part of the suite unusable: one key of `defaults`, one
//! environment, one experiment, one check, or `report`. [`Broken::classify`] names the
//! part, [`Broken::sanitize`] takes it out of the document (an experiment or check is
//! replaced by a stub that keeps its id and place), and the rest of the suite is checked
//! and expanded as usual. What depends on a broken part is not checked further, so that
//! one mistake gives one error: an experiment that inherits from broken `defaults` is
//! not told it lacks a budget, a check of a broken experiment is not evaluated, an
//! experiment using a broken environment is not told that environment is unknown.

use crate::suite::path::{Path, Seg};
use serde_json::{Map, Value};
use std::collections::BTreeSet;

/// The parts of a suite that failed the schema.
#[derive(Debug, Default)]
pub struct Broken {
    /// Keys of `defaults` with a problem.
    pub defaults: BTreeSet<String>,
    /// `defaults` itself is not a mapping.
    defaults_whole: bool,
    /// Environments with a problem, by name.
    pub environments: BTreeSet<String>,
    /// Experiments with a problem, by index.
    pub experiments: BTreeSet<usize>,
    /// Checks with a problem, by index.
    pub checks: BTreeSet<usize>,
    /// Unknown (misspelt) keys inside an experiment or an environment: only the key is
    /// taken out, and the rest of its part is checked.
    unknown: Vec<Path>,
    /// Experiments that lost a key that way: a setting they miss may be the misspelt one,
    /// so a missing setting is not reported for them.
    pub incomplete: BTreeSet<usize>,
    /// `report` has a problem (its defaults are used for the rest of the checking).
    pub report: bool,
    /// Top-level keys replaced by a placeholder (`seed`, `name`, ...) or removed (unknown).
    top: BTreeSet<String>,
    /// A problem that leaves nothing to check further (a missing required key, say).
    pub fatal: bool,
}

/// The settings of one experiment that depend on a broken part of the suite. An error in
/// one inherited setting takes out only what depends on that setting: with a misspelt
/// key in `defaults.algorithm`, the experiment's algorithm is neither checked (it would
/// lack the misspelt key) nor required, and whether it needs a policy or a budget is
/// unknown; its environment, policy and budget are still checked.
#[derive(Clone, Debug, Default)]
pub struct Excused {
    /// Any setting may be missing (`defaults` is not a mapping or has a misspelt key, or
    /// the experiment lost a misspelt key: each may have been any of them).
    pub all: bool,
    /// The settings `defaults` lost to schema errors.
    pub keys: BTreeSet<String>,
}

impl Excused {
    /// Whether a missing `setting` goes unreported (its cause is reported already).
    pub fn may_miss(&self, setting: &str) -> bool {
        self.all || self.keys.contains(setting)
    }

    /// Whether `setting` is inherited half-made from broken `defaults`: it is then not
    /// checked, and nothing that depends on it is.
    pub fn tainted(&self, setting: &str) -> bool {
        self.keys.contains(setting)
    }
}

/// Top-level scalar keys that can be replaced by a placeholder after a schema error.
const SCALARS: [&str; 4] = ["name", "title", "description", "seed"];

impl Broken {
    /// Record the part of the suite a violation at `path` (with `message`) makes unusable.
    pub fn classify(&mut self, path: &Path, message: &str, known_top: &[String]) {
        if message.starts_with("unknown key") {
            match &path.0[..] {
                [Seg::Key(e), Seg::Index(i), _, ..] if e == "experiments" => {
                    self.unknown.push(path.clone());
                    self.incomplete.insert(*i);
                    return;
                }
                [Seg::Key(e), Seg::Key(_), _, ..] if e == "environments" => {
                    self.unknown.push(path.clone());
                    return;
                }
                _ => {}
            }
        }
        match &path.0[..] {
            [Seg::Key(d)] if d == "defaults" => self.defaults_whole = true,
            [Seg::Key(d), Seg::Key(k), ..] if d == "defaults" => {
                self.defaults.insert(k.clone());
            }
            [Seg::Key(e), Seg::Key(n), ..] if e == "environments" => {
                self.environments.insert(n.clone());
            }
            [Seg::Key(e), Seg::Index(i), ..] if e == "experiments" => {
                self.experiments.insert(*i);
            }
            [Seg::Key(c), Seg::Index(i), ..] if c == "checks" => {
                self.checks.insert(*i);
            }
            [Seg::Key(r), ..] if r == "report" => self.report = true,
            [Seg::Key(k)] if SCALARS.contains(&k.as_str()) || !known_top.contains(k) => {
                self.top.insert(k.clone());
            }
            _ => self.fatal = true,
        }
    }

    /// Whether `defaults` lost any key: experiments may then miss what it would supply.
    pub fn defaults_broken(&self) -> bool {
        self.defaults_whole || !self.defaults.is_empty()
    }

    /// What experiment `index` is excused of: the settings it may miss, and those it
    /// inherits half-made from broken `defaults`.
    pub fn excused(&self, index: usize) -> Excused {
        // A misspelt key of `defaults` itself (`timestep`) may have been any setting.
        let unknown = self
            .defaults
            .iter()
            .any(|k| !crate::suite::expand::SETTINGS.contains(&k.as_str()));
        Excused {
            all: self.defaults_whole || unknown || self.incomplete.contains(&index),
            keys: self.defaults.clone(),
        }
    }

    /// Take the broken parts out of `doc` so that the rest deserialises and can be checked.
    pub fn sanitize(&self, doc: &mut Value, known_top: &[String]) {
        for p in &self.unknown {
            remove(doc, &p.0);
        }
        let Some(root) = doc.as_object_mut() else {
            return;
        };
        for k in &self.top {
            if !known_top.contains(k) {
                root.remove(k);
                continue;
            }
            let placeholder = match k.as_str() {
                "seed" => Value::from(0),
                "name" => Value::from("suite"),
                _ => Value::Null,
            };
            if placeholder.is_null() {
                root.remove(k);
            } else {
                root.insert(k.clone(), placeholder);
            }
        }
        if self.defaults_whole {
            root.remove("defaults");
        } else if let Some(d) = root.get_mut("defaults").and_then(Value::as_object_mut) {
            d.retain(|k, _| !self.defaults.contains(k));
        }
        if let Some(envs) = root.get_mut("environments").and_then(Value::as_object_mut) {
            envs.retain(|k, _| !self.environments.contains(k));
        }
        if self.report {
            root.remove("report");
        }
        if let Some(list) = root.get_mut("experiments").and_then(Value::as_array_mut) {
            for (i, e) in list.iter_mut().enumerate() {
                if self.experiments.contains(&i) {
                    *e = stub(e, "id", &format!("experiment-{i}"), &[]);
                }
            }
        }
        if let Some(list) = root.get_mut("checks").and_then(Value::as_array_mut) {
            for (i, c) in list.iter_mut().enumerate() {
                if self.checks.contains(&i) {
                    *c = stub(c, "experiment", "", &[("name", "")]);
                }
            }
        }
    }
}

/// Remove the entry at `at` (a key of a mapping) from `node`, if it is there.
fn remove(node: &mut Value, at: &[Seg]) {
    match at {
        [Seg::Key(k)] => {
            if let Some(m) = node.as_object_mut() {
                m.remove(k);
            }
        }
        [Seg::Key(k), rest @ ..] => {
            if let Some(child) = node.get_mut(k.as_str()) {
                remove(child, rest);
            }
        }
        [Seg::Index(i), rest @ ..] => {
            if let Some(child) = node.get_mut(*i) {
                remove(child, rest);
            }
        }
        [] => {}
    }
}

/// A minimal valid stand-in for a broken entry: its `key` if that is a string (else
/// `fallback`), plus `extra` fixed keys.
fn stub(v: &Value, key: &str, fallback: &str, extra: &[(&str, &str)]) -> Value {
    let mut m = Map::new();
    let kept = v
        .get(key)
        .and_then(Value::as_str)
        .unwrap_or(fallback)
        .to_string();
    m.insert(key.into(), Value::String(kept));
    for (k, x) in extra {
        m.insert((*k).into(), Value::String((*x).into()));
    }
    Value::Object(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn top() -> Vec<String> {
        [
            "name",
            "seed",
            "defaults",
            "environments",
            "experiments",
            "checks",
            "report",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    }

    #[test]
    fn broken_parts_are_taken_out_and_the_rest_kept() {
        let mut b = Broken::default();
        let p = |s: &str| Path::parse(s).unwrap();
        let unknown = "unknown key";
        b.classify(&p("defaults.timestep"), unknown, &top());
        b.classify(&p("environments.w.wind[2]"), "too short", &top());
        b.classify(&p("experiments[1].algorithm"), "expected a mapping", &top());
        b.classify(&p("experiments[0].algorithm.lerning_rate"), unknown, &top());
        b.classify(&p("checks[0].metrik"), unknown, &top());
        b.classify(&p("sed"), unknown, &top());
        assert!(!b.fatal);
        let mut doc = json!({
            "name": "n", "sed": 1, "seed": 2,
            "defaults": {"timestep": 5, "repetitions": 2},
            "environments": {"w": {"kind": "x"}, "v": {"kind": "y"}},
            "experiments": [{"id": "a", "algorithm": {"lerning_rate": 1}}, {"id": "b", "algorithm": 3}],
            "checks": [{"name": "c", "experiment": "b", "metrik": 1}]
        });
        b.sanitize(&mut doc, &top());
        assert_eq!(
            doc,
            json!({
                "name": "n", "seed": 2,
                "defaults": {"repetitions": 2},
                "environments": {"v": {"kind": "y"}},
                "experiments": [{"id": "a", "algorithm": {}}, {"id": "b"}],
                "checks": [{"name": "", "experiment": "b"}]
            })
        );
        assert!(b.defaults_broken());
        assert_eq!(b.incomplete, BTreeSet::from([0]));
    }

    #[test]
    fn a_missing_required_key_is_fatal() {
        let mut b = Broken::default();
        b.classify(&Path::root(), "missing required key `seed`", &top());
        assert!(b.fatal);
    }
}
