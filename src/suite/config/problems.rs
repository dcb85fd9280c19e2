//! A configuration's problems located where their value came from: schema violations and
//! a spec's own problems under its setting, typing errors, both budgets set.

use crate::suite::expand::{Problem, Provenance};
use crate::suite::path::{Path, Seg};
use crate::suite::schema::Violation;
use serde_json::Value;

pub(crate) fn violations_to_problems(
    vs: Vec<Violation>,
    base: &[Seg],
    prov: &Provenance,
    fallback: &Path,
    problems: &mut Vec<Problem>,
) {
    for v in vs {
        let mut at = base.to_vec();
        at.extend(v.path.0);
        problems.push(Problem {
            path: prov.map(&at, fallback),
            message: v.message,
        });
    }
}

pub(crate) fn relative_problems(
    list: Vec<(String, String)>,
    base: &str,
    prov: &Provenance,
    fallback: &Path,
    problems: &mut Vec<Problem>,
) {
    for (rel, message) in list {
        let mut at = vec![Seg::Key(base.into())];
        if let Some(p) = Path::parse(&rel) {
            at.extend(p.0);
        }
        problems.push(Problem {
            path: prov.map(&at, fallback),
            message,
        });
    }
}

/// Both budgets set: when one of them is inherited, say where from and how to unset it.
pub(super) fn both_budgets(prov: &Provenance, exp_path: &Path) -> Problem {
    let from = |k: &str| prov.map(&[Seg::Key(k.into())], exp_path);
    let (t, e) = (from("timesteps"), from("episodes"));
    let defaults = Path::root().key("defaults");
    let inherited = |p: &Path| p.starts_with(&defaults);
    let (path, message) = match (inherited(&t), inherited(&e)) {
        (true, false) => (
            e,
            format!(
                "set either `timesteps` or `episodes`, not both: this sets `episodes`, and `timesteps` comes from `{t}`; unset the inherited one here with `timesteps: null`"
            ),
        ),
        (false, true) => (
            t,
            format!(
                "set either `timesteps` or `episodes`, not both: this sets `timesteps`, and `episodes` comes from `{e}`; unset the inherited one here with `episodes: null`"
            ),
        ),
        _ => (e, "set either `timesteps` or `episodes`, not both".into()),
    };
    Problem { path, message }
}

pub(super) fn typed<T: serde::de::DeserializeOwned>(
    v: Value,
    key: &str,
    prov: &Provenance,
    exp_path: &Path,
    problems: &mut Vec<Problem>,
) -> Option<T> {
    match serde_json::from_value(v) {
        Ok(t) => Some(t),
        Err(e) => {
            problems.push(Problem {
                path: prov.map(&[Seg::Key(key.into())], exp_path),
                message: e.to_string(),
            });
            None
        }
    }
}
