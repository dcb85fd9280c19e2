//! From results to what the templates and files need: figures, `curves.csv`, and the
//! template context with every number formatted.

use crate::analysis::{ConfigResult, Curve, ExperimentResult, Results};
use crate::report::svg::{self, Chart, Panel, QGrid, Series};
use crate::suite::model::{CurveMetric, FigureSpec, SmoothingMethod};
use serde_json::{Value, json};
use std::collections::BTreeMap;

/// A figure: its file (relative to the report) and SVG text.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// `figures/<name>.svg`.
    pub path: String,
    pub title: String,
    pub svg: String,
    /// Which DP configuration it belongs to (Q-grid figures), by index in the experiment.
    pub dp_config: Option<usize>,
}

/// A parameter value as text: strings bare, numbers as JSON prints them.
pub fn fmt_value(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => "—".to_string(),
        other => other.to_string(),
    }
}

/// Fixed three decimals, no negative zero.
pub fn f3(x: f64) -> String {
    let s = format!("{x:.3}");
    if s == "-0.000" { "0.000".into() } else { s }
}

fn ci(c: &Option<[f64; 2]>) -> String {
    match c {
        Some([lo, hi]) => format!("[{}, {}]", f3(*lo), f3(*hi)),
        None => "n/a (1 repetition)".to_string(),
    }
}

/// `p = 0.0123`, or `p < 0.0001`.
fn p_value(p: f64) -> String {
    if p < 0.0001 {
        "p < 0.0001".to_string()
    } else {
        format!("p = {p:.4}")
    }
}

/// Short name of a parameter path for legends: the last segment, with the usual symbols.
pub fn short_param(path: &str) -> String {
    let last = path.rsplit('.').next().unwrap_or(path);
    match last {
        "learning_rate" => "alpha".into(),
        "max_episode_length" => "T".into(),
        "discount" | "gamma" => "gamma".into(),
        other => other.into(),
    }
}

/// Legend label of a configuration: its swept parameters (except `exclude`).
fn short_label(e: &ExperimentResult, c: &ConfigResult, exclude: &[String]) -> String {
    let parts: Vec<String> = e
        .swept
        .iter()
        .filter(|p| !exclude.contains(p))
        .filter_map(|p| {
            let v = c.params.get(p)?;
            Some(if p.ends_with(".kind") {
                fmt_value(v)
            } else {
                format!("{}={}", short_param(p), fmt_value(v))
            })
        })
        .collect();
    if parts.is_empty() {
        c.label.clone()
    } else {
        parts.join(", ")
    }
}

fn values_equal(a: &Value, b: &Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

fn metric_name(m: CurveMetric) -> &'static str {
    match m {
        CurveMetric::Reward => "reward",
        CurveMetric::Episodes => "episodes",
        CurveMetric::Return => "return",
    }
}

fn curve_of(c: &ConfigResult, m: CurveMetric) -> Option<&Curve> {
    c.curves.iter().find(|k| k.metric == m)
}

