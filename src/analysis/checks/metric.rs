//! What a check reads of a configuration's result: a metric's value by name, and a
//! testable metric's per-repetition values with its interval.

use crate::analysis::results::ConfigResult;

/// The value of check metric `name` of a configuration (`None` when it has none).
pub fn metric(c: &ConfigResult, name: &str) -> Option<f64> {
    let m = c.metrics.as_ref();
    let r = m.and_then(|m| m.returns.as_ref());
    let dp = c.dp.as_ref();
    let g = c.learned.as_ref();
    let lo = |ci: Option<[f64; 2]>| ci.map(|c| c[0]);
    let hi = |ci: Option<[f64; 2]>| ci.map(|c| c[1]);
    match name {
        "final_mean" => m.map(|m| m.final_mean),
        "final_ci95_low" => lo(m?.final_ci95),
        "final_ci95_high" => hi(m?.final_ci95),
        "final_median" => m?.final_median,
        "final_iqm" => m?.final_iqm,
        "auc_mean" => m.map(|m| m.auc_mean),
        "auc_ci95_low" => lo(m?.auc_ci95),
        "auc_ci95_high" => hi(m?.auc_ci95),
        "episodes_mean" => m.map(|m| m.episodes_mean),
        "truncated_mean" => m.map(|m| m.truncated_mean),
        "episode_length_mean" => m?.episode_length_mean,
        "episode_length_ci95_low" => lo(m?.episode_length_ci95),
        "episode_length_ci95_high" => hi(m?.episode_length_ci95),
        "return_final_mean" => r.map(|r| r.final_mean),
        "return_final_ci95_low" => lo(r?.final_ci95),
        "return_final_ci95_high" => hi(r?.final_ci95),
        "return_final_median" => r?.final_median,
        "return_final_iqm" => r?.final_iqm,
        "return_mean" => r.map(|r| r.mean),
        "return_ci95_low" => lo(r?.ci95),
        "return_ci95_high" => hi(r?.ci95),
        "gap_to_optimum" => c.gap_to_optimum,
        "greedy_terminating" => g.map(|g| g.terminating as f64 / g.evaluated as f64),
        "greedy_reward_per_step" => g?.reward_per_step_mean,
        "greedy_reward_per_step_ci95_low" => lo(g?.reward_per_step_ci95),
        "greedy_return" => g?.return_mean,
        "greedy_optimal" => g?.optimal_fraction,
        "greedy_gap_to_optimum" => g?.gap_to_optimum,
        "rms_error_mean" => m?.rms.as_ref().map(|r| r.mean),
        "rms_error_ci95_low" => lo(m?.rms.as_ref()?.ci95),
        "rms_error_ci95_high" => hi(m?.rms.as_ref()?.ci95),
        "rms_error_final" => m?.rms.as_ref().map(|r| r.final_mean),
        "planning_updates_mean" => m?.planning.as_ref().map(|p| p.updates_mean),
        "updates_to_optimal_mean" => m?.planning.as_ref()?.updates_to_optimal_mean,
        "updates_to_optimal_ci95_low" => lo(m?.planning.as_ref()?.updates_to_optimal_ci95),
        "updates_to_optimal_ci95_high" => hi(m?.planning.as_ref()?.updates_to_optimal_ci95),
        "updates_to_optimal_median" => m?.planning.as_ref()?.updates_to_optimal_median,
        "sweeps" => dp.map(|d| d.sweeps as f64),
        "v_start" => dp.map(|d| d.v_start),
        "avg_reward_per_step" => dp.and_then(|d| d.avg_reward_per_step),
        "avg_reward_per_step_rollouts" => dp.map(|d| d.avg_reward_per_step_rollouts[0]),
        _ => None,
    }
}

/// The per-repetition values of a testable metric, and its interval.
pub(super) fn samples(c: &ConfigResult, name: &str) -> Option<(Vec<f64>, Option<[f64; 2]>)> {
    let m = c.metrics.as_ref()?;
    let p = &m.per_repetition;
    let r = m.returns.as_ref();
    let as_f = |v: &[u64]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
    Some(match name {
        "final_mean" => (p.final_.clone(), m.final_ci95),
        "auc_mean" => (p.auc.clone(), m.auc_ci95),
        "episodes_mean" => (as_f(&p.episodes), m.episodes_ci95),
        "episode_length_mean" => (p.episode_length.clone(), m.episode_length_ci95),
        "return_final_mean" => (p.return_final.clone(), r?.final_ci95),
        "return_mean" => (p.return_all.clone(), r?.ci95),
        "rms_error_mean" => (p.rms_error.clone(), m.rms.as_ref()?.ci95),
        _ => return None,
    })
}
