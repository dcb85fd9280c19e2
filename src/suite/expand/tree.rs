//! JSON trees addressed by suite paths: a value set at a path (mappings made on the
//! way), and a tree flattened into dotted paths.

use crate::suite::path::Seg;
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// Set a value at a path, creating mappings on the way (indices must exist).
pub fn set_path(root: &mut Map<String, Value>, at: &[Seg], value: Value) -> bool {
    let Some((Seg::Key(first), rest)) = at.split_first() else {
        return false;
    };
    if rest.is_empty() {
        root.insert(first.clone(), value);
        return true;
    }
    let entry = root
        .entry(first.clone())
        .or_insert_with(|| Value::Object(Map::new()));
    set_in(entry, rest, value)
}

fn set_in(node: &mut Value, at: &[Seg], value: Value) -> bool {
    let Some((seg, rest)) = at.split_first() else {
        *node = value;
        return true;
    };
    match seg {
        Seg::Key(k) => {
            if !node.is_object() {
                *node = Value::Object(Map::new());
            }
            let m = node.as_object_mut().expect("object");
            let child = m.entry(k.clone()).or_insert(Value::Null);
            if rest.is_empty() {
                *child = value;
                true
            } else {
                set_in(child, rest, value)
            }
        }
        Seg::Index(i) => match node.as_array_mut().and_then(|a| a.get_mut(*i)) {
            Some(child) => set_in(child, rest, value),
            None => false,
        },
    }
}

/// Flatten a JSON tree into dotted paths; arrays stay values.
pub fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                flatten(&format!("{prefix}.{k}"), c, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}
