//! The sentences of an experiment's section: the finding it opens with, the ranking
//! paragraph, the kind of its curves' bands and how its agents were confined, each
//! written once for every format (`name` escapes a label, `bold` emphasises).

use super::labels::display_label;
use super::{ci, f3};
use crate::analysis::{ConfigResult, Results};
use std::collections::BTreeMap;

/// `p = 0.0123`, or `p < 0.0001`.
fn p_value(p: f64) -> String {
    if p < 0.0001 {
        "p < 0.0001".to_string()
    } else {
        format!("p = {p:.4}")
    }
}

/// The ranking paragraph, with labels and emphasis in one format: `name` escapes a
/// label, `bold` wraps text in bold.
pub(super) fn ranking_text(
    e: &crate::analysis::ExperimentResult,
    by_id: &BTreeMap<&str, (usize, &ConfigResult)>,
    name: &dyn Fn(&str) -> String,
    bold: &dyn Fn(&str) -> String,
) -> Option<String> {
    let r = e.ranking.as_ref()?;
    let label_of = |id: &str| {
        by_id
            .get(id)
            .map(|(_, c)| name(&display_label(e, c, &[])))
            .unwrap_or_default()
    };
    let best = by_id
        .get(r.best.as_str())
        .and_then(|(_, c)| c.metrics.as_ref());
    let mut t = format!(
        "Best configuration by final mean: {} ({}).",
        bold(&label_of(&r.best)),
        best.map(|m| f3(m.final_mean)).unwrap_or_default()
    );
    let (most, fewer) = crate::report::stats_view::repetition_spread(e);
    if fewer {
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
    Some(t)
}

/// The one-line finding an experiment's section opens with: the ranking's outcome in
/// words (the best, whether its lead is significant, how many are tied with it; the
/// selected configuration on its fresh repetitions), or Q-value iteration's result.
/// `name` escapes a label, `bold` wraps text in bold.
pub(super) fn finding(
    e: &crate::analysis::ExperimentResult,
    by_id: &BTreeMap<&str, (usize, &ConfigResult)>,
    name: &dyn Fn(&str) -> String,
    bold: &dyn Fn(&str) -> String,
) -> Option<String> {
    use crate::report::stats_view::{metric_words, ranked, repetition_spread};
    let label_of = |id: &str| {
        by_id
            .get(id)
            .map(|(_, c)| name(&display_label(e, c, &[])))
            .unwrap_or_default()
    };
    let failed = e.configs.iter().filter(|c| c.failure.is_some()).count();
    let failed_words = match failed {
        0 => String::new(),
        1 => " One configuration failed (below).".to_string(),
        n => format!(" {n} configurations failed (below)."),
    };
    let Some(r) = &e.ranking else {
        // Q-value iteration: its result.
        let (c, d) = e
            .configs
            .iter()
            .find_map(|c| c.dp.as_ref().map(|d| (c, d)))?;
        let optimum = match d.avg_reward_per_step {
            Some(v) => format!(
                "the optimal policy earns {} reward per timestep",
                bold(&f3(v))
            ),
            None => "its greedy policy does not reach a terminal state".to_string(),
        };
        let converged = if d.converged {
            format!("converged in {} sweeps", d.sweeps)
        } else {
            format!("did not converge in {} sweeps", d.sweeps)
        };
        return Some(format!(
            "{} {converged}: {optimum} (V*(start) = {}).{failed_words}",
            name(&display_label(e, c, &[])),
            f3(d.v_start)
        ));
    };
    let metric = if r.metric.is_empty() {
        "final_mean"
    } else {
        r.metric.as_str()
    };
    let (value, interval) = by_id
        .get(r.best.as_str())
        .and_then(|(_, c)| c.metrics.as_ref())
        .map(|m| ranked(m, metric))
        .unwrap_or((0.0, None));
    let (most, fewer) = repetition_spread(e);
    let among = if fewer {
        format!(" (among the configurations with {most} repetitions)")
    } else {
        String::new()
    };
    let mut t = format!(
        "{} has the highest {}{among}: {} {}.",
        bold(&label_of(&r.best)),
        metric_words(metric),
        bold(&f3(value)),
        ci(&interval)
    );
    let n = r.comparisons.len();
    let tied = r.tied_for_best.len().saturating_sub(1);
    if n > 0 && tied == 0 {
        t.push_str(&format!(
            " It is significantly ahead of {} (Welch's t-test, Holm-corrected, p < 0.05).",
            if n == 1 {
                "the other configuration".to_string()
            } else {
                format!("each of the other {n}")
            }
        ));
    } else if n > 0 {
        let ahead = n - tied;
        t.push_str(&format!(
            " Its lead is not significant over {tied} other{} (tied for best){}.",
            if tied == 1 { "" } else { "s" },
            if ahead > 0 {
                format!("; it is significantly ahead of the remaining {ahead}")
            } else {
                String::new()
            }
        ));
    }
    if let Some(ev) = &e.evaluation
        && let Some(v) = ev.evaluation_value
    {
        t.push_str(&format!(
            " Rerun on {} fresh repetitions, the configuration selected by tuning scores {}.",
            ev.repetitions,
            f3(v)
        ));
    }
    t.push_str(&failed_words);
    Some(t)
}

/// The kind of the bands of an experiment's curves, in words: Student-t or percentile
/// bootstrap (and the configurations over the bootstrap's size limit, if any).
pub(super) fn band_words(results: &Results, e: &crate::analysis::ExperimentResult) -> String {
    use crate::analysis::band::{BandKind, MAX_BAND_VALUES};
    let kinds: Vec<BandKind> = e
        .configs
        .iter()
        .flat_map(|c| c.curves.iter().map(|k| k.band))
        .collect();
    let boot = kinds.contains(&BandKind::Bootstrap);
    let over = kinds.contains(&BandKind::StudentTOverLimit);
    let b = results.statistics.band_resamples;
    match (boot, over) {
        (true, false) => format!("percentile bootstrap CI ({b} resamples of the repetitions)"),
        (true, true) => format!(
            "percentile bootstrap CI ({b} resamples of the repetitions; Student-t for configurations whose repetitions times plotted points exceed {MAX_BAND_VALUES}, the bootstrap's memory bound)"
        ),
        (false, true) => format!(
            "Student-t CI (not bootstrap: the repetitions times plotted points exceed {MAX_BAND_VALUES}, the bootstrap's memory bound)"
        ),
        (false, false) => "Student-t CI".to_string(),
    }
}

/// How the experiment's external agents were confined, one sentence per distinct way.
pub(super) fn sandbox_notes(configs: &[ConfigResult]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for c in configs {
        let Some(s) = &c.sandbox else { continue };
        let loosened = s
            .loosened
            .iter()
            .filter(|l| *l != "off")
            .map(|l| l.to_string())
            .collect::<Vec<_>>();
        let allowing = if loosened.is_empty() {
            String::new()
        } else {
            format!(", allowing {}", loosened.join(" and "))
        };
        let text = match s.level.as_str() {
            "full" => {
                format!("the agents ran sandboxed (Landlock and seccomp, fully enforced{allowing})")
            }
            "partial" => format!(
                "the agents ran partially sandboxed{allowing}: this kernel lacks {}",
                s.missing.join("; ")
            ),
            _ if s.loosened.iter().any(|l| l == "off") => {
                "the agents ran unconfined (sandbox: off)".to_string()
            }
            _ => format!(
                "the agents ran unconfined: this kernel lacks {}",
                s.missing.join("; ")
            ),
        };
        if !out.contains(&text) {
            out.push(text);
        }
    }
    out
}
