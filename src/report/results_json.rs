//! The text of `results.json`: indented objects, arrays of numbers and strings kept on
//! one line.

use crate::analysis::Results;
use crate::error::{Error, Result};

/// `results.json` text: indented objects, arrays of numbers and strings on one line
/// (curves stay compact), a final newline. Numbers print as `serde_json` prints them
/// (shortest representation that reads back exactly).
pub fn results_json(results: &Results) -> Result<String> {
    let v =
        serde_json::to_value(results).map_err(|e| Error::Internal(format!("results.json: {e}")))?;
    let mut out = String::new();
    pretty(&v, 0, &mut out);
    out.push('\n');
    Ok(out)
}

fn pretty(v: &serde_json::Value, depth: usize, out: &mut String) {
    use serde_json::Value;
    let pad = |d: usize, out: &mut String| {
        for _ in 0..d {
            out.push_str("  ");
        }
    };
    match v {
        Value::Object(m) if !m.is_empty() => {
            out.push_str("{\n");
            for (i, (k, x)) in m.iter().enumerate() {
                pad(depth + 1, out);
                out.push_str(&Value::String(k.clone()).to_string());
                out.push_str(": ");
                pretty(x, depth + 1, out);
                if i + 1 < m.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            pad(depth, out);
            out.push('}');
        }
        Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                pad(depth + 1, out);
                pretty(x, depth + 1, out);
                if i + 1 < a.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            pad(depth, out);
            out.push(']');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(&x.to_string());
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pretty_json_keeps_scalar_arrays_on_one_line() {
        let v = serde_json::json!({"a": [1, 2.5, null], "b": {"c": [[1], {"d": "x"}]}, "e": {}, "f": []});
        let mut s = String::new();
        pretty(&v, 0, &mut s);
        assert_eq!(
            s,
            "{\n  \"a\": [1, 2.5, null],\n  \"b\": {\n    \"c\": [\n      [1],\n      {\n        \"d\": \"x\"\n      }\n    ]\n  },\n  \"e\": {},\n  \"f\": []\n}"
        );
        let back: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
    }
}
