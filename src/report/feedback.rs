//! A feedback page per graded agent (`feedback/<agent>.md` and `.html`, rendered by the
//! `feedback.*.tera` templates, sandboxed like the report's): that agent's checks as
//! their visibility allows, its learning curve against the built-in reference learner
//! and the DP optimum, its learned greedy policy, and its failures with the offending
//! line and the tail of its stderr. Nothing of other agents.
//!
//! A check that is not `visible` shows its name and points only, with when its result
//! is shown (`hidden`: to the instructor only; `after_due_date`, `after_published`):
//! the page is written once, before any due date, so it never holds those outcomes, and
//! its points line counts the visible checks alone.
//!
//! The reference learner is a built-in learning configuration of the suite on the
//! agent's environment with the agent's budget: of the algorithm whose kind the agent's
//! name contains (`q_learning.py`: Q-learning), or the only algorithm there is; of
//! those, the one whose learning rate, discount and epsilon differ least from the
//! agent's parameters (the first on a tie). Without one, the curve is drawn alone.

use super::grades::{AgentGrades, hidden_words, one_line, outcome_words, points, stderr_tail};
use super::svg::{self, Chart, LegendEntry, LineStyle, Panel, palette};
use super::view::figures::series_of;
use super::view::labels::kind_name;
use super::view::markdown::{inline_md_html, md_code, md_fence, md_text};
use crate::analysis::{ConfigResult, Results};
use crate::suite::model::CurveMetric;
use serde_json::{Value, json};
use std::path::PathBuf;

/// One agent's page: its context for the templates, and its figures as
/// `(path relative to the output folder, SVG)`.
pub struct Page {
    pub context: Value,
    pub figures: Vec<(String, String)>,
}

/// The built-in learning configuration `a`'s curve is compared with (see the module doc).
pub fn reference<'r>(
    results: &'r Results,
    c: &ConfigResult,
    agent: &str,
) -> Option<&'r ConfigResult> {
    let kind = |x: &ConfigResult| {
        x.params
            .get("algorithm.kind")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string()
    };
    let candidates: Vec<&ConfigResult> = results
        .experiments
        .iter()
        .flat_map(|e| &e.configs)
        .filter(|x| {
            kind(x) != "external"
                && x.metrics.is_some()
                && x.failure.is_none()
                && x.environment == c.environment
                && x.timesteps == c.timesteps
                && x.episodes == c.episodes
        })
        .collect();
    let mut kinds: Vec<String> = candidates.iter().map(|x| kind(x)).collect();
    kinds.sort();
    kinds.dedup();
    let lower = agent.to_lowercase();
    let named = kinds
        .iter()
        .filter(|k| lower.contains(k.as_str()))
        .max_by_key(|k| k.len());
    let want = match (named, &kinds[..]) {
        (Some(k), _) => k.clone(),
        (None, [only]) => only.clone(),
        _ => return None,
    };
    let num = |x: &ConfigResult, key: &str| x.params.get(key).and_then(Value::as_f64);
    let pairs = [
        ("algorithm.learning_rate", "learning_rate"),
        ("algorithm.gamma", "gamma"),
        ("policy.epsilon", "epsilon"),
    ];
    let mismatches = |x: &ConfigResult| {
        pairs
            .iter()
            .filter(|(theirs, mine)| {
                let a = num(c, &format!("algorithm.params.{mine}"));
                a.is_some() && a != num(x, theirs)
            })
            .count()
    };
    candidates
        .into_iter()
        .filter(|x| kind(x) == want)
        .min_by_key(|x| mismatches(x))
}

