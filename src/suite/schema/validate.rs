//! The validator of suite values against the schema: the subset of JSON Schema that
//! schemars emits (`$ref`, `type`, `properties`, `required`, `additionalProperties`,
//! `enum`, `const`, `oneOf`/`anyOf`, `items`, `minItems`, `minimum`/`maximum`, integer
//! formats), every problem reported with its path, what was expected and what was found,
//! and a "did you mean" for misspelt keys, kinds and values.

use super::did_you_mean::did_you_mean;
use super::message::{article, describe, num, plain};
use super::resolve;
use crate::suite::path::Path;
use serde_json::{Map, Value};

/// One schema violation.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    pub path: Path,
    pub message: String,
}

/// Validate `value` against the schema node `schema` (with `$defs` resolved in `root`).
pub fn validate(
    value: &Value,
    schema: &Value,
    root: &Value,
    path: &Path,
    out: &mut Vec<Violation>,
) {
    let schema = resolve(schema, root);
    let Some(obj) = schema.as_object() else {
        return;
    };

    if let Some(alts) = obj
        .get("oneOf")
        .or_else(|| obj.get("anyOf"))
        .and_then(Value::as_array)
    {
        validate_alternatives(value, alts, root, path, out);
        return;
    }
    if let Some(c) = obj.get("const") {
        if value != c {
            out.push(Violation {
                path: path.clone(),
                message: format!("expected `{}`, found {}", plain(c), describe(value)),
            });
        }
        return;
    }
    if let Some(options) = obj.get("enum").and_then(Value::as_array) {
        if !options.contains(value) {
            let names: Vec<String> = options.iter().map(plain).collect();
            let mut message = format!(
                "expected one of {}, found {}",
                names.join(", "),
                describe(value)
            );
            if let Some(s) = value.as_str()
                && let Some(m) = did_you_mean(s, names.iter().map(String::as_str))
            {
                message = format!(
                    "unknown value `{s}` (did you mean `{m}`?); expected one of {}",
                    names.join(", ")
                );
            }
            out.push(Violation {
                path: path.clone(),
                message,
            });
        }
        return;
    }
    if let Some(t) = obj.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => vec![],
        };
        if !types.iter().any(|t| type_matches(value, t)) {
            let expected = types
                .iter()
                .filter(|t| **t != "null")
                .map(|t| article(t))
                .collect::<Vec<_>>()
                .join(" or ");
            out.push(Violation {
                path: path.clone(),
                message: format!("expected {expected}, found {}", describe(value)),
            });
            return;
        }
    }
    match value {
        Value::Object(map) => validate_object(map, obj, root, path, out),
        Value::Array(items) => {
            if let Some(min) = obj.get("minItems").and_then(Value::as_u64)
                && (items.len() as u64) < min
            {
                out.push(Violation {
                    path: path.clone(),
                    message: format!(
                        "expected at least {min} item{}, found {}",
                        if min == 1 { "" } else { "s" },
                        items.len()
                    ),
                });
            }
            if let Some(max) = obj.get("maxItems").and_then(Value::as_u64)
                && (items.len() as u64) > max
            {
                out.push(Violation {
                    path: path.clone(),
                    message: format!("expected at most {max} items, found {}", items.len()),
                });
            }
            if let Some(item_schema) = obj.get("items") {
                for (i, item) in items.iter().enumerate() {
                    validate(item, item_schema, root, &path.index(i), out);
                }
            }
        }
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(0.0);
            if let Some(min) = obj.get("minimum").and_then(Value::as_f64)
                && x < min
            {
                out.push(Violation {
                    path: path.clone(),
                    message: format!("expected a value of at least {}, found {}", num(min), n),
                });
            }
            if let Some(max) = obj.get("maximum").and_then(Value::as_f64)
                && x > max
            {
                out.push(Violation {
                    path: path.clone(),
                    message: format!("expected a value of at most {}, found {}", num(max), n),
                });
            }
            if let Some(min) = obj.get("exclusiveMinimum").and_then(Value::as_f64)
                && x <= min
            {
                out.push(Violation {
                    path: path.clone(),
                    message: format!("expected a value above {}, found {}", num(min), n),
                });
            }
            // The integer types' ranges (schemars gives unsigned types `minimum: 0`, checked
            // above, and names the width in `format` only): a value beyond its type is refused here,
            // at its path, not by the typed conversion after the schema.
            let range = match obj.get("format").and_then(Value::as_str) {
                Some("uint8") => Some((f64::NEG_INFINITY, u8::MAX as f64)),
                Some("uint16") => Some((f64::NEG_INFINITY, u16::MAX as f64)),
                Some("uint32") => Some((f64::NEG_INFINITY, u32::MAX as f64)),
                Some("int8") => Some((i8::MIN as f64, i8::MAX as f64)),
                Some("int16") => Some((i16::MIN as f64, i16::MAX as f64)),
                Some("int32") => Some((i32::MIN as f64, i32::MAX as f64)),
                _ => None,
            };
            if let Some((lo, hi)) = range {
                let bound = if x > hi {
                    Some(format!("at most {}", num(hi)))
                } else if x < lo {
                    Some(format!("at least {}", num(lo)))
                } else {
                    None
                };
                if let Some(bound) = bound {
                    out.push(Violation {
                        path: path.clone(),
                        message: format!("expected an integer of {bound}, found {n}"),
                    });
                }
            }
        }
        _ => {}
    }
}

