//! From results to what the templates and files need: figures, `curves.csv`, and the
//! template context with every number formatted and every suite-supplied text escaped
//! for its format (`*_md` fields for Markdown, `*_html` fields already HTML).
//!
//! - [`labels`]: names for people (ε, α, "Q-learning"), configuration labels;
//! - [`figures`]: the SVG figures and their styling;
//! - [`tables`]: hyperparameters, summary, pivot table;
//! - [`dp`]: dynamic-programming results;
//! - [`learned`]: the learned greedy policies (figures and their exact values);
//! - [`markdown`]: Markdown escaping and the description converter;
//! - [`csv`]: the curves file, `curves.csv`;
//! - `prose.rs`: the finding, the ranking paragraph, the bands' kind and the sandbox notes.

pub mod csv;
pub mod dp;
pub mod figures;
pub mod labels;
pub mod learned;
pub mod markdown;
mod prose;
pub mod tables;

pub use csv::curves_csv;
pub use figures::{Figure, FigureKind, build_figures};
pub use markdown::{github_anchor, inline_md_html, md_to_html};

use crate::analysis::{ConfigResult, Results};
use crate::report::svg::esc;
use crate::suite::model::CurveMetric;
use labels::display_label;
use markdown::{md_block, md_code, md_fence, md_text};
use prose::{band_words, finding, ranking_text, sandbox_notes};
use serde_json::{Value, json};
use std::collections::BTreeMap;

/// A summary table of more rows than this shows only its top [`SUMMARY_TOP`] rows where
/// the section opens; every row is in the details.
pub const SUMMARY_ROWS: usize = 40;
/// The rows a cut summary shows.
pub const SUMMARY_TOP: usize = 10;