/// The page of agent `a`.
pub fn page(results: &Results, a: &AgentGrades) -> Page {
    let mut shown_points = (0.0, 0.0);
    let mut unshown = 0.0;
    let checks: Vec<Value> = a
        .checks
        .iter()
        .flatten()
        .map(|c| {
            let hidden = hidden_words(c.visibility);
            if hidden.is_none() {
                shown_points.0 += c.earned;
                shown_points.1 += c.points;
            } else {
                unshown += c.points;
            }
            let result = match hidden {
                None => outcome_words(c.outcome).to_string(),
                Some(w) => w.to_string(),
            };
            json!({
                "name": c.name,
                "name_md": md_text(&c.name),
                "points": match hidden {
                    None => format!("{} of {}", points(c.earned), points(c.points)),
                    Some(_) => format!("{} possible", points(c.points)),
                },
                "shown": hidden.is_none(),
                "passed": hidden.is_none() && c.outcome == crate::analysis::checks::Outcome::Passed,
                "result": result,
                "result_md": md_text(&result),
                "detail_md": if hidden.is_none() { md_text(&c.detail) } else { String::new() },
                "detail_html": if hidden.is_none() { inline_md_html(&c.detail) } else { String::new() },
            })
        })
        .collect();
    let failures: Vec<Value> = a
        .configs
        .iter()
        .filter_map(|c| {
            let f = c.failure.as_ref()?;
            let line = f.line.as_deref().map(one_line);
            let tail = stderr_tail(&f.stderr).trim_end().to_string();
            Some(json!({
                "label": c.label,
                "label_md": md_code(&c.label),
                "where": format!("repetition {}, step {}, while answering `{}`", f.repetition, f.step, f.phase),
                "where_md": md_text(&format!("repetition {}, step {}, while answering {}", f.repetition, f.step, f.phase)),
                "message": one_line(&f.message),
                "message_md": md_text(&f.message),
                "line": line,
                "line_fence": line.as_deref().map(md_fence),
                "stderr": tail,
                "stderr_fence": md_fence(&tail),
            }))
        })
        .collect();
    let mut figures = Vec::new();
    let mut curve = Value::Null;
    let mut reference_words = String::new();
    if let Some(c) = a
        .configs
        .iter()
        .find(|c| c.failure.is_none() && !c.curves.is_empty())
    {
        let r = reference(results, c, a.name);
        if let Some(r) = r {
            let k = r
                .params
                .get("algorithm.kind")
                .and_then(Value::as_str)
                .unwrap_or_default();
            reference_words = format!("rlsuite's built-in {} ({})", kind_name(k), r.label);
        }
        if let Some(svg) = curve_svg(a.name, c, r) {
            let path = format!("feedback/{}-curve.svg", a.stem);
            curve = json!({
                "file": format!("{}-curve.svg", a.stem),
                "svg": svg,
                "title": format!("{}: reward per step while learning", a.name),
                "title_md": md_text(&format!("{}: reward per step while learning", a.name)),
            });
            figures.push((path, svg));
        }
    }
    let mut policy = Value::Null;
    if let Some((t, svg)) = a.configs.iter().find_map(|c| {
        let t = c.learned.as_ref()?.table.as_ref()?;
        let title = policy_title(a.name, t.repetition);
        Some((t, super::view::learned::policy_svg(t, &title)?))
    }) {
        let title = policy_title(a.name, t.repetition);
        figures.push((format!("feedback/{}-policy.svg", a.stem), svg.clone()));
        policy = json!({
            "file": format!("{}-policy.svg", a.stem),
            "svg": svg,
            "title": title,
            "title_md": md_text(&title),
        });
    }
    let context = json!({
        "suite": results.suite,
        "suite_md": md_code(&results.suite),
        "title": results.title,
        "title_md": md_text(&results.title),
        "agent": a.name,
        "agent_md": md_code(a.name),
        "points": format!("{} of {}", points(shown_points.0), points(shown_points.1)),
        "unshown_points": if unshown > 0.0 { points(unshown) } else { String::new() },
        "checks": checks,
        "failures": failures,
        "curve": curve,
        "reference": reference_words,
        "reference_md": md_text(&reference_words),
        "policy": policy,
        "version": results.rlsuite_version,
    });
    Page { context, figures }
}

/// The agent's reward-per-step curve beside the reference learner's and the DP optimum.
/// The title of an agent's learned-policy figure.
fn policy_title(agent: &str, repetition: u32) -> String {
    format!(
        "{agent}: greedy policy learned in repetition {}",
        repetition + 1
    )
}

fn curve_svg(agent: &str, c: &ConfigResult, r: Option<&ConfigResult>) -> Option<String> {
    let mine = c.curves.iter().find(|k| k.metric == CurveMetric::Reward)?;
    let mut legend = vec![LegendEntry {
        label: format!("{agent} (your agent)"),
        style: LineStyle {
            colour: palette::categorical(0).to_string(),
            dash: None,
        },
        direct: String::new(),
    }];
    let mut series = vec![series_of(mine, 0)];
    if let Some(rc) = r.and_then(|r| r.curves.iter().find(|k| k.metric == CurveMetric::Reward)) {
        legend.push(LegendEntry {
            label: format!(
                "reference: {}",
                r.map(|r| r.label.as_str()).unwrap_or_default()
            ),
            style: LineStyle {
                colour: palette::categorical(1).to_string(),
                dash: palette::dash(1),
            },
            direct: String::new(),
        });
        series.push(series_of(rc, 1));
    }
    let hlines = c
        .dp_reference
        .as_ref()
        .map(|d| vec![(d.avg_reward_per_step, "DP optimum".to_string())])
        .unwrap_or_default();
    Some(svg::line_chart(&Chart {
        id: "feedback-curve".into(),
        title: format!("{agent}: reward per step while learning"),
        x_label: "timestep".into(),
        y_label: "reward per step".into(),
        legend,
        panels: vec![Panel {
            title: String::new(),
            series,
            hlines,
            vlines: Vec::new(),
        }],
        note: String::new(),
        x_ticks: vec![],
        markers: false,
    }))
}

/// The feedback pages of the graded agents and their figures (`feedback/`).
pub(super) fn render(
    t: &super::Templates,
    results: &Results,
) -> crate::error::Result<Vec<(PathBuf, String)>> {
    let mut files = Vec::new();
    let Some((_, agents)) = super::grades::book(results) else {
        return Ok(files);
    };
    for a in &agents {
        let page = page(results, a);
        let ctx = tera::Context::from_value(page.context)
            .map_err(|e| crate::error::Error::Internal(format!("feedback context: {e}")))?;
        let md = t.render("feedback.md.tera", &ctx)?;
        let html = t.render("feedback.html.tera", &ctx)?;
        files.push((
            PathBuf::from(format!("feedback/{}.md", a.stem)),
            super::tidy_markdown(&md),
        ));
        files.push((PathBuf::from(format!("feedback/{}.html", a.stem)), html));
        for (path, svg) in page.figures {
            files.push((PathBuf::from(path), svg));
        }
    }
    Ok(files)
}
