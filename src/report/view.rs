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
    /// The metric of a learning-curve figure (`None` for Q-grids).
    pub metric: Option<CurveMetric>,
    /// Whether the figure draws a dashed DP-optimum reference line.
    pub dp_line: bool,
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
        CurveMetric::Indicator => "indicator",
    }
}

/// The name of a curve in `curves.csv`: its metric, or `indicator:NAME`.
fn curve_name(c: &Curve) -> String {
    match &c.indicator {
        Some(i) => format!("indicator:{}", i.name),
        None => metric_name(c.metric).to_string(),
    }
}

/// The curve a figure plots: by metric, and for indicators by name.
fn curve_of<'c>(c: &'c ConfigResult, f: &FigureSpec) -> Option<&'c Curve> {
    c.curves.iter().find(|k| {
        k.metric == f.metric
            && (f.metric != CurveMetric::Indicator
                || k.indicator.as_ref().map(|i| &i.name) == f.indicator.as_ref())
    })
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
        .filter(|c| curve_of(c, f).is_some())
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
            let Some(cv) = curve_of(c, f) else { continue };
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
    let per_episode = selected
        .iter()
        .filter_map(|c| curve_of(c, f)?.indicator.as_ref())
        .any(|i| i.per == crate::run::indicator::Per::Episode);
    let indicator_y = format!(
        "fraction: {}",
        f.indicator.as_deref().unwrap_or("indicator")
    );
    let (x_label, y_label) = match f.metric {
        CurveMetric::Reward => ("timestep", "reward per timestep"),
        CurveMetric::Episodes => ("timestep", "episodes completed"),
        CurveMetric::Return => ("episode", "return per episode"),
        CurveMetric::Indicator if per_episode => ("episode", indicator_y.as_str()),
        CurveMetric::Indicator => ("timestep", indicator_y.as_str()),
    };
    let title = f.title.clone().unwrap_or_else(|| match f.metric {
        CurveMetric::Reward => format!("{}: learning curves", e.title),
        CurveMetric::Episodes => format!("{}: episodes completed", e.title),
        CurveMetric::Return => format!("{}: return per episode", e.title),
        CurveMetric::Indicator => format!(
            "{}: {}",
            e.title,
            f.indicator.as_deref().unwrap_or("indicator")
        ),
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
                        metric: Some(f.metric),
                        dp_line: chart.panels.iter().any(|p| !p.hlines.is_empty()),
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
                        metric: None,
                        dp_line: false,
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
                        csv_field(&curve_name(cv)),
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

/// A minimal Markdown-to-HTML conversion for descriptions: paragraphs (blank-line
/// separated), `- ` lists, and the inline forms of [`inline_md_html`]; everything else is
/// escaped.
pub fn md_to_html(s: &str) -> String {
    let mut out = String::new();
    let mut para: Vec<&str> = Vec::new();
    let mut items: Vec<String> = Vec::new();
    fn flush_para(para: &mut Vec<&str>, out: &mut String) {
        if !para.is_empty() {
            out.push_str(&format!("<p>{}</p>\n", inline_md_html(&para.join("\n"))));
            para.clear();
        }
    }
    fn flush_list(items: &mut Vec<String>, out: &mut String) {
        if !items.is_empty() {
            out.push_str("<ul>\n");
            for i in items.iter() {
                out.push_str(&format!("<li>{}</li>\n", inline_md_html(i)));
            }
            out.push_str("</ul>\n");
            items.clear();
        }
    }
    for line in s.lines() {
        let t = line.trim();
        if t.is_empty() {
            flush_para(&mut para, &mut out);
            flush_list(&mut items, &mut out);
        } else if let Some(item) = t.strip_prefix("- ") {
            flush_para(&mut para, &mut out);
            items.push(item.trim().to_string());
        } else if let Some(last) = items.last_mut().filter(|_| line.starts_with([' ', '\t'])) {
            // An indented line continues the list item.
            last.push('\n');
            last.push_str(t);
        } else {
            flush_list(&mut items, &mut out);
            para.push(t);
        }
    }
    flush_para(&mut para, &mut out);
    flush_list(&mut items, &mut out);
    out
}

/// Inline Markdown to HTML: `` `code` ``, `**bold**`, `*emphasis*` and `_emphasis_`
/// (underscores only at word boundaries, so `snake_case` stays as it is); unmatched
/// markers stay literal and everything else is escaped.
pub fn inline_md_html(s: &str) -> String {
    let c: Vec<char> = s.chars().collect();
    let mut out = String::new();
    inline_into(&c, &mut out);
    out
}

fn inline_into(c: &[char], out: &mut String) {
    let esc = |ch: char, out: &mut String| out.push_str(&svg::esc(ch.encode_utf8(&mut [0; 4])));
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch == '`'
            && let Some(j) = (i + 1..c.len()).find(|&j| c[j] == '`')
        {
            out.push_str("<code>");
            for &x in &c[i + 1..j] {
                esc(x, out);
            }
            out.push_str("</code>");
            i = j + 1;
            continue;
        }
        if ch == '*' || ch == '_' {
            let run = c[i..].iter().take_while(|&&x| x == ch).count();
            let double = ch == '*' && run >= 2;
            let n = if double { 2 } else { 1 };
            if (ch == '*' || run == 1)
                && let Some(j) = emphasis_close(c, i, n)
            {
                let tag = if double { "strong" } else { "em" };
                out.push_str(&format!("<{tag}>"));
                inline_into(&c[i + n..j], out);
                out.push_str(&format!("</{tag}>"));
                i = j + n;
                continue;
            }
            // Not an emphasis: the markers are text.
            let n = if ch == '_' { run } else { n };
            for _ in 0..n {
                esc(ch, out);
            }
            i += n;
            continue;
        }
        esc(ch, out);
        i += 1;
    }
}

/// The index of the marker closing the emphasis opened by the `n` markers at `i`, if
/// they open one: a non-space follows the opener and precedes the closer; for `_`, no
/// letter or digit precedes the opener or follows the closer. Code spans are skipped;
/// inside `*...*`, so are `**...**` pairs.
fn emphasis_close(c: &[char], i: usize, n: usize) -> Option<usize> {
    let m = c[i];
    let alnum = |k: Option<&char>| k.is_some_and(|x| x.is_alphanumeric());
    let space = |k: Option<&char>| k.is_none_or(|x| x.is_whitespace());
    if space(c.get(i + n)) || (m == '_' && i > 0 && alnum(c.get(i - 1))) {
        return None;
    }
    let mut j = i + n;
    while j < c.len() {
        if c[j] == '`'
            && let Some(k) = (j + 1..c.len()).find(|&k| c[k] == '`')
        {
            j = k + 1;
            continue;
        }
        let run = c[j..].iter().take_while(|&&x| x == m).count();
        if run == 0 {
            j += 1;
            continue;
        }
        let closes = j > i + n && !space(c.get(j - 1)) && (m != '_' || !alnum(c.get(j + run)));
        if m == '*' && n == 1 && run >= 2 {
            // A `**...**` inside `*...*`: skip the whole pair.
            if let Some(k) = emphasis_close(c, j, 2) {
                j = k + 2;
                continue;
            }
        }
        // `_` emphasis closes with a single `_` (`__` is text).
        let fits = if m == '_' { run == 1 } else { run >= n };
        if closes && fits {
            // `***` closing `**`: the last two close it (`**a *b***`).
            return Some(if n == 2 { j + run - 2 } else { j });
        }
        j += run;
    }
    None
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
        } else if l.walls.contains(&(x, y)) {
            // Walls are states the agent never enters.
            cell = "#".into();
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
        // The notes describe the figures drawn (a figure spec selecting nothing draws none).
        let metrics: Vec<CurveMetric> = figs.iter().filter_map(|f| f.metric).collect();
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
        if figs.iter().any(|f| f.dp_line) {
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
            "skipped": c.skipped,
            "result": if c.passed { "pass" } else if c.skipped { "skipped" } else { "FAIL" },
            "detail": c.detail,
            "detail_md": md_cell(&c.detail),
            "detail_html": inline_md_html(&c.detail),
        })).collect::<Vec<_>>(),
        "checks_passed": results.checks.iter().filter(|c| c.passed).count(),
        "checks_skipped": results.checks.iter().filter(|c| c.skipped && !c.passed).count(),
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

    #[test]
    fn markdown_to_html() {
        assert_eq!(
            inline_md_html("a *em* b _em2_ **bold** `c*d*` <x> & \"q\""),
            "a <em>em</em> b <em>em2</em> <strong>bold</strong> <code>c*d*</code> &lt;x&gt; &amp; &quot;q&quot;"
        );
        // Underscores inside words, lone and spaced markers, and `__` stay text.
        assert_eq!(
            inline_md_html("q_learning and epsilon_greedy, 2 * 3 * 4, *open, __init__"),
            "q_learning and epsilon_greedy, 2 * 3 * 4, *open, __init__"
        );
        assert_eq!(
            inline_md_html("*em with **bold** inside* and **bold with *em***"),
            "<em>em with <strong>bold</strong> inside</em> and <strong>bold with <em>em</em></strong>"
        );
        assert_eq!(inline_md_html("`unclosed *x*"), "`unclosed <em>x</em>");
        assert_eq!(
            md_to_html(
                "The wind of the column the agent *leaves*.\nSecond line.\n\n- one `x`\n- two\n  continued\n\nAfter."
            ),
            "<p>The wind of the column the agent <em>leaves</em>.\nSecond line.</p>\n<ul>\n<li>one <code>x</code></li>\n<li>two\ncontinued</li>\n</ul>\n<p>After.</p>\n"
        );
        assert_eq!(
            md_to_html("Text\n- item"),
            "<p>Text</p>\n<ul>\n<li>item</li>\n</ul>\n"
        );
        assert_eq!(md_to_html(""), "");
    }

    #[test]
    fn policy_grid_marks_walls_cliffs_and_goals() {
        let r = crate::report::tests::snapshot_results();
        let mut dp = r.experiments[0].configs[0].dp.clone().unwrap();
        let l = dp.layout.as_mut().unwrap();
        // The corridor: 5 x 3, cliff (1..=3, 0), goal (4, 0); make (2, 1) a wall.
        l.walls.push((2, 1));
        let grid = policy_grid(&dp).unwrap();
        let rows: Vec<&str> = grid.lines().collect();
        assert_eq!(rows.len(), 3);
        let cells: Vec<&str> = rows[1].split_whitespace().collect();
        assert_eq!(cells[2], "#", "{grid}");
        let bottom: Vec<&str> = rows[2].split_whitespace().collect();
        assert_eq!(&bottom[1..], ["C", "C", "C", "G"], "{grid}");
        assert_eq!(grid.matches('#').count(), 1);
    }

    #[test]
    fn notes_and_captions_match_the_figures() {
        let mut r = crate::report::tests::snapshot_results();
        let note = |r: &Results| {
            let v = view(r, &build_figures(r));
            v["experiments"][1]["figures_note"]
                .as_str()
                .unwrap()
                .to_string()
        };
        assert!(note(&r).contains("Dashed line: the DP optimum"));
        // No DP reference: no dashed line in the figure, none in the note.
        for c in &mut r.experiments[1].configs {
            c.dp_reference = None;
        }
        let figs = build_figures(&r);
        assert!(!figs[1][0].dp_line && !figs[1][0].svg.contains("DP optimum"));
        assert!(!note(&r).contains("Dashed"), "{}", note(&r));
        // Episodes figures never have one, even with a DP reference.
        let mut r = crate::report::tests::snapshot_results();
        for f in &mut r.experiments[1].figures {
            f.metric = CurveMetric::Episodes;
        }
        assert!(!build_figures(&r)[1][0].dp_line);
        let n = note(&r);
        assert!(
            !n.contains("Dashed") && n.starts_with("Episodes completed"),
            "{n}"
        );
        // The Q-grid of a grid without wind says nothing of wind, but of the cliff.
        let q = &build_figures(&r)[0][0];
        assert!(q.dp_config == Some(0));
        assert!(!q.svg.contains("wind") && q.svg.contains("orange: cliff"));
    }
}