/// The learning-curve chart of one figure spec.
fn curve_chart(e: &ExperimentResult, f: &FigureSpec) -> Option<Chart> {
    let selected: Vec<&ConfigResult> = e
        .configs
        .iter()
        .filter(|c| {
            f.filter
                .iter()
                .all(|(k, v)| c.params.get(k).is_some_and(|x| values_equal(x, v)))
        })
        .filter(|c| curve_of(c, f.metric).is_some())
        .collect();
    if selected.is_empty() {
        return None;
    }
    let mut exclude: Vec<String> = f.filter.keys().cloned().collect();
    if let Some(facet) = &f.facet {
        exclude.push(facet.clone());
    }
    // Panels by facet value, in order of first appearance.
    let mut panels: Vec<(Option<Value>, Vec<&ConfigResult>)> = Vec::new();
    for c in &selected {
        let key = f
            .facet
            .as_ref()
            .map(|k| c.params.get(k).cloned().unwrap_or(Value::Null));
        match panels.iter_mut().find(|(k, _)| match (k, &key) {
            (Some(a), Some(b)) => values_equal(a, b),
            (None, None) => true,
            _ => false,
        }) {
            Some((_, v)) => v.push(c),
            None => panels.push((key, vec![c])),
        }
    }
    let mut legend: Vec<String> = Vec::new();
    let mut out_panels = Vec::new();
    let mut smoothing: Vec<String> = Vec::new();
    for (key, configs) in &panels {
        let mut p = Panel {
            title: match (&f.facet, key) {
                (Some(facet), Some(v)) => format!("{} = {}", short_param(facet), fmt_value(v)),
                _ => String::new(),
            },
            ..Default::default()
        };
        let mut opt: Vec<f64> = Vec::new();
        for c in configs {
            let label = short_label(e, c, &exclude);
            let k = match legend.iter().position(|l| *l == label) {
                Some(k) => k,
                None => {
                    legend.push(label);
                    legend.len() - 1
                }
            };
            let cv = curve_of(c, f.metric).unwrap();
            let d = cv.smoothing.describe();
            if !smoothing.contains(&d) {
                smoothing.push(d);
            }
            let points =
                cv.x.iter()
                    .zip(&cv.mean)
                    .map(|(&x, &y)| (x as f64, y))
                    .collect();
            let band =
                cv.x.iter()
                    .zip(cv.ci_low.iter().zip(&cv.ci_high))
                    .filter_map(|(&x, (lo, hi))| Some((x as f64, (*lo)?, (*hi)?)))
                    .collect();
            p.series.push(Series {
                key: k,
                points,
                band,
            });
            if f.metric == CurveMetric::Reward
                && let Some(d) = &c.dp_reference
                && !opt.contains(&d.avg_reward_per_step)
            {
                opt.push(d.avg_reward_per_step);
            }
        }
        p.hlines = opt
            .iter()
            .map(|v| (*v, format!("DP optimum {}", f3(*v))))
            .collect();
        out_panels.push(p);
    }
    let (x_label, y_label) = match f.metric {
        CurveMetric::Reward => ("timestep", "reward per timestep"),
        CurveMetric::Episodes => ("timestep", "episodes completed"),
        CurveMetric::Return => ("episode", "return per episode"),
    };
    let title = f.title.clone().unwrap_or_else(|| match f.metric {
        CurveMetric::Reward => format!("{}: learning curves", e.title),
        CurveMetric::Episodes => format!("{}: episodes completed", e.title),
        CurveMetric::Return => format!("{}: return per episode", e.title),
    });
    let note = if f.metric == CurveMetric::Episodes {
        "mean over repetitions; band: 95% CI".to_string()
    } else {
        format!(
            "mean over repetitions, smoothed: {}; band: 95% CI of the smoothed repetitions",
            smoothing.join("; ")
        )
    };
    Some(Chart {
        title,
        x_label: x_label.into(),
        y_label: y_label.into(),
        legend,
        panels: out_panels,
        note,
    })
}

