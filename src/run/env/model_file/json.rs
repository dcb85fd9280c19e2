//! The JSON form of a model file: Gymnasium's `P` with its start ([`super`]).

use super::{Loc, Raw, RawOut, state_index};
use std::collections::BTreeMap;

/// `[probability, next, reward, terminated]`.
type JsonOutcome = (f64, u64, f64, bool);

/// The model of a JSON file, as read.
pub(super) fn read(bytes: &[u8]) -> Result<Raw, String> {
    use serde::Deserialize;
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct File {
        #[serde(rename = "P")]
        p: BTreeMap<String, BTreeMap<String, Vec<JsonOutcome>>>,
        start: serde_json::Value,
        #[serde(default)]
        n_states: Option<u64>,
        #[serde(default)]
        n_actions: Option<u64>,
        #[serde(default)]
        #[allow(dead_code)]
        environment: Option<String>,
    }
    let f: File = serde_json::from_slice(bytes).map_err(|e| {
        let m = e.to_string();
        if m.contains("missing field") || m.contains("unknown field") {
            format!("{m}; expected an object with `P` (Gymnasium's `env.unwrapped.P`) and `start`, and optionally `n_states`, `n_actions`, `environment`")
        } else {
            format!("not the JSON expected: {m}")
        }
    })?;
    let n = f.p.len();
    if n == 0 {
        return Err("`P` is empty: expected at least one state".into());
    }
    state_index(n as u64 - 1, "the number of states", "`P`")?;
    let mut states: Vec<Option<Vec<Vec<RawOut>>>> = (0..n).map(|_| None).collect();
    for (key, actions) in f.p {
        let s = index_key(&key, n, "`P`", "state")?;
        let mut by_action: Vec<Option<Vec<RawOut>>> = (0..actions.len()).map(|_| None).collect();
        let k = actions.len();
        for (akey, outs) in actions {
            let a = index_key(&akey, k, &format!("`P.{s}`"), "action")?;
            by_action[a] = Some(
                outs.into_iter()
                    .enumerate()
                    .map(|(i, (p, next, r, term))| RawOut {
                        p,
                        next,
                        r,
                        term,
                        at: Loc::Json(s, a, i),
                    })
                    .collect(),
            );
        }
        states[s] = Some(
            by_action
                .into_iter()
                .map(Option::unwrap_or_default)
                .collect(),
        );
    }
    let states: Vec<Vec<Vec<RawOut>>> = states.into_iter().map(Option::unwrap_or_default).collect();
    if let Some(ns) = f.n_states
        && ns != n as u64
    {
        return Err(format!("`n_states` is {ns} but `P` has {n} states"));
    }
    if let Some(na) = f.n_actions {
        let widest = states.iter().map(Vec::len).max().unwrap_or(0);
        if na != widest as u64 {
            return Err(format!(
                "`n_actions` is {na} but the widest state of `P` has {widest} actions"
            ));
        }
    }
    let start = match &f.start {
        serde_json::Value::Object(m) => {
            let mut v = Vec::with_capacity(m.len());
            for (key, p) in m {
                let s = key
                    .parse::<u64>()
                    .ok()
                    .filter(|_| key.bytes().all(|b| b.is_ascii_digit()))
                    .ok_or_else(|| {
                        format!(
                            "`start`: expected state numbers as keys, found `{}`",
                            crate::text::visible(key, false)
                        )
                    })?;
                let at = Loc::Start(state_index(s, "start state", "`start`")?);
                let p = p
                    .as_f64()
                    .ok_or_else(|| format!("`start.{key}`: expected a probability, found {p}"))?;
                v.push((s, p, at));
            }
            v
        }
        serde_json::Value::Array(a) => {
            if a.len() != n {
                return Err(format!(
                    "`start`: a list of probabilities has one per state: expected {n}, found {}",
                    a.len()
                ));
            }
            let mut v = Vec::new();
            for (s, p) in a.iter().enumerate() {
                let p = p
                    .as_f64()
                    .ok_or_else(|| format!("`start[{s}]`: expected a probability, found {p}"))?;
                if p != 0.0 {
                    v.push((s as u64, p, Loc::Start(s)));
                }
            }
            v
        }
        other => {
            return Err(format!(
                "`start`: expected an object `{{\"state\": probability}}` or a list of one probability per state, found {other}"
            ));
        }
    };
    Ok(Raw {
        states,
        start,
        widest_for_empty: false,
    })
}

/// The index of key `key` of an object of `len` entries numbered `0 .. len-1`.
fn index_key(key: &str, len: usize, at: &str, what: &str) -> Result<usize, String> {
    match key.parse::<usize>() {
        Ok(i) if i < len && key.bytes().all(|b| b.is_ascii_digit()) && i.to_string() == key => {
            Ok(i)
        }
        _ => Err(format!(
            "{at}: expected {what}s numbered 0 .. {} (one key each), found the key `{}`{}",
            len.saturating_sub(1),
            crate::text::visible(key, false),
            if key.parse::<usize>().is_ok() {
                format!(
                    ": one is missing (with {len} keys the last would be {})",
                    len.saturating_sub(1)
                )
            } else {
                String::new()
            }
        )),
    }
}
