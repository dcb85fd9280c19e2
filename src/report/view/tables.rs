//! Tables for the templates: hyperparameters, the ranked summary, and the pivot table
//! of the final mean over two swept parameters.

use super::labels::{display_label, fmt_value, short_param};
use super::markdown::{md_code, md_text};
use super::{ci, f3};
use crate::analysis::{ConfigResult, ExperimentResult};
use crate::suite::check_form::same_value;
use crate::suite::model::SmoothingMethod;
use serde_json::{Value, json};
use std::collections::BTreeMap;

fn md_cell(s: &str) -> String {
    md_text(s)
}

/// Values longer than this many characters are cut in the hyperparameter table (a
/// 1000 x 1000 map would otherwise put megabytes into every report).
pub const MAX_VALUE_CHARS: usize = 240;

/// `v` as text, cut at [`MAX_VALUE_CHARS`] with a note.
fn value_text(v: &Value) -> String {
    let s = fmt_value(v);
    let n = s.chars().count();
    if n <= MAX_VALUE_CHARS {
        return s;
    }
    let head: String = s.chars().take(MAX_VALUE_CHARS).collect();
    format!("{head}… ({n} characters; in full in results.json)")
}

pub fn hyper_rows(e: &ExperimentResult) -> Vec<Value> {
    let mut rows = Vec::new();
    for p in &e.swept {
        let mut vals: Vec<String> = Vec::new();
        for c in &e.configs {
            if let Some(v) = c.params.get(p) {
                let s = value_text(v);
                if !vals.contains(&s) {
                    vals.push(s);
                }
            }
        }
        rows.push(
            json!({"param": p, "param_md": md_cell(p), "param_code_md": md_code(p), "kind": "swept",
            "values": vals.join(", "), "values_md": md_cell(&format!("{{{}}}", vals.join(", ")))}),
        );
    }
    // Fixed environment parameters collapse into one row: `name: kind; k=v, ...`.
    let env: Vec<(&String, &Value)> = e
        .fixed
        .iter()
        .filter(|(p, _)| p.starts_with("environment."))
        .collect();
    for (p, v) in &e.fixed {
        // Unset optional parameters (an agent's `cpu_seconds`, `memory_mb`) are not shown.
        if p.starts_with("environment.") || v.is_null() {
            continue;
        }
        rows.push(
            json!({"param": p, "param_md": md_cell(p), "param_code_md": md_code(p), "kind": "fixed",
            "values": value_text(v), "values_md": md_cell(&value_text(v))}),
        );
    }
    if !env.is_empty() {
        let mut names: Vec<&str> = Vec::new();
        for c in &e.configs {
            if !names.contains(&c.environment.as_str()) {
                names.push(&c.environment);
            }
        }
        let kind = env
            .iter()
            .find(|(p, _)| p.as_str() == "environment.kind")
            .map(|(_, v)| fmt_value(v));
        let rest: Vec<String> = env
            .iter()
            .filter(|(p, _)| p.as_str() != "environment.kind")
            .map(|(p, v)| format!("{}={}", &p["environment.".len()..], value_text(v)))
            .collect();
        let mut text = names.join(", ");
        if let Some(k) = kind {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&k);
        }
        if !rest.is_empty() {
            text.push_str(&format!(" ({})", rest.join(", ")));
        }
        rows.push(
            json!({"param": "environment", "param_md": "environment", "param_code_md": "`environment`", "note": env_note(e), "kind": "fixed",
            "values": text, "values_md": md_cell(&text)}),
        );
    }
    rows
}

pub fn smoothing_words(s: &crate::suite::model::Smoothing) -> String {
    match s.method {
        SmoothingMethod::SavitzkyGolay => format!(
            "Savitzky-Golay, window {}, polynomial order {}",
            s.window, s.order
        ),
        SmoothingMethod::MovingAverage => format!("centred moving average, window {}", s.window),
        SmoothingMethod::None => "none".into(),
    }
}

/// Why a windy gridworld lists both `stochastic_wind` and `wind_probability`.
fn env_note(e: &ExperimentResult) -> Option<String> {
    let kind = e.fixed.get("environment.kind").map(fmt_value);
    (kind.as_deref() == Some("windy_gridworld")
        && e.fixed.contains_key("environment.stochastic_wind")
        && e.fixed.contains_key("environment.wind_probability"))
    .then(|| {
        "wind_probability is the chance that the wind blows on a step (the course's stochastic wind); stochastic_wind is the book's variant (Exercise 6.10) in which a blowing wind's strength varies by -1, 0 or +1.".to_string()
    })
}

/// The ranked summary rows of `e`.
pub fn summary_rows(
    e: &ExperimentResult,
    by_id: &BTreeMap<&str, (usize, &ConfigResult)>,
) -> Vec<Value> {
    let mut summary = Vec::new();
    let Some(r) = &e.ranking else { return summary };
    for (rank, id) in r.order.iter().enumerate() {
        let Some(&(_, c)) = by_id.get(id.as_str()) else {
            continue;
        };
        let Some(m) = &c.metrics else { continue };
        let display = display_label(e, c, &[]);
        summary.push(json!({
            "rank": rank + 1,
            "id": c.id,
            "label": display,
            "label_md": md_cell(&display),
            "display": display,
            "display_md": md_cell(&display),
            // "best" only when its lead over every other is significant.
            // A lone configuration is not called best.
            "best": *id == r.best && r.tied_for_best.len() <= 1 && r.order.len() > 1,
            "repetitions": c.repetitions,
            "timesteps": c.timesteps,
            "final_mean": f3(m.final_mean),
            "final_ci": ci(&m.final_ci95),
            "auc_mean": f3(m.auc_mean),
            "auc_ci": ci(&m.auc_ci95),
            "episodes": format!("{:.1}", m.episodes_mean),
            "gap": c.gap_to_optimum.map(f3).unwrap_or_else(|| "—".into()),
        }));
    }
    summary
}

