//! Assigning a value into a configuration being expanded: a whole `algorithm`, `policy`
//! or `environment` merged over the current one, a new `kind` keeping the parameters it
//! also takes, anything else set at its path; the value's source recorded.

use super::tree::set_path;
use super::{Context, Provenance};
use crate::suite::path::{Path, Seg};
use crate::suite::schema;
use serde_json::{Map, Value};

/// Set `at` in `cfg` to `value`, merging kind-aware into `algorithm`/`policy` objects.
pub(super) fn assign(
    ctx: &Context<'_>,
    cfg: &mut Map<String, Value>,
    prov: &mut Provenance,
    at: &[Seg],
    value: Value,
    source: Path,
) {
    let def_of = |k: &str| match k {
        "algorithm" => Some("AlgorithmSpec"),
        "policy" => Some("PolicySpec"),
        "environment" => Some("EnvSpec"),
        _ => None,
    };
    // Whole-object assignment to algorithm/policy: merge over the current object.
    if at.len() == 1
        && let (Seg::Key(k), Value::Object(new)) = (&at[0], &value)
        && let (Some(def), Some(Value::Object(old))) = (def_of(k), cfg.get(k.as_str()))
    {
        let old = old.clone();
        let merged = merge_kind_aware(ctx, def, &old, new);
        let carried: Vec<(Vec<Seg>, Option<Path>)> = old
            .keys()
            .filter(|c| !new.contains_key(*c) && merged.contains_key(*c))
            .map(|c| {
                (
                    vec![at[0].clone(), Seg::Key(c.clone())],
                    prov.get(&[at[0].clone(), Seg::Key(c.clone())]),
                )
            })
            .collect();
        prov.set(at, source, &value);
        for (p, s) in carried {
            if let Some(s) = s {
                prov.0.insert(p, s);
            }
        }
        cfg.insert(k.clone(), Value::Object(merged));
        return;
    }
    // `algorithm.kind` / `policy.kind`: a new kind keeps the parameters it also takes.
    if at.len() == 2
        && let (Seg::Key(obj), Seg::Key(field)) = (&at[0], &at[1])
        && field == "kind"
        && let Some(def) = def_of(obj)
    {
        let mut new = Map::new();
        new.insert("kind".into(), value.clone());
        let old = cfg
            .get(obj.as_str())
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        let merged = merge_kind_aware(ctx, def, &old, &new);
        prov.0.retain(|k, _| {
            !(k.len() > 1
                && k[0] == at[0]
                && !merged.contains_key(match &k[1] {
                    Seg::Key(s) => s.as_str(),
                    _ => "",
                }))
        });
        if prov.get(&at[..1]).is_none() {
            prov.0.insert(at[..1].to_vec(), source.clone());
        }
        prov.0.insert(at.to_vec(), source);
        cfg.insert(obj.clone(), Value::Object(merged));
        return;
    }
    prov.set(at, source, &value);
    set_path(cfg, at, value);
}

/// `new` over `old`: when the kinds differ, only the old parameters the new kind takes stay.
fn merge_kind_aware(
    ctx: &Context<'_>,
    def: &str,
    old: &Map<String, Value>,
    new: &Map<String, Value>,
) -> Map<String, Value> {
    let old_kind = old.get("kind").and_then(Value::as_str);
    let new_kind = new.get("kind").and_then(Value::as_str).or(old_kind);
    let accepted = match new_kind {
        Some(k) if Some(k) != old_kind => schema::variant_keys(ctx.root_schema, def, k),
        _ => None,
    };
    let mut out = Map::new();
    if let Some(k) = new_kind {
        out.insert("kind".into(), Value::String(k.to_string()));
    }
    for (k, v) in old {
        if k == "kind" {
            continue;
        }
        if new_kind == old_kind || accepted.as_ref().is_some_and(|a| a.contains(k)) {
            out.insert(k.clone(), v.clone());
        }
    }
    for (k, v) in new {
        out.insert(k.clone(), v.clone());
    }
    out
}
