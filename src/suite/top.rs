//! The suite-level rules, checked once the file fits the schema: the suite's name and
//! the experiments' ids (slugs, unique, not too long: they name folders and files), each
//! environment's own problems, the report options (final fraction, points, smoothing,
//! resamples and band resamples), and checks that name an experiment of the suite.

use crate::suite::expand::Problem;
use crate::suite::limits::MAX_RESAMPLES;
use crate::suite::model::SuiteFile;
use crate::suite::path::Path;
use crate::suite::recover::Broken;
use crate::suite::{MAX_BAND_RESAMPLES, MAX_ID_LEN, model, schema};
use std::collections::BTreeSet;

/// The suite-level problems of `suite` (parts `broken` by schema errors are skipped).
pub fn problems(suite: &SuiteFile, broken: &Broken) -> Vec<Problem> {
    let mut problems: Vec<Problem> = Vec::new();
    let at = |s: &str| Path::root().key(s);
    if !is_slug(&suite.name) {
        problems.push(Problem {
            path: at("name"),
            message: format!(
                "expected letters, digits, `_` or `-` (it names the output folder), found `{}`",
                suite.name
            ),
        });
    }
    if suite.experiments.is_empty() {
        problems.push(Problem {
            path: at("experiments"),
            message: "expected at least one experiment, found none".into(),
        });
    }
    let mut ids = BTreeSet::new();
    for (i, e) in suite.experiments.iter().enumerate() {
        let p = at("experiments").index(i).key("id");
        if broken.experiments.contains(&i) {
            ids.insert(e.id.clone());
            continue;
        }
        if !is_slug(&e.id) {
            problems.push(Problem {
                path: p.clone(),
                message: format!("expected letters, digits, `_` or `-`, found `{}`", e.id),
            });
        }
        if !ids.insert(e.id.clone()) {
            problems.push(Problem {
                path: p,
                message: format!("duplicate experiment id `{}`", e.id),
            });
        }
    }
    for (name, env) in &suite.environments {
        for (rel, message) in env.problems() {
            let p = Path::parse(&rel).unwrap_or_default();
            problems.push(Problem {
                path: at("environments").key(name).join(&p),
                message,
            });
        }
    }
    let r = &suite.report;
    if !(r.final_fraction > 0.0 && r.final_fraction <= 1.0) {
        problems.push(Problem {
            path: at("report").key("final_fraction"),
            message: format!("expected a fraction in (0, 1], found {}", r.final_fraction),
        });
    }
    if r.points < 2 {
        problems.push(Problem {
            path: at("report").key("points"),
            message: format!("expected at least 2 points per curve, found {}", r.points),
        });
    }
    check_smoothing(&r.smoothing, &at("report").key("smoothing"), &mut problems);
    // Summary intervals, rankings and aggregates resample whatever `interval` says.
    let resamples = r.statistics.resamples;
    if !(1..=MAX_RESAMPLES).contains(&resamples) {
        problems.push(Problem {
            path: at("report").key("statistics").key("resamples"),
            message: format!(
                "expected between 1 and {MAX_RESAMPLES} bootstrap resamples, found {resamples}"
            ),
        });
    }
    let band_resamples = r.statistics.band_resamples;
    if r.statistics.bands == model::BandMethod::Bootstrap
        && !(1..=MAX_BAND_RESAMPLES).contains(&band_resamples)
    {
        problems.push(Problem {
            path: at("report").key("statistics").key("band_resamples"),
            message: format!(
                "expected between 1 and {MAX_BAND_RESAMPLES} resamples per band, found {band_resamples}"
            ),
        });
    }
    for (i, c) in suite.checks.iter().enumerate() {
        if !broken.checks.contains(&i) && !ids.contains(&c.experiment) {
            let mut message = format!("unknown experiment `{}`", c.experiment);
            if let Some(m) = schema::did_you_mean(&c.experiment, ids.iter().map(String::as_str)) {
                message.push_str(&format!(" (did you mean `{m}`?)"));
            }
            problems.push(Problem {
                path: at("checks").index(i).key("experiment"),
                message,
            });
        }
        // The grade files have a column per check, named by it.
        if let Some(j) = suite.checks[..i].iter().position(|d| d.name == c.name) {
            problems.push(Problem {
                path: at("checks").index(i).key("name"),
                message: format!(
                    "check `{}` is named like checks[{j}]; give each check its own name (the grade files have a column per check)",
                    c.name
                ),
            });
        }
    }

    for (i, e) in suite.experiments.iter().enumerate() {
        if e.id.len() > MAX_ID_LEN {
            problems.push(Problem {
                path: at("experiments").index(i).key("id"),
                message: format!(
                    "expected at most {MAX_ID_LEN} characters (it names figure files), found {}",
                    e.id.len()
                ),
            });
        }
    }
    if suite.name.len() > MAX_ID_LEN {
        problems.push(Problem {
            path: at("name"),
            message: format!(
                "expected at most {MAX_ID_LEN} characters (it names the output folder), found {}",
                suite.name.len()
            ),
        });
    }

    problems
}

pub fn check_smoothing(s: &crate::suite::model::Smoothing, at: &Path, problems: &mut Vec<Problem>) {
    if s.method == crate::suite::model::SmoothingMethod::None {
        return;
    }
    if s.window.is_multiple_of(2) {
        problems.push(Problem {
            path: at.key("window"),
            message: format!("expected an odd window, found {}", s.window),
        });
    }
    if s.method == crate::suite::model::SmoothingMethod::SavitzkyGolay && s.order >= s.window {
        problems.push(Problem {
            path: at.key("order"),
            message: format!(
                "expected a polynomial order below the window ({}), found {}",
                s.window, s.order
            ),
        });
    }
}

fn is_slug(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}