/// The planning learners' rows (configuration order): real steps, planning updates per
/// repetition and the updates until the greedy path was optimal; empty when no
/// configuration plans.
pub fn planning_rows(e: &ExperimentResult) -> Vec<Value> {
    let mut rows = Vec::new();
    for c in &e.configs {
        let Some(p) = c.metrics.as_ref().and_then(|m| m.planning.as_ref()) else {
            continue;
        };
        let display = display_label(e, c, &[]);
        let count = |x: f64| format!("{:.0}", x);
        let interval = |iv: &Option<[f64; 2]>| match iv {
            Some([lo, hi]) => format!("[{}, {}]", count(*lo), count(*hi)),
            None => "—".into(),
        };
        rows.push(json!({
            "display": display,
            "display_md": md_cell(&display),
            "repetitions": c.repetitions,
            "timesteps": c.timesteps,
            "updates": count(p.updates_mean),
            "updates_ci": interval(&p.updates_ci95),
            "to_optimal": p.updates_to_optimal_mean.map(count).unwrap_or_else(|| "—".into()),
            "to_optimal_ci": interval(&p.updates_to_optimal_ci95),
            "reached": format!("{} of {}", p.optimal_reached, c.repetitions),
        }));
    }
    rows
}

/// The pivot table of the final mean: columns for the values of one swept parameter
/// (the first figure's facet, else the last numeric swept one), rows for the
/// combinations of the others. `None` unless there are two or more of each.
pub fn pivot(e: &ExperimentResult) -> Option<Value> {
    if e.swept.len() < 2 {
        return None;
    }
    let numeric = |p: &String| {
        e.configs
            .iter()
            .any(|c| c.params.get(p).is_some_and(Value::is_number))
    };
    let col = e
        .figures
        .iter()
        .filter_map(|f| f.facet.clone())
        .find(|f| e.swept.contains(f))
        .or_else(|| e.swept.iter().rev().find(|p| numeric(p)).cloned())?;
    let mut cols: Vec<Value> = Vec::new();
    let mut rows: Vec<String> = Vec::new();
    let mut cells: Vec<(usize, usize, f64)> = Vec::new();
    for c in &e.configs {
        let (Some(v), Some(m)) = (c.params.get(&col), &c.metrics) else {
            continue;
        };
        let ci_ = match cols.iter().position(|x| same_value(x, v)) {
            Some(i) => i,
            None => {
                cols.push(v.clone());
                cols.len() - 1
            }
        };
        let label = display_label(e, c, std::slice::from_ref(&col));
        let ri = match rows.iter().position(|x| *x == label) {
            Some(i) => i,
            None => {
                rows.push(label);
                rows.len() - 1
            }
        };
        cells.push((ri, ci_, m.final_mean));
    }
    if cols.len() < 2 || rows.len() < 2 {
        return None;
    }
    // Columns in numeric order when they are numbers.
    let mut order: Vec<usize> = (0..cols.len()).collect();
    if cols.iter().all(Value::is_number) {
        order.sort_by(|&a, &b| {
            cols[a]
                .as_f64()
                .unwrap_or(0.0)
                .total_cmp(&cols[b].as_f64().unwrap_or(0.0))
        });
    }
    let lo = cells.iter().map(|c| c.2).fold(f64::INFINITY, f64::min);
    let hi = cells.iter().map(|c| c.2).fold(f64::NEG_INFINITY, f64::max);
    let best: Vec<f64> = order
        .iter()
        .map(|&k| {
            cells
                .iter()
                .filter(|c| c.1 == k)
                .map(|c| c.2)
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let out_rows: Vec<Value> = rows
        .iter()
        .enumerate()
        .map(|(ri, label)| {
            let vals: Vec<Value> = order
                .iter()
                .enumerate()
                .map(|(j, &k)| match cells.iter().find(|c| c.0 == ri && c.1 == k) {
                    Some(&(_, _, v)) => {
                        let t = if hi > lo { (v - lo) / (hi - lo) } else { 1.0 };
                        json!({"value": f3(v), "best": v == best[j], "shade": format!("{:.2}", 0.06 + 0.4 * t)})
                    }
                    None => json!({"value": "—", "best": false, "shade": "0"}),
                })
                .collect();
            json!({"label": label, "label_md": md_cell(label), "cells": vals})
        })
        .collect();
    let name = short_param(&col);
    Some(json!({
        "param": col,
        "name": name,
        "columns": order.iter().map(|&k| format!("{name} = {}", fmt_value(&cols[k]))).collect::<Vec<_>>(),
        "rows": out_rows,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_cut() {
        let rows: Vec<Value> = (0..1000).map(|_| Value::String(".".repeat(1000))).collect();
        let t = value_text(&Value::Array(rows));
        assert!(t.chars().count() < MAX_VALUE_CHARS + 60, "{t}");
        assert!(t.ends_with("characters; in full in results.json)"));
        assert_eq!(value_text(&serde_json::json!(0.5)), "0.5");
    }
}
