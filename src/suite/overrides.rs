//! `--set path=value` overrides: parsed, and applied to the suite document before it is
//! validated, or kept for the experiments they set (after each experiment's grid).
//!
//! A path that starts with a suite key (`defaults.timesteps`, `experiments[1].grid...`)
//! is written into the document, and problems under it are later reported against the
//! override; an experiment setting (`repetitions=2`, `experiments[0].timesteps=1000`) is
//! *forced* onto every experiment (or the one named) after expansion.

use crate::error::Diagnostic;
use crate::suite::expand::{self, SETTINGS};
use crate::suite::path::{Path, Seg};
use crate::suite::{schema, yaml};
use serde_json::Value;

/// A setting forced after expansion: the experiment (all when `None`), the setting's
/// path, its value and the override as written.
pub type Forced = (Option<usize>, Path, Value, String);

/// What the overrides did to the document.
pub struct Applied {
    pub forced: Vec<Forced>,
    /// Document paths set, with the override that set each.
    pub overridden: Vec<(Path, String)>,
}

/// Apply `overrides` to `doc` (`top_keys`: the suite's top-level keys); every malformed
/// or unknown override is an error of its own.
pub fn apply(
    doc: &mut Value,
    overrides: &[String],
    top_keys: &[String],
) -> Result<Applied, Vec<Diagnostic>> {
    let mut forced = Vec::new();
    // Document paths set by `--set`: problems under them are reported against the override.
    let mut overridden: Vec<(Path, String)> = Vec::new();
    let mut set_errors = Vec::new();
    for o in overrides {
        let set_diag = |message: String| Diagnostic {
            file: "--set".into(),
            line: None,
            path: o.clone(),
            message,
        };
        let Some((p, v)) = o.split_once('=') else {
            set_errors.push(set_diag(
                "expected `path=value`, e.g. `repetitions=2` or `experiments[0].timesteps=1000`"
                    .into(),
            ));
            continue;
        };
        let Some(path) = Path::parse(p.trim()) else {
            set_errors.push(set_diag(format!("`{p}` is not a path like `defaults.timesteps` or `experiments[1].algorithm.learning_rate`")));
            continue;
        };
        let value = match yaml::parse_value(v) {
            Ok(v) => v,
            Err(e) => {
                set_errors.push(set_diag(format!(
                    "cannot read the value `{v}`: {}",
                    e.message
                )));
                continue;
            }
        };
        let path = join_grid_key(path);
        let Some(Seg::Key(first)) = path.0.first() else {
            continue;
        };
        // `experiments[i].<setting>...` overrides that experiment's setting after its grid,
        // like `<setting>...` does for every experiment.
        let scoped = match &path.0[..] {
            [Seg::Key(e), Seg::Index(i), Seg::Key(k), ..]
                if e == "experiments" && SETTINGS.contains(&k.as_str()) =>
            {
                Some(*i)
            }
            _ => None,
        };
        if let Some(i) = scoped {
            let n = doc
                .get("experiments")
                .and_then(Value::as_array)
                .map_or(0, Vec::len);
            if i >= n {
                set_errors.push(set_diag(format!(
                    "the suite has {n} experiments; `experiments[{i}]` does not exist"
                )));
            } else {
                forced.push((Some(i), Path(path.0[2..].to_vec()), value, o.clone()));
            }
        } else if top_keys.contains(first) {
            let ok = doc
                .as_object_mut()
                .is_some_and(|m| expand::set_path(m, &path.0, value));
            if ok {
                overridden.push((path.clone(), o.clone()));
            } else {
                set_errors.push(set_diag(format!(
                    "`{p}` does not exist in the suite (a list index out of range?)"
                )));
            }
        } else if SETTINGS.contains(&first.as_str()) {
            forced.push((None, path, value, o.clone()));
        } else {
            let mut cands: Vec<&str> = top_keys.iter().map(String::as_str).collect();
            cands.extend(SETTINGS);
            let mut message = format!("unknown path `{p}`");
            if let Some(m) = schema::did_you_mean(first, cands.iter().copied()) {
                message.push_str(&format!(" (did you mean `{m}`?)"));
            }
            message.push_str(&format!("; a path starts with a suite key ({}) or an experiment setting applied to every experiment ({})", top_keys.join(", "), SETTINGS.join(", ")));
            set_errors.push(set_diag(message));
        }
    }
    if !set_errors.is_empty() {
        return Err(set_errors);
    }
    Ok(Applied { forced, overridden })
}

/// The notes of `--set` overrides that replace a sweep of experiment `i` (`id`, its
/// document `ej`, its grid keys `grid_keys`): a forced setting equal to a grid key (or
/// above it: `policy` replaces `policy.epsilon`) collapses that sweep to one value,
/// which the user may not have meant, so the console names the sweep replaced.
pub fn replaced_sweeps(
    forced: &[Forced],
    i: usize,
    id: &str,
    ej: &serde_json::Map<String, Value>,
    grid_keys: &[String],
) -> Vec<String> {
    let mut notes = Vec::new();
    for (scope, path, _, text) in forced {
        if scope.is_some_and(|s| s != i) {
            continue;
        }
        let fp = path.to_string();
        for k in grid_keys {
            if *k != fp && !k.starts_with(&format!("{fp}.")) {
                continue;
            }
            // Where the sweep is written, with its values.
            let at = |g: &Value, grid: String| {
                g.get(k).map(|v| {
                    let shown = serde_json::to_string(v).unwrap_or_default();
                    let shown = if shown.chars().count() > 80 {
                        format!("{}…", shown.chars().take(80).collect::<String>())
                    } else {
                        shown
                    };
                    format!("`experiments[{i}].{grid}.{k}` = {shown}")
                })
            };
            let places: Vec<String> = match ej.get("grid") {
                Some(Value::Array(gs)) => gs
                    .iter()
                    .enumerate()
                    .filter_map(|(j, g)| at(g, format!("grid[{j}]")))
                    .collect(),
                Some(g) => at(g, "grid".into()).into_iter().collect(),
                None => Vec::new(),
            };
            if places.is_empty() {
                continue;
            }
            notes.push(format!(
                "`--set {text}` replaces the sweep {} of experiment `{id}`: its configurations all take the value set, so the sweep collapses to one value",
                places.join(" and ")
            ));
        }
    }
    notes
}

/// In `experiments[i].grid.algorithm.n` (or `grid[g]...`), everything after the grid is
/// one grid key (`algorithm.n`), as grid keys are dotted paths themselves.
fn join_grid_key(path: Path) -> Path {
    let segs = path.0;
    let Some(g) = segs.iter().position(|s| *s == Seg::Key("grid".into())) else {
        return Path(segs);
    };
    let mut start = g + 1;
    if matches!(segs.get(start), Some(Seg::Index(_))) {
        start += 1;
    }
    let keys: Vec<&str> = segs[start..]
        .iter()
        .map_while(|s| match s {
            Seg::Key(k) => Some(k.as_str()),
            Seg::Index(_) => None,
        })
        .collect();
    if keys.len() < 2 {
        return Path(segs);
    }
    let mut out = segs[..start].to_vec();
    out.push(Seg::Key(keys.join(".")));
    out.extend(segs[start + keys.len()..].iter().cloned());
    Path(out)
}
