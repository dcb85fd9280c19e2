//! The points of an experiment's grid (scikit-learn's ParameterGrid): the cartesian
//! product of each mapping's lists, in the order written, last key fastest; a list of
//! mappings is the union of their products. Keys are checked to be parameter paths of
//! a setting, lists to be non-empty.

use super::{Problem, SETTINGS};
use crate::suite::path::{Path, Seg};
use crate::suite::schema::did_you_mean;
use serde_json::{Map, Value};

/// One grid point: the values it assigns, each (grid key, value, suite path of the value).
pub(super) type Point = Vec<(String, Value, Path)>;

/// The grid keys in written order and the grid's points (one empty point without a grid).
pub(super) fn points(
    exp: &Map<String, Value>,
    exp_path: &Path,
    problems: &mut Vec<Problem>,
) -> (Vec<String>, Vec<Point>) {
    let grid_path = exp_path.key("grid");
    let mappings: Vec<(Path, &Map<String, Value>)> = match exp.get("grid") {
        None | Some(Value::Null) => vec![],
        Some(Value::Object(m)) => vec![(grid_path.clone(), m)],
        Some(Value::Array(list)) => list
            .iter()
            .enumerate()
            .filter_map(|(g, m)| m.as_object().map(|m| (grid_path.index(g), m)))
            .collect(),
        Some(_) => vec![],
    };
    if exp
        .get("grid")
        .and_then(Value::as_array)
        .is_some_and(Vec::is_empty)
    {
        problems.push(Problem {
            path: grid_path.clone(),
            message: "expected at least one mapping of parameter lists, found an empty list (leave `grid` out for a single configuration)".into(),
        });
    }
    let mut grid_keys: Vec<String> = Vec::new();
    let mut points: Vec<Point> = Vec::new();
    if mappings.is_empty() {
        points.push(Vec::new());
    }
    for (mpath, m) in &mappings {
        let mut product: Vec<Point> = vec![Vec::new()];
        for (key, values) in m.iter() {
            let kpath = mpath.key(key);
            let Some(first) = Path::parse(key).and_then(|p| p.0.first().cloned()) else {
                problems.push(Problem {
                    path: kpath,
                    message: format!(
                        "`{key}` is not a parameter path like `algorithm.learning_rate`"
                    ),
                });
                continue;
            };
            let Seg::Key(first) = first else { continue };
            if !SETTINGS.contains(&first.as_str()) {
                let mut message = format!("unknown parameter `{key}`");
                if let Some(m) = did_you_mean(&first, SETTINGS.iter().copied()) {
                    message.push_str(&format!(" (did you mean `{m}`?)"));
                }
                message.push_str(&format!(
                    "; a grid key starts with one of {}",
                    SETTINGS.join(", ")
                ));
                problems.push(Problem {
                    path: kpath,
                    message,
                });
                continue;
            }
            let Some(values) = values.as_array() else {
                continue;
            };
            if values.is_empty() {
                problems.push(Problem {
                    path: kpath,
                    message: "expected a non-empty list of values, found an empty list".into(),
                });
                continue;
            }
            if !grid_keys.contains(key) {
                grid_keys.push(key.clone());
            }
            let mut next = Vec::with_capacity(product.len() * values.len());
            for p in &product {
                for (j, v) in values.iter().enumerate() {
                    let mut q = p.clone();
                    q.push((key.clone(), v.clone(), kpath.index(j)));
                    next.push(q);
                }
            }
            product = next;
        }
        points.extend(product);
    }
    (grid_keys, points)
}
