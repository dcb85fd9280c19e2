//! The JSON schema of suite files, generated from the Rust types, and the lookups into it.
//!
//! [`suite_schema`] is what `rlsuite schema` prints and `suites/schema.json` holds;
//! [`strict_schema`] is what an expanded configuration obeys. The schema is then used as
//! data: `validate.rs` checks a value against it (the subset of JSON Schema that schemars
//! emits), `message.rs` words what was expected and found, `integralize.rs` reads
//! whole-number floats as the integers it asks for, and `did_you_mean.rs` finds the name
//! a misspelt key or kind most likely meant.

mod did_you_mean;
mod integralize;
mod message;
mod validate;

pub use did_you_mean::did_you_mean;
pub use integralize::integralize;
pub use message::describe;
pub use validate::{Violation, validate};

use crate::suite::model::SuiteFile;
use serde_json::Value;

/// The schema of suite files.
///
/// In a file, an environment, algorithm or policy need not list every parameter its kind
/// requires: a grid or `--set` may supply it. So this schema requires only `kind` in
/// those specs; each expanded configuration is then checked against [`strict_schema`].
pub fn suite_schema() -> Value {
    let mut schema = strict_schema();
    if let Some(defs) = schema.get_mut("$defs").and_then(Value::as_object_mut) {
        for def in ["EnvSpec", "AlgorithmSpec", "PolicySpec"] {
            let alts = defs
                .get_mut(def)
                .and_then(|d| d.get_mut("oneOf"))
                .and_then(Value::as_array_mut);
            for alt in alts.into_iter().flatten() {
                if let Some(req) = alt.get_mut("required").and_then(Value::as_array_mut) {
                    req.retain(|r| r == "kind");
                }
            }
        }
    }
    schema
}

/// The schema exactly as generated from the types: what a complete configuration obeys.
pub fn strict_schema() -> Value {
    let schema = schemars::schema_for!(SuiteFile);
    serde_json::to_value(schema).expect("schemas serialise")
}

/// The schema as committed in `suites/schema.json`: pretty JSON with a trailing newline.
pub fn suite_schema_text() -> String {
    let mut s = serde_json::to_string_pretty(&suite_schema()).expect("schemas serialise");
    s.push('\n');
    s
}

fn resolve<'a>(schema: &'a Value, root: &'a Value) -> &'a Value {
    let mut s = schema;
    for _ in 0..32 {
        match s.get("$ref").and_then(Value::as_str) {
            Some(r) => match r.strip_prefix('#') {
                Some(ptr) => match root.pointer(ptr) {
                    Some(t) => s = t,
                    None => return s,
                },
                None => return s,
            },
            None => return s,
        }
    }
    s
}

/// The schema of a `$defs` entry.
pub fn definition<'a>(root: &'a Value, name: &str) -> Option<&'a Value> {
    root.get("$defs").and_then(|d| d.get(name))
}

/// The parameter names a tagged variant accepts (its properties other than `kind`).
pub fn variant_keys(root: &Value, def: &str, kind: &str) -> Option<Vec<String>> {
    let def = definition(root, def)?;
    let alts = def.get("oneOf").and_then(Value::as_array)?;
    let alt = alts
        .iter()
        .map(|a| resolve(a, root))
        .find(|a| a.pointer("/properties/kind/const").and_then(Value::as_str) == Some(kind))?;
    Some(
        alt.get("properties")?
            .as_object()?
            .keys()
            .filter(|k| *k != "kind")
            .cloned()
            .collect(),
    )
}