/// Every figure of every experiment (outer index: experiment).
pub fn build_figures(results: &Results) -> Vec<Vec<Figure>> {
    results
        .experiments
        .iter()
        .map(|e| {
            let mut figs = Vec::new();
            for (k, f) in e.figures.iter().enumerate() {
                if let Some(chart) = curve_chart(e, f) {
                    figs.push(Figure {
                        path: format!("figures/{}-{}.svg", e.id, k + 1),
                        title: chart.title.clone(),
                        svg: svg::line_chart(&chart),
                        dp_config: None,
                    });
                }
            }
            for (ci, c) in e.configs.iter().enumerate() {
                let Some(dp) = &c.dp else { continue };
                let Some(layout) = &dp.layout else { continue };
                for snap in &dp.snapshots {
                    if snap.q.len() < layout.cells.len() * dp.n_actions {
                        continue;
                    }
                    let title = if snap.sweep == dp.sweeps {
                        format!("{}: Q-values after sweep {} (final)", c.label, snap.sweep)
                    } else {
                        format!("{}: Q-values after sweep {}", c.label, snap.sweep)
                    };
                    figs.push(Figure {
                        path: format!("figures/{}-c{}-q-sweep{}.svg", e.id, ci + 1, snap.sweep),
                        svg: svg::q_grid(&QGrid {
                            title: title.clone(),
                            layout,
                            n_actions: dp.n_actions,
                            q: &snap.q,
                        }),
                        title,
                        dp_config: Some(ci),
                    });
                }
            }
            figs
        })
        .collect()
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt_num(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// `curves.csv`: one row per curve point, tidy long format.
pub fn curves_csv(results: &Results) -> String {
    let mut params: Vec<&str> = Vec::new();
    for e in &results.experiments {
        for p in &e.swept {
            if !params.contains(&p.as_str()) {
                params.push(p);
            }
        }
    }
    let mut out = String::from("experiment,config");
    for p in &params {
        out.push(',');
        out.push_str(&csv_field(p));
    }
    out.push_str(",metric,x,mean,ci_low,ci_high,raw_mean,n\n");
    for e in &results.experiments {
        for c in &e.configs {
            let mut prefix = format!("{},{}", csv_field(&e.id), csv_field(&c.label));
            for p in &params {
                prefix.push(',');
                if e.swept.iter().any(|s| s == p)
                    && let Some(v) = c.params.get(*p)
                {
                    prefix.push_str(&csv_field(&fmt_value(v)));
                }
            }
            for cv in &c.curves {
                for i in 0..cv.x.len() {
                    out.push_str(&format!(
                        "{prefix},{},{},{},{},{},{},{}\n",
                        metric_name(cv.metric),
                        cv.x[i],
                        cv.mean[i],
                        opt_num(cv.ci_low[i]),
                        opt_num(cv.ci_high[i]),
                        cv.raw_mean[i],
                        cv.n[i]
                    ));
                }
            }
        }
    }
    out
}

/// Escape text for a Markdown table cell.
fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// GitHub's heading anchor.
pub fn github_anchor(s: &str) -> String {
    s.chars()
        .filter_map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                Some(c.to_lowercase().next().unwrap_or(c))
            } else if c == ' ' {
                Some('-')
            } else {
                None
            }
        })
        .collect()
}

/// A minimal Markdown-to-HTML conversion for descriptions: paragraphs, `code`, **bold**,
/// everything else escaped.
pub fn md_to_html(s: &str) -> String {
    let mut out = String::new();
    for para in s.split("\n\n").map(str::trim).filter(|p| !p.is_empty()) {
        out.push_str(&format!("<p>{}</p>\n", inline_md_html(para)));
    }
    out
}

/// Inline Markdown to HTML: `code` and **bold**, everything else escaped.
pub fn inline_md_html(s: &str) -> String {
    let esc = svg::esc(s);
    let mut html = String::new();
    for (i, seg) in esc.split('`').enumerate() {
        if i % 2 == 1 {
            html.push_str(&format!("<code>{seg}</code>"));
        } else {
            for (j, b) in seg.split("**").enumerate() {
                if j % 2 == 1 {
                    html.push_str(&format!("<strong>{b}</strong>"));
                } else {
                    html.push_str(b);
                }
            }
        }
    }
    html
}

fn action_name(d: (i32, i32)) -> (&'static str, &'static str) {
    match d {
        (0, 1) => ("up", "↑"),
        (1, 0) => ("right", "→"),
        (0, -1) => ("down", "↓"),
        (-1, 0) => ("left", "←"),
        (1, 1) => ("up-right", "↗"),
        (1, -1) => ("down-right", "↘"),
        (-1, -1) => ("down-left", "↙"),
        (-1, 1) => ("up-left", "↖"),
        (0, 0) => ("stay", "•"),
        _ => ("move", "?"),
    }
}