fn validate_object(
    map: &Map<String, Value>,
    obj: &Map<String, Value>,
    root: &Value,
    path: &Path,
    out: &mut Vec<Violation>,
) {
    let props = obj.get("properties").and_then(Value::as_object);
    if let Some(required) = obj.get("required").and_then(Value::as_array) {
        for r in required.iter().filter_map(Value::as_str) {
            if !map.contains_key(r) {
                out.push(Violation {
                    path: path.clone(),
                    message: format!("missing required key `{r}`"),
                });
            }
        }
    }
    for (k, v) in map {
        match props.and_then(|p| p.get(k)) {
            Some(s) => validate(v, s, root, &path.key(k), out),
            None => match obj.get("additionalProperties") {
                Some(Value::Bool(false)) => {
                    let names: Vec<&str> = props
                        .map(|p| p.keys().map(String::as_str).collect())
                        .unwrap_or_default();
                    let mut message = format!("unknown key `{k}`");
                    if let Some(m) = did_you_mean(k, names.iter().copied()) {
                        message.push_str(&format!(" (did you mean `{m}`?)"));
                    }
                    if names.is_empty() {
                        message.push_str("; this takes no keys");
                    } else {
                        message.push_str(&format!("; expected one of {}", names.join(", ")));
                    }
                    out.push(Violation {
                        path: path.key(k),
                        message,
                    });
                }
                Some(s @ Value::Object(_)) => validate(v, s, root, &path.key(k), out),
                _ => {}
            },
        }
    }
}