/// The command the README teaches for `command` (`rlsuite run X` is `cargo run -- run X`
/// in a clone of the repository).
pub fn cargo_command(command: &str) -> String {
    match command.strip_prefix("rlsuite ") {
        Some(rest) => format!("cargo run -- {rest}"),
        None => command.to_string(),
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

/// The template context.
pub fn view(results: &Results, figures: &[Vec<Figure>]) -> Value {
    let mut experiments = Vec::new();
    let mut notes_given: Vec<String> = Vec::new();
    for (ei, e) in results.experiments.iter().enumerate() {
        let figs = figures.get(ei).map(Vec::as_slice).unwrap_or(&[]);
        let by_id: BTreeMap<&str, (usize, &ConfigResult)> = e
            .configs
            .iter()
            .enumerate()
            .map(|(i, c)| (c.id.as_str(), (i, c)))
            .collect();
        let summary = tables::summary_rows(e, &by_id);
        let ranking_md = ranking_text(e, &by_id, &|s| md_text(s), &|s| format!("**{s}**"));
        let ranking_html =
            ranking_text(e, &by_id, &|s| esc(s), &|s| format!("<strong>{s}</strong>"));
        let dps: Vec<Value> = e
            .configs
            .iter()
            .enumerate()
            .filter_map(|(i, c)| Some(dp::dp_view(e, c, i, c.dp.as_ref()?, figs)))
            .collect();
        let fig_json = |f: &Figure| json!({"path": f.path, "title": f.title, "title_md": md_text(&f.title), "svg": f.svg});
        let curve_figs: Vec<Value> = figs
            .iter()
            .filter(|f| f.kind == FigureKind::Curves)
            .map(fig_json)
            .collect();
        let learned_figs: Vec<Value> = figs
            .iter()
            .filter(|f| f.kind == FigureKind::Learned)
            .map(fig_json)
            .collect();
        let finding_md = finding(e, &by_id, &|s| md_text(s), &|s| format!("**{s}**"));
        let finding_html = finding(e, &by_id, &|s| esc(s), &|s| format!("<strong>{s}</strong>"));
        let finding_plain = finding(e, &by_id, &|s| s.to_string(), &|s| s.to_string());
        // A summary of more than SUMMARY_ROWS rows shows its top rows; the rest go to the details.
        let summary_cut = summary.len() > SUMMARY_ROWS;
        let summary_top: Vec<Value> = summary
            .iter()
            .take(if summary_cut {
                SUMMARY_TOP
            } else {
                summary.len()
            })
            .cloned()
            .collect();
        // The notes describe the figures drawn (a figure spec selecting nothing draws none).
        let metrics: Vec<CurveMetric> = figs.iter().filter_map(|f| f.metric).collect();
        let mut figures_note = Vec::new();
        let bands = band_words(results, e);
        if metrics.iter().any(|m| *m != CurveMetric::Episodes) {
            figures_note.push(format!(
                "Curves: mean over repetitions, smoothed ({}); shaded band: pointwise 95% {} across repetitions of each repetition's smoothed curve (an interval at each point, not a simultaneous band), clamped to the range of the values smoothed.",
                tables::smoothing_words(&e.smoothing),
                bands
            ));
        }
        if metrics.contains(&CurveMetric::Episodes) {
            figures_note.push(format!(
                "Episodes completed: mean over repetitions with a pointwise 95% {bands} band (not smoothed)."
            ));
        }
        if figs.iter().any(|f| f.few_reps) {
            figures_note.push(
                "Bands wider than a fifth of the axis (few repetitions) are drawn lighter and cut at the axis.".to_string(),
            );
        }
        // The learned policies are drawn in the details, with their own note.
        let learned_note = figs
            .iter()
            .any(|f| f.kind == FigureKind::Learned)
            .then_some("Learned policies: the final Q-table of one repetition of each configuration; arrows: its greedy action(s).");
        if figs.iter().any(|f| f.dp_line) {
            figures_note
                .push("Dashed line: the DP optimum's average reward per timestep.".to_string());
        }
        let title = if e.title.is_empty() {
            e.id.clone()
        } else {
            e.title.clone()
        };
        let note = figures_note.join(" ");
        let failures: Vec<Value> = e
            .configs
            .iter()
            .filter_map(|c| c.failure.as_ref().map(|f| (c, f)))
            .map(|(c, f)| {
                let stderr = f.stderr.trim_end();
                json!({
                    "label": display_label(e, c, &[]),
                    "label_md": md_text(&display_label(e, c, &[])),
                    "repetition": f.repetition,
                    "step": f.step,
                    "phase": f.phase,
                    "message": f.message,
                    "message_md": md_text(&f.message),
                    "line": f.line,
                    "line_md": f.line.as_deref().map(md_code),
                    "stderr": stderr,
                    "stderr_fence": md_fence(stderr),
                })
            })
            .collect();
        let mut notes: Vec<&String> = Vec::new();
        for n in e.configs.iter().flat_map(|c| &c.notes) {
            if !notes.contains(&n) {
                notes.push(n);
            }
        }
        let confined: Vec<String> = sandbox_notes(&e.configs);
        notes.extend(confined.iter());
        let notes_md: Vec<String> = notes.iter().map(|n| md_text(n)).collect();
        experiments.push(json!({
            "failures": failures,
            "notes": notes,
            "notes_md": notes_md,
            "id": e.id,
            "id_md": md_code(&e.id),
            "title": title,
            "title_md": md_text(&title),
            "anchor": github_anchor(&title),
            "description": e.description,
            "description_md": md_block(&e.description),
            "description_html": md_to_html(&e.description),
            "hyperparameters": tables::hyper_rows(e).into_iter().map(|mut h| {
                // A note on a parameter is given once, where it first appears.
                if let Some(n) = h.get("note").and_then(Value::as_str).map(str::to_string) {
                    if notes_given.contains(&n) {
                        h["note"] = Value::Null;
                    } else {
                        notes_given.push(n);
                    }
                }
                h
            }).collect::<Vec<_>>(),
            "summary": summary,
            "summary_top": summary_top,
            "summary_cut": summary_cut,
            "planning": tables::planning_rows(e),
            "finding": finding_plain,
            "finding_md": finding_md,
            "finding_html": finding_html,
            "learned_figures": learned_figs,
            "learned_note": learned_note,
            "dp_details": figs.iter().any(|f| f.kind == FigureKind::QGrid),
            "pivot": tables::pivot(e),
            "learned": learned::rows(e),
            "ranking_text_html": ranking_html,
            "ranking_text": ranking_md,
            "figures": curve_figs,
            "dp": dps,
            "smoothing": tables::smoothing_words(&e.smoothing),
            "figures_note": note,
            "stats": crate::report::stats_view::experiment(results, e),
            "evaluation": crate::report::evaluation_view::experiment(e, figs),
            "adaptive": crate::report::adaptive_view::experiment(e),
            "aggregates": crate::report::aggregate_view::experiment(e, results.statistics.resamples),
            "figures_note_md": md_text(&note),
        }));
    }
    let title = if results.title.is_empty() {
        results.suite.clone()
    } else {
        results.title.clone()
    };
    json!({
        "suite": results.suite,
        "title": title,
        "title_md": md_text(&title),
        "description": results.description,
        "description_md": md_block(&results.description),
        "description_html": md_to_html(&results.description),
        "digest": results.digest,
        "digest_md": md_code(&results.digest),
        "seed": results.seed,
        "version": results.rlsuite_version,
        "version_md": md_text(&results.rlsuite_version),
        "file": results.file,
        "file_md": md_code(&results.file),
        "overrides": results.overrides,
        "overrides_md": results.overrides.iter().map(|o| md_code(o)).collect::<Vec<_>>().join(", "),
        "command": results.command,
        "command_cargo": cargo_command(&results.command),
        "command_fence": md_fence(&format!("{}\n{}", results.command, cargo_command(&results.command))),
        "final_percent": format!("{}", (results.final_fraction * 1000.0).round() / 10.0),
        "ranking_test": crate::analysis::RANKING_TEST,
        "intervals": crate::report::stats_view::intervals_words(&results.statistics),
        "grading": results.grading.as_ref().map(|g| json!({
            "checks": g.checks.iter().map(|c| md_text(c)).collect::<Vec<_>>(),
            "checks_html": g.checks.clone(),
            "rows": g.agents.iter().zip(&g.cells).zip(&g.passed).zip(&g.earned).map(|(((a, cells), n), e)| json!({
                "agent": a,
                "agent_md": md_code(a),
                "cells": cells.iter().map(|c| match c.as_ref().map(|c| c.outcome) {
                    Some(crate::analysis::checks::Outcome::Passed) => "pass",
                    Some(crate::analysis::checks::Outcome::Skipped) => "skipped",
                    Some(_) => "FAIL",
                    None => "—",
                }).collect::<Vec<_>>(),
                "passed": n,
                "points": format!("{} of {}", crate::report::grades::points(*e), crate::report::grades::points(g.max_points)),
            })).collect::<Vec<_>>(),
        })),
        "checks": results.checks.iter().map(|c| json!({
            "name": match &c.agent {
                Some(a) => format!("{} [agent {a}]", c.name),
                None => c.name.clone(),
            },
            "name_md": match &c.agent {
                Some(a) => format!("{} \\[agent {}\\]", md_text(&c.name), md_code(a)),
                None => md_text(&c.name),
            },
            "experiment": c.experiment,
            "experiment_md": md_code(&c.experiment),
            "passed": c.passed,
            "skipped": c.skipped,
            "result": if c.passed { "pass" } else if c.skipped { "skipped" } else { "FAIL" },
            "detail": c.detail,
            "detail_md": md_text(&c.detail),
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
    use markdown::md_text;

    #[test]
    fn helpers() {
        assert_eq!(
            github_anchor("2. On-policy vs off-policy (SARSA)"),
            "2-on-policy-vs-off-policy-sarsa"
        );
        assert_eq!(md_text("a|b"), "a\\|b");
        assert_eq!(
            md_to_html("Uses `x<y` and **bold**.\n\nSecond"),
            "<p>Uses <code>x&lt;y</code> and <strong>bold</strong>.</p>\n<p>Second</p>\n"
        );
        assert_eq!(f3(-0.0001), "0.000");
        assert_eq!(dp::sci(0.0), "0");
        assert_eq!(dp::sci(3.2e-4), "3.20e-4");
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
    fn markdown_escaping_lets_no_raw_html_through() {
        use markdown::{md_block, md_code, md_fence};
        let hostile = "<script>alert(1)</script> <img src=x onerror=alert(1)> [x](javascript:alert(1)) &amp; |";
        let t = md_text(hostile);
        assert!(
            !t.contains('<') && !t.contains("&amp;amp;") || !t.contains('<'),
            "{t}"
        );
        assert!(!t.contains("](") || t.contains("\\]("), "{t}");
        // Descriptions stay Markdown, but tags become text (outside code, where GitHub
        // shows them literally anyway).
        let d = md_block("*ok* <b>bold</b> `a<b` &copy;\n```\n<raw>\n```\n<i>");
        assert_eq!(
            d,
            "*ok* &lt;b>bold&lt;/b> `a<b` &amp;copy;\n```\n<raw>\n```\n&lt;i>"
        );
        // An unclosed fence is closed so it cannot swallow the report.
        assert!(md_block("```\n<x>").ends_with("\n```"));
        assert_eq!(md_code("a`b"), "`` a`b ``");
        assert_eq!(md_code("plain"), "`plain`");
        assert_eq!(md_fence("x ``` y"), "````");
    }

    #[test]
    fn policy_grid_marks_walls_cliffs_and_goals() {
        let r = crate::report::tests::snapshot_results();
        let mut d = r.experiments[0].configs[0].dp.clone().unwrap();
        let l = d.layout.as_mut().unwrap();
        // The corridor: 5 x 3, cliff (1..=3, 0), goal (4, 0); make (2, 1) a wall.
        l.walls.push((2, 1));
        let grid = dp::policy_grid(&d).unwrap();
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
        let figs = build_figures(&r);
        let q = figs[0]
            .iter()
            .find(|f| f.kind == FigureKind::QGrid)
            .unwrap();
        assert!(q.dp_config == Some(0));
        assert!(!q.svg.contains("wind") && q.svg.contains("orange: cliff"));
        let p = figs[0]
            .iter()
            .find(|f| f.kind == FigureKind::Policy)
            .unwrap();
        assert!(p.svg.contains("arrows: greedy action(s)"));
    }

    #[test]
    fn huge_grids_are_summarised_not_drawn() {
        let mut r = crate::report::tests::snapshot_results();
        let d = r.experiments[0].configs[0].dp.as_mut().unwrap();
        let l = d.layout.as_mut().unwrap();
        let (w, h) = (1000usize, 1000usize);
        l.width = w;
        l.height = h;
        l.cells = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).collect();
        d.greedy = vec![vec![0]; w * h];
        let figs = build_figures(&r);
        assert!(
            figs[0].iter().all(|f| f.dp_config.is_none()),
            "no grid figures"
        );
        let v = view(&r, &figs);
        let dpv = &v["experiments"][0]["dp"][0];
        assert!(dpv["policy"].is_null());
        assert!(
            dpv["size_note"]
                .as_str()
                .unwrap()
                .contains("1000 x 1000 (1000000 states)")
        );
        let size: usize = figs.iter().flatten().map(|f| f.svg.len()).sum();
        assert!(size < 2_000_000, "{size}");
        // The reports themselves stay small.
        let (md, html) = crate::report::render(&r, &figs, None).unwrap();
        assert!(
            md.len() + html.len() < 20_000_000,
            "{} + {}",
            md.len(),
            html.len()
        );
        assert!(md.contains("1000 x 1000 (1000000 states)"));
    }
}
