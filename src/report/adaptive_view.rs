//! The report's section of an adaptive experiment (repetitions decided by the evidence):
//! the design in a sentence, per configuration the repetitions it needed and why it
//! stopped, and per pair how its tests ended. Plain data for `templates/_adaptive.*.tera`.

use crate::analysis::ExperimentResult;
use crate::analysis::sequential::Sequential;
use crate::report::view::markdown::md_text;
use serde_json::{Value, json};

/// A p-value as the tables show it.
fn p(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 0.0001 => "< 0.0001".into(),
        Some(p) => format!("{p:.4}"),
        None => "—".into(),
    }
}

/// The section's data (`null` unless the experiment is adaptive).
pub fn experiment(e: &ExperimentResult) -> Value {
    let Some(s) = &e.adaptive else {
        return Value::Null;
    };
    let label = |id: &str| {
        s.configs
            .iter()
            .find(|c| c.id == id)
            .map_or_else(|| id.to_string(), |c| c.label.clone())
    };
    let decided = s.pairs.iter().filter(|p| p.outcome == "different").count();
    let used: u64 = s.configs.iter().map(|c| u64::from(c.repetitions)).sum();
    let fixed = s.configs.len() as u64 * u64::from(s.max);
    let configs: Vec<Value> = s
        .configs
        .iter()
        .map(|c| {
            let why = match c.reason.as_str() {
                "decided" => "every comparison decided",
                "max" => "reached the most repetitions",
                _ => "failed (not compared)",
            };
            json!({"label": c.label, "label_md": md_text(&c.label), "repetitions": c.repetitions, "why": why})
        })
        .collect();
    let pairs: Vec<Value> = s
        .pairs
        .iter()
        .map(|x| {
            let outcome = match (x.outcome.as_str(), &x.better) {
                ("different", Some(b)) => format!("different: {} better", label(b)),
                ("not_shown_different", _) => "not shown different".to_string(),
                ("not_compared", _) => "not compared (a configuration failed)".to_string(),
                (o, _) => o.to_string(),
            };
            json!({
                "a": label(&x.a), "a_md": md_text(&label(&x.a)),
                "b": label(&x.b), "b_md": md_text(&label(&x.b)),
                "outcome": outcome, "outcome_md": md_text(&outcome),
                "repetitions": x.repetitions,
                "p": p(x.p),
            })
        })
        .collect();
    let words = text(s, decided, used, fixed);
    json!({
        "text_html": crate::report::view::markdown::inline_md_html(&words),
        "text": words,
        "configs": configs,
        "pairs": pairs,
        "procedure": s.procedure,
    })
}

/// The design and the outcome in words.
fn text(s: &Sequential, decided: usize, used: u64, fixed: u64) -> String {
    let dir = if s.lower_is_better {
        "lower is better"
    } else {
        "higher is better"
    };
    format!(
        "{min} repetitions of every configuration, then {batch} more at a time for those still in an undecided comparison, at most {max}; every pair compared on `{metric}` ({dir}) after each batch, {looks} looks in all, at a family-wise error rate of {alpha} (the docs book's statistics chapter). Told apart: {decided} of {pairs} pairs. {spent}",
        min = s.min,
        batch = s.batch,
        max = s.max,
        metric = s.metric,
        looks = s.looks.len(),
        alpha = s.alpha,
        pairs = s.pairs.len(),
        spent = if used < fixed {
            format!(
                "The configurations used {used} repetitions, {} fewer than {} each would ({fixed}).",
                fixed - used,
                s.max
            )
        } else {
            format!("Every configuration needed all {} repetitions.", s.max)
        },
    )
}
