//! Why a grading check's selector (`config:` or `beats:`) does not pick exactly one
//! configuration, in terms of the real cause: a misspelt parameter, a value the grid does
//! not have (or a value of the wrong type), a combination no configuration has, or too
//! few parameters to tell the configurations apart.

use crate::suite::check_form;
use crate::suite::plan::RunConfig;
use crate::suite::schema::did_you_mean;
use serde_json::Value;
use std::collections::BTreeMap;

/// The problems of `selector` over `configs` of experiment `exp`: `(key, message)`,
/// where `key` is the selector key at fault (`None`: the selector as a whole). Empty when
/// it selects exactly one configuration.
pub fn diagnose(
    configs: &[RunConfig],
    swept: &[String],
    exp: &str,
    selector: &BTreeMap<String, Value>,
) -> Vec<(Option<String>, String)> {
    let mut known: Vec<&str> = Vec::new();
    for c in configs {
        for k in c.params.keys() {
            if !known.contains(&k.as_str()) {
                known.push(k);
            }
        }
    }
    let mut out = Vec::new();
    for (k, v) in selector {
        if !known.contains(&k.as_str()) {
            let mut m = format!("unknown parameter `{k}`");
            if let Some(s) = did_you_mean(k, known.iter().copied()) {
                m.push_str(&format!(" (did you mean `{s}`?)"));
            }
            m.push_str(&format!(
                "; the parameters that vary in `{exp}` are {} (`rlsuite plan` lists every configuration)",
                list_or_none(swept)
            ));
            out.push((Some(k.clone()), m));
            continue;
        }
        let mut values: Vec<&Value> = Vec::new();
        for p in configs.iter().filter_map(|c| c.params.get(k)) {
            if !values.iter().any(|x| check_form::same_value(x, p)) {
                values.push(p);
            }
        }
        if values.iter().any(|x| check_form::same_value(x, v)) {
            continue;
        }
        let shown: Vec<String> = values.iter().map(|x| show(x)).collect();
        let kind_of = |x: &Value| match x {
            Value::Number(_) => "a number",
            Value::String(_) => "a string",
            Value::Bool(_) => "a boolean",
            _ => "a value",
        };
        let m = if !values.is_empty() && values.iter().all(|x| kind_of(x) != kind_of(v)) {
            format!(
                "expected {} (the experiment has {}), found {} {}",
                kind_of(values[0]),
                shown.join(", "),
                kind_of(v).replacen("a ", "the ", 1),
                v
            )
        } else {
            format!(
                "no configuration has {k} = {}; the experiment has {}",
                show(v),
                shown.join(", ")
            )
        };
        out.push((Some(k.clone()), m));
    }
    if !out.is_empty() {
        return out;
    }
    let picked: Vec<&RunConfig> = configs
        .iter()
        .filter(|c| check_form::matches(&c.params, selector))
        .collect();
    match picked.len() {
        1 => {}
        0 => {
            let pairs: Vec<String> = selector
                .iter()
                .map(|(k, v)| format!("{k} = {}", show(v)))
                .collect();
            out.push((
                None,
                format!(
                    "no configuration of `{exp}` has {} together; each value exists, but not in one configuration",
                    pairs.join(" and ")
                ),
            ));
        }
        n => {
            // The parameters that tell the picked configurations apart.
            let differ: Vec<String> = swept
                .iter()
                .filter(|k| !selector.contains_key(*k))
                .filter(|k| {
                    let first = picked[0].params.get(*k);
                    picked.iter().any(|c| c.params.get(*k) != first)
                })
                .cloned()
                .collect();
            out.push((
                None,
                format!(
                    "selects {n} configurations of experiment `{exp}`, expected exactly one; add {} to tell them apart",
                    if differ.is_empty() {
                        "parameters".to_string()
                    } else {
                        format!("one of {}", differ.join(", "))
                    }
                ),
            ));
        }
    }
    out
}

fn list_or_none(v: &[String]) -> String {
    if v.is_empty() {
        "no parameters".into()
    } else {
        v.join(", ")
    }
}

fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}