/// `oneOf`/`anyOf`: a `kind`-tagged union is dispatched on its tag; `null` alternatives
/// (from `Option`) accept null; otherwise the first alternative whose type fits is used.
fn validate_alternatives(
    value: &Value,
    alts: &[Value],
    root: &Value,
    path: &Path,
    out: &mut Vec<Violation>,
) {
    let alts: Vec<&Value> = alts.iter().map(|a| resolve(a, root)).collect();
    let is_null_alt = |a: &Value| a.get("type").and_then(Value::as_str) == Some("null");
    if value.is_null() && alts.iter().any(|a| is_null_alt(a)) {
        return;
    }
    let non_null: Vec<&Value> = alts.iter().copied().filter(|a| !is_null_alt(a)).collect();
    // Tagged union on `kind`?
    let tags: Vec<Option<&str>> = non_null
        .iter()
        .map(|a| a.pointer("/properties/kind/const").and_then(Value::as_str))
        .collect();
    if !tags.is_empty() && tags.iter().all(Option::is_some) {
        let tags: Vec<&str> = tags.into_iter().flatten().collect();
        let Some(map) = value.as_object() else {
            out.push(Violation {
                path: path.clone(),
                message: format!(
                    "expected a mapping with a `kind` ({}), found {}",
                    tags.join(", "),
                    describe(value)
                ),
            });
            return;
        };
        match map.get("kind") {
            None => out.push(Violation {
                path: path.clone(),
                message: format!(
                    "missing required key `kind`; expected one of {}",
                    tags.join(", ")
                ),
            }),
            Some(Value::String(k)) => match tags.iter().position(|t| t == k) {
                Some(i) => validate(value, non_null[i], root, path, out),
                None => {
                    let mut message = format!("unknown kind `{k}`");
                    if let Some(m) = did_you_mean(k, tags.iter().copied()) {
                        message.push_str(&format!(" (did you mean `{m}`?)"));
                    }
                    message.push_str(&format!("; expected one of {}", tags.join(", ")));
                    out.push(Violation {
                        path: path.key("kind"),
                        message,
                    });
                }
            },
            Some(other) => out.push(Violation {
                path: path.key("kind"),
                message: format!("expected a string, found {}", describe(other)),
            }),
        }
        return;
    }
    // Documented enums (every alternative a `const`): one of the values.
    let consts: Vec<&Value> = non_null.iter().filter_map(|a| a.get("const")).collect();
    if !consts.is_empty() && consts.len() == non_null.len() {
        if !consts.contains(&value) {
            let names: Vec<String> = consts.iter().map(|c| plain(c)).collect();
            let mut message = match value.as_str() {
                Some(s) => format!("unknown value `{s}`"),
                None => format!("found {}", describe(value)),
            };
            if let Some(m) = value
                .as_str()
                .and_then(|s| did_you_mean(s, names.iter().map(String::as_str)))
            {
                message.push_str(&format!(" (did you mean `{m}`?)"));
            }
            message.push_str(&format!("; expected one of {}", names.join(", ")));
            out.push(Violation {
                path: path.clone(),
                message,
            });
        }
        return;
    }
    // Untagged: the first alternative that produces no violations wins; otherwise report
    // against the first alternative whose top-level type fits.
    let mut best: Option<Vec<Violation>> = None;
    for a in &non_null {
        let mut v = Vec::new();
        validate(value, a, root, path, &mut v);
        if v.is_empty() {
            return;
        }
        let fits = a
            .get("type")
            .and_then(Value::as_str)
            .is_none_or(|t| type_matches(value, t));
        if fits && best.is_none() {
            best = Some(v);
        }
    }
    match best {
        Some(v) => out.extend(v),
        None => {
            let expected: Vec<String> = non_null
                .iter()
                .filter_map(|a| a.get("type").and_then(Value::as_str))
                .map(article)
                .collect();
            out.push(Violation {
                path: path.clone(),
                message: format!(
                    "expected {}, found {}",
                    expected.join(" or "),
                    describe(value)
                ),
            });
        }
    }
}

fn type_matches(v: &Value, t: &str) -> bool {
    match t {
        "null" => v.is_null(),
        "boolean" => v.is_boolean(),
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "number" => v.is_number(),
        "integer" => {
            v.is_u64()
                || v.is_i64()
                || v.as_f64()
                    .is_some_and(|f| f.fract() == 0.0 && f.abs() < 9.0e15)
        }
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::schema::suite_schema;
    use serde_json::json;

    fn check(v: Value) -> Vec<String> {
        let root = suite_schema();
        let mut out = Vec::new();
        validate(&v, &root, &root, &Path::root(), &mut out);
        out.into_iter()
            .map(|v| format!("{}: {}", v.path, v.message))
            .collect()
    }

    #[test]
    fn a_minimal_suite_is_valid() {
        let v = json!({"name": "x", "seed": 1, "environments": {"w": {"kind": "windy_gridworld"}}, "experiments": []});
        assert_eq!(check(v), Vec::<String>::new());
    }

    #[test]
    fn reports_missing_unknown_and_misspelt() {
        let v = json!({"name": "x", "environments": {"w": {"kind": "windy_gridwrld"}}, "experiments": [{"id": "a", "algorithm": {"kind": "q_learning", "lerning_rate": 0.1}}], "sed": 2});
        let errs = check(v);
        assert!(
            errs.iter().any(|e| e == ": missing required key `seed`"),
            "{errs:?}"
        );
        assert!(
            errs.iter()
                .any(|e| e.starts_with("sed: unknown key `sed` (did you mean `seed`?)")),
            "{errs:?}"
        );
        assert!(errs.iter().any(|e| e.starts_with("environments.w.kind: unknown kind `windy_gridwrld` (did you mean `windy_gridworld`?)")), "{errs:?}");
        assert!(errs.iter().any(|e| e.starts_with("experiments[0].algorithm.lerning_rate: unknown key `lerning_rate` (did you mean `learning_rate`?)")), "{errs:?}");
    }

    #[test]
    fn reports_wrong_types() {
        let v = json!({"name": "x", "seed": "one", "environments": {}, "experiments": {}});
        let errs = check(v);
        assert!(
            errs.contains(&"seed: expected an integer, found the string `one`".to_string()),
            "{errs:?}"
        );
        assert!(
            errs.contains(&"experiments: expected a list, found a mapping".to_string()),
            "{errs:?}"
        );
    }
}
