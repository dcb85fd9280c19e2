//! Whole-number floats read as the integers the schema asks for, before validation.

use super::resolve;
use super::validate::validate;
use crate::suite::path::Path;
use serde_json::Value;

/// Whole-number floats (`timesteps: 2e4`, `repetitions: 1e1`) where the schema asks for
/// an integer become integers, so the typed suite reads them; floats where a number is
/// allowed stay floats (the canonical parameters, hence seeds, are unchanged), and a
/// float that is not whole is left for [`validate`] to report at its line. Alternatives
/// (`oneOf`, `anyOf`) follow the first one the value satisfies.
pub fn integralize(value: &mut Value, schema: &Value, root: &Value) {
    let schema = resolve(schema, root);
    let Some(obj) = schema.as_object() else {
        return;
    };
    if let Some(alts) = obj
        .get("oneOf")
        .or_else(|| obj.get("anyOf"))
        .and_then(Value::as_array)
    {
        for alt in alts {
            let mut vs = Vec::new();
            validate(value, alt, root, &Path::root(), &mut vs);
            if vs.is_empty() {
                integralize(value, alt, root);
                return;
            }
        }
        return;
    }
    let types: Vec<&str> = match obj.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(a)) => a.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    };
    match value {
        Value::Number(n) if types.contains(&"integer") && !types.contains(&"number") => {
            if let Some(f) = n.as_f64().filter(|_| n.is_f64())
                && f.fract() == 0.0
                && f.abs() < 9.0e15
            {
                *value = if f >= 0.0 {
                    Value::from(f as u64)
                } else {
                    Value::from(f as i64)
                };
            }
        }
        Value::Object(map) => {
            let props = obj.get("properties").and_then(Value::as_object);
            let extra = obj.get("additionalProperties").filter(|a| a.is_object());
            for (k, v) in map.iter_mut() {
                if let Some(s) = props.and_then(|p| p.get(k)).or(extra) {
                    integralize(v, s, root);
                }
            }
        }
        Value::Array(items) => match obj.get("items") {
            Some(Value::Array(each)) => {
                for (v, s) in items.iter_mut().zip(each) {
                    integralize(v, s, root);
                }
            }
            Some(s) => {
                for v in items.iter_mut() {
                    integralize(v, s, root);
                }
            }
            None => {
                if let Some(each) = obj.get("prefixItems").and_then(Value::as_array) {
                    for (v, s) in items.iter_mut().zip(each) {
                        integralize(v, s, root);
                    }
                }
            }
        },
        _ => {}
    }
}