/// The greedy policy as rows of arrows (top row first).
fn policy_grid(dp: &crate::analysis::DpSummary) -> Option<String> {
    let l = dp.layout.as_ref()?;
    let mut grid = vec![vec![String::from("#"); l.width]; l.height];
    for (s, &(x, y)) in l.cells.iter().enumerate() {
        let g = dp.greedy.get(s).cloned().unwrap_or_default();
        let mut cell: String = g
            .iter()
            .map(|&a| action_name(l.actions.get(a).copied().unwrap_or((9, 9))).1)
            .collect();
        if g.len() == dp.n_actions && dp.n_actions > 1 {
            cell = "*".into();
        }
        if l.goals.iter().any(|(p, _)| *p == (x, y)) {
            cell = "G".into();
        } else if l.cliffs.contains(&(x, y)) {
            // The agent never stands on a cliff cell: entering one sends it to the start.
            cell = "C".into();
        }
        if y < l.height && x < l.width {
            grid[l.height - 1 - y][x] = cell;
        }
    }
    let w = grid
        .iter()
        .flatten()
        .map(|c| c.chars().count())
        .max()
        .unwrap_or(1);
    let lines: Vec<String> = grid
        .iter()
        .map(|row| {
            row.iter()
                .map(|c| format!("{c:<w$}"))
                .collect::<Vec<_>>()
                .join(" ")
                .trim_end()
                .to_string()
        })
        .collect();
    Some(lines.join("\n"))
}

fn hyper_rows(e: &ExperimentResult) -> Vec<Value> {
    let mut rows = Vec::new();
    for p in &e.swept {
        let mut vals: Vec<String> = Vec::new();
        for c in &e.configs {
            if let Some(v) = c.params.get(p) {
                let s = fmt_value(v);
                if !vals.contains(&s) {
                    vals.push(s);
                }
            }
        }
        rows.push(json!({"param": p, "param_md": md_cell(p), "kind": "swept",
            "values": vals.join(", "), "values_md": md_cell(&format!("{{{}}}", vals.join(", ")))}));
    }
    // Fixed environment parameters collapse into one row: `name: kind; k=v, ...`.
    let env: Vec<(&String, &Value)> = e
        .fixed
        .iter()
        .filter(|(p, _)| p.starts_with("environment."))
        .collect();
    for (p, v) in &e.fixed {
        if p.starts_with("environment.") {
            continue;
        }
        rows.push(json!({"param": p, "param_md": md_cell(p), "kind": "fixed",
            "values": fmt_value(v), "values_md": md_cell(&fmt_value(v))}));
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
            .map(|(p, v)| format!("{}={}", &p["environment.".len()..], fmt_value(v)))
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
            json!({"param": "environment", "param_md": "environment", "kind": "fixed",
            "values": text, "values_md": md_cell(&text)}),
        );
    }
    rows
}

fn smoothing_words(s: &crate::suite::model::Smoothing) -> String {
    match s.method {
        SmoothingMethod::SavitzkyGolay => format!(
            "Savitzky-Golay, window {}, polynomial order {}",
            s.window, s.order
        ),
        SmoothingMethod::MovingAverage => format!("centred moving average, window {}", s.window),
        SmoothingMethod::None => "none".into(),
    }
}

