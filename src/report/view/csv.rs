//! `curves.csv`: every curve point in tidy long format.

use super::labels::fmt_value;
use crate::analysis::{Curve, Results};
use crate::suite::model::CurveMetric;

pub fn metric_name(m: CurveMetric) -> &'static str {
    match m {
        CurveMetric::Reward => "reward",
        CurveMetric::Episodes => "episodes",
        CurveMetric::Return => "return",
        CurveMetric::Indicator => "indicator",
        CurveMetric::RmsError => "rms_error",
        CurveMetric::EpisodeLength => "episode_length",
        CurveMetric::CumulativeReward => "cumulative_reward",
    }
}

/// The name of a curve in `curves.csv`: its metric, or `indicator:NAME`.
fn curve_name(c: &Curve) -> String {
    match &c.indicator {
        Some(i) => format!("indicator:{}", i.name),
        None => metric_name(c.metric).to_string(),
    }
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