/// The template context.
pub fn view(results: &Results, figures: &[Vec<Figure>]) -> Value {
    let mut experiments = Vec::new();
    for (ei, e) in results.experiments.iter().enumerate() {
        let figs = figures.get(ei).map(Vec::as_slice).unwrap_or(&[]);
        let by_id: BTreeMap<&str, (usize, &ConfigResult)> = e
            .configs
            .iter()
            .enumerate()
            .map(|(i, c)| (c.id.as_str(), (i, c)))
            .collect();
        let mut summary = Vec::new();
        if let Some(r) = &e.ranking {
            for (rank, id) in r.order.iter().enumerate() {
                let Some(&(_, c)) = by_id.get(id.as_str()) else {
                    continue;
                };
                let Some(m) = &c.metrics else { continue };
                summary.push(json!({
                    "rank": rank + 1,
                    "id": c.id,
                    "label": c.label,
                    "label_md": md_cell(&c.label),
                    "best": *id == r.best,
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
        }
        let label_of = |id: &str| {
            by_id
                .get(id)
                .map(|(_, c)| c.label.clone())
                .unwrap_or_default()
        };
        let ranking_text = e.ranking.as_ref().map(|r| {
            let best = by_id.get(r.best.as_str()).and_then(|(_, c)| c.metrics.as_ref());
            let mut t = format!(
                "Best configuration by final mean: **{}** ({}).",
                label_of(&r.best),
                best.map(|m| f3(m.final_mean)).unwrap_or_default()
            );
            let reps = e.configs.iter().filter(|c| c.metrics.is_some()).map(|c| c.repetitions);
            let most = reps.clone().max().unwrap_or(0);
            if reps.clone().any(|n| n < most) {
                t.push_str(&format!(
                    " Configurations are ranked among those with {most} repetitions first; those with fewer follow, as their means are too uncertain to be called best."
                ));
            }
            match (&r.runner_up, r.p_value) {
                (Some(ru), Some(p)) => {
                    let stat = match (r.t, r.df) {
                        (Some(tv), Some(df)) => format!("t = {:.3}, df = {:.1}, ", tv, df),
                        _ => String::new(),
                    };
                    t.push_str(&format!(
                        " Compared with the runner-up, {}, by Welch's two-sample t-test (unequal variances, two-sided) on the per-repetition final means: {}{}, so the difference is {} at the 0.05 level.",
                        label_of(ru),
                        stat,
                        p_value(p),
                        if p < 0.05 { "statistically significant" } else { "not statistically significant" }
                    ));
                }
                (Some(ru), None) => t.push_str(&format!(
                    " It cannot be tested against the runner-up, {}, with Welch's t-test: fewer than two repetitions.",
                    label_of(ru)
                )),
                _ => {}
            }
            t
        });
        let mut dps = Vec::new();
        for (ci_, c) in e.configs.iter().enumerate() {
            let Some(dp) = &c.dp else { continue };
            let actions: Vec<(i32, i32)> = dp
                .layout
                .as_ref()
                .map(|l| l.actions.clone())
                .unwrap_or_default();
            let q_start: Vec<Value> = dp
                .q_start
                .iter()
                .enumerate()
                .map(|(a, v)| {
                    let name = actions
                        .get(a)
                        .map(|&d| action_name(d).0.to_string())
                        .unwrap_or_else(|| format!("a={a}"));
                    json!({"action": a, "name": name, "value": f3(*v)})
                })
                .collect();
            let [rm, rlo, rhi] = dp.avg_reward_per_step_rollouts;
            let dfigs: Vec<Value> = figs
                .iter()
                .filter(|f| f.dp_config == Some(ci_))
                .map(|f| json!({"path": f.path, "title": f.title, "svg": f.svg}))
                .collect();
            dps.push(json!({
                "label": c.label,
                "v_start": f3(dp.v_start),
                "q_start": q_start,
                "sweeps": dp.sweeps,
                "converged": dp.converged,
                "final_delta": format!("{:.2e}", dp.final_delta),
                "exact": dp.avg_reward_per_step.map(f3).unwrap_or_else(|| "— (the greedy policy does not terminate)".into()),
                "expected_return": dp.expected_return.map(f3).unwrap_or_else(|| "—".into()),
                "expected_length": dp.expected_length.map(f3).unwrap_or_else(|| "—".into()),
                "rollouts": f3(rm),
                "rollouts_ci": format!("[{}, {}]", f3(rlo), f3(rhi)),
                "rollout_episodes": dp.rollout_episodes,
                "rollout_steps": dp.rollout_steps,
                "agree": dp.rollouts_agree.map(|a| if a { "yes" } else { "no" }).unwrap_or("—"),
                "policy": policy_grid(dp),
                "figures": dfigs,
            }));
        }
        let curve_figs: Vec<Value> = figs
            .iter()
            .filter(|f| f.dp_config.is_none())
            .map(|f| json!({"path": f.path, "title": f.title, "svg": f.svg}))
            .collect();
        let metrics: Vec<CurveMetric> = e.figures.iter().map(|f| f.metric).collect();
        let mut figures_note = Vec::new();
        if metrics.iter().any(|m| *m != CurveMetric::Episodes) {
            figures_note.push(format!(
                "Curves: mean over repetitions, smoothed ({}); shaded band: 95% CI across repetitions of each repetition's smoothed curve.",
                smoothing_words(&e.smoothing)
            ));
        }
        if metrics.contains(&CurveMetric::Episodes) {
            figures_note.push(
                "Episodes completed: mean over repetitions with a 95% CI band (not smoothed)."
                    .to_string(),
            );
        }
        if metrics.contains(&CurveMetric::Reward)
            && e.configs.iter().any(|c| c.dp_reference.is_some())
        {
            figures_note
                .push("Dashed line: the DP optimum's average reward per timestep.".to_string());
        }
        let smoothing = smoothing_words(&e.smoothing);
        let title = if e.title.is_empty() {
            e.id.clone()
        } else {
            e.title.clone()
        };
        experiments.push(json!({
            "id": e.id,
            "title": title,
            "anchor": github_anchor(&title),
            "description": e.description,
            "description_html": md_to_html(&e.description),
            "hyperparameters": hyper_rows(e),
            "summary": summary,
            "ranking_text_html": ranking_text.as_deref().map(inline_md_html),
            "ranking_text": ranking_text,
            "figures": curve_figs,
            "dp": dps,
            "smoothing": smoothing,
            "figures_note": figures_note.join(" "),
        }));
    }
    json!({
        "suite": results.suite,
        "title": if results.title.is_empty() { results.suite.clone() } else { results.title.clone() },
        "description": results.description,
        "description_html": md_to_html(&results.description),
        "digest": results.digest,
        "seed": results.seed,
        "version": results.rlsuite_version,
        "file": results.file,
        "overrides": results.overrides,
        "command": results.command,
        "final_percent": format!("{}", (results.final_fraction * 1000.0).round() / 10.0),
        "ranking_test": crate::analysis::RANKING_TEST,
        "checks": results.checks.iter().map(|c| json!({
            "name": c.name,
            "name_md": md_cell(&c.name),
            "experiment": c.experiment,
            "passed": c.passed,
            "result": if c.passed { "pass" } else { "FAIL" },
            "detail": c.detail,
            "detail_md": md_cell(&c.detail),
            "detail_html": inline_md_html(&c.detail),
        })).collect::<Vec<_>>(),
        "checks_passed": results.checks.iter().filter(|c| c.passed).count(),
        "experiments": experiments,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers() {
        assert_eq!(
            github_anchor("2. On-policy vs off-policy (SARSA)"),
            "2-on-policy-vs-off-policy-sarsa"
        );
        assert_eq!(csv_field("a, b"), "\"a, b\"");
        assert_eq!(csv_field("x\"y"), "\"x\"\"y\"");
        assert_eq!(fmt_value(&json!(0.05)), "0.05");
        assert_eq!(fmt_value(&json!("q_learning")), "q_learning");
        assert_eq!(short_param("algorithm.learning_rate"), "alpha");
        assert_eq!(md_cell("a|b"), "a\\|b");
        assert_eq!(
            md_to_html("Uses `x<y` and **bold**.\n\nSecond"),
            "<p>Uses <code>x&lt;y</code> and <strong>bold</strong>.</p>\n<p>Second</p>\n"
        );
        assert_eq!(f3(-0.0001), "0.000");
    }
}
