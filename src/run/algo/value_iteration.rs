//! Q-value iteration (dynamic programming on the exact model), Sutton & Barto (2018) §4.4 (value iteration), on Q. Full
//! sweeps over every state and action,
//!
//! `Q(s,a) <- sum_{s'} p(s'|s,a) * ( r(s,a,s') + gamma * max_{a'} Q(s',a') )`,
//!
//! until the largest absolute change of any `Q(s,a)` in a sweep is below `threshold`.
//! Sweeps update the table in place by default (state by state, action by action, like the
//! course's code); `in_place: false` gives synchronous sweeps from the previous table.
//!
//! Then the greedy policy (uniform over the actions within `tie_tolerance` of the maximum)
//! is evaluated from the start state, exactly from the model and by greedy rollouts in
//! the environment (see [`greedy_eval`]).

use crate::run::algo::greedy_eval;
use crate::run::env::{Environment, Model};
use crate::run::outcome::{DpOutcome, QSnapshot};
use crate::run::policy::max_value;
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which sweeps' Q-tables to record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Snapshots {
    /// A named selection.
    Preset(SnapshotPreset),
    /// These sweep numbers (0 is the initial all-zero table; numbers past the last sweep
    /// are skipped).
    Sweeps(Vec<u32>),
}

/// A named selection of sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SnapshotPreset {
    /// Sweep 1, sweep `ceil(K / 2)` and the last sweep `K`.
    FirstMiddleLast,
    /// Only the last sweep.
    Last,
    /// None.
    None,
}

/// Parameters of Q-value iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ValueIterationParams {
    /// Discount gamma.
    #[serde(default = "crate::run::algo::defaults::gamma")]
    pub gamma: f64,
    /// Stop when the largest absolute change of a sweep is below this (> 0).
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// Stop after this many sweeps even if not converged.
    #[serde(default = "default_max_sweeps")]
    pub max_sweeps: u32,
    /// Update the table in place during a sweep (the course's code) or synchronously.
    #[serde(default = "default_true")]
    pub in_place: bool,
    /// The Q-tables to record: `first_middle_last`, `last`, `none`, or a list of sweeps.
    #[serde(default = "default_snapshots")]
    pub snapshots: Snapshots,
    /// Actions within this of the maximum count as greedy (ties, broken uniformly).
    #[serde(default = "default_tie_tolerance")]
    pub tie_tolerance: f64,
    /// Greedy episodes run in the environment to estimate the average reward per step.
    #[serde(default = "default_rollout_episodes")]
    pub rollout_episodes: u64,
    /// Each greedy rollout episode is cut after this many steps.
    #[serde(default = "default_rollout_max_length")]
    pub rollout_max_length: u64,
}

/// The most greedy rollout episodes (their returns are kept for the estimate).
pub const MAX_ROLLOUT_EPISODES: u64 = 10_000_000;

fn default_threshold() -> f64 {
    0.001
}
fn default_max_sweeps() -> u32 {
    10_000
}
fn default_true() -> bool {
    true
}
fn default_snapshots() -> Snapshots {
    Snapshots::Preset(SnapshotPreset::FirstMiddleLast)
}
fn default_tie_tolerance() -> f64 {
    1e-9
}
fn default_rollout_episodes() -> u64 {
    1000
}
fn default_rollout_max_length() -> u64 {
    10_000
}

impl Default for ValueIterationParams {
    fn default() -> Self {
        ValueIterationParams {
            gamma: crate::run::algo::defaults::gamma(),
            threshold: default_threshold(),
            max_sweeps: default_max_sweeps(),
            in_place: true,
            snapshots: default_snapshots(),
            tie_tolerance: default_tie_tolerance(),
            rollout_episodes: default_rollout_episodes(),
            rollout_max_length: default_rollout_max_length(),
        }
    }
}

impl ValueIterationParams {
    pub(crate) fn problems(&self, out: &mut Vec<(String, String)>) {
        super::discount(self.gamma, out);
        let mut bad = |p: &str, m: String| out.push((p.into(), m));
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            bad(
                "threshold",
                format!("must be a finite number > 0, found {}", self.threshold),
            );
        }
        if self.max_sweeps == 0 {
            bad("max_sweeps", "must be at least 1, found 0".into());
        }
        if !(self.tie_tolerance.is_finite() && self.tie_tolerance >= 0.0) {
            bad(
                "tie_tolerance",
                format!("must be a finite number >= 0, found {}", self.tie_tolerance),
            );
        }
        if self.rollout_episodes == 0 {
            bad("rollout_episodes", "must be at least 1, found 0".into());
        }
        if self.rollout_episodes > MAX_ROLLOUT_EPISODES {
            bad(
                "rollout_episodes",
                format!(
                    "must be at most {MAX_ROLLOUT_EPISODES} (each is kept for the estimate), found {}",
                    self.rollout_episodes
                ),
            );
        }
        if self.rollout_max_length == 0 {
            bad("rollout_max_length", "must be at least 1, found 0".into());
        }
    }
}

/// One sweep; returns the largest absolute change. `prev` is scratch for synchronous sweeps.
fn sweep(model: &Model, q: &mut [f64], prev: &mut [f64], gamma: f64, in_place: bool) -> f64 {
    let na = model.n_actions();
    if !in_place {
        prev.copy_from_slice(q);
    }
    let mut delta: f64 = 0.0;
    for s in 0..model.n_states() {
        for a in 0..model.actions(s) {
            let src: &[f64] = if in_place { q } else { prev };
            let new: f64 = model
                .outcomes(s, a)
                .iter()
                .map(|t| {
                    let row = &src[t.next * na..t.next * na + model.actions(t.next)];
                    t.prob * (t.reward + gamma * max_value(row))
                })
                .sum();
            let i = s * na + a;
            delta = delta.max((new - q[i]).abs());
            q[i] = new;
        }
    }
    delta
}

/// The result of iterating to the threshold.
pub struct Solution {
    pub q: Vec<f64>,
    pub sweeps: u32,
    pub final_delta: f64,
    pub converged: bool,
}

/// Iterate from the all-zero table until the threshold (or `max_sweeps`, or `stop_after`
/// sweeps), calling `each(sweep, q)` after every sweep.
pub fn solve(
    model: &Model,
    p: &ValueIterationParams,
    stop_after: u32,
    mut each: impl FnMut(u32, &[f64]),
) -> Solution {
    let n = model.n_states() * model.n_actions();
    let (mut q, mut prev) = (vec![0.0; n], vec![0.0; n]);
    let (mut k, mut delta) = (0, f64::INFINITY);
    while k < p.max_sweeps.min(stop_after) && delta >= p.threshold {
        delta = sweep(model, &mut q, &mut prev, p.gamma, p.in_place);
        k += 1;
        each(k, &q);
    }
    Solution {
        q,
        sweeps: k,
        final_delta: delta,
        converged: delta < p.threshold,
    }
}

/// Run Q-value iteration on an environment's model, then evaluate its greedy policy.
pub fn run<E: Environment>(p: &ValueIterationParams, env: &E, rng: &mut RunRng) -> DpOutcome {
    let model = env.model();
    let na = model.n_actions();
    let wanted: Vec<u32> = match &p.snapshots {
        Snapshots::Sweeps(v) => v.clone(),
        _ => Vec::new(),
    };
    let mut snapshots = Vec::new();
    if wanted.contains(&0) {
        snapshots.push(QSnapshot {
            sweep: 0,
            q: vec![0.0; model.n_states() * na],
        });
    }
    let sol = solve(&model, p, u32::MAX, |k, q| {
        if wanted.contains(&k) {
            snapshots.push(QSnapshot {
                sweep: k,
                q: q.to_vec(),
            });
        }
    });
    let k = sol.sweeps;
    let preset: Vec<u32> = match p.snapshots {
        Snapshots::Preset(SnapshotPreset::FirstMiddleLast) => vec![1, k.div_ceil(2), k],
        Snapshots::Preset(SnapshotPreset::Last) => vec![k],
        _ => Vec::new(),
    };
    let mut preset: Vec<u32> = preset.into_iter().filter(|&s| s >= 1 && s <= k).collect();
    preset.dedup();
    for s in preset {
        // sweeps are deterministic: re-running to sweep `s` reproduces its table exactly
        let q = if s == k {
            sol.q.clone()
        } else {
            solve(&model, p, s, |_, _| {}).q
        };
        snapshots.push(QSnapshot { sweep: s, q });
    }
    snapshots.sort_by_key(|s| s.sweep);

    let greedy: Vec<Vec<usize>> = (0..model.n_states())
        .map(|s| {
            let r = &sol.q[s * na..s * na + model.actions(s)];
            let m = max_value(r);
            (0..r.len())
                .filter(|&a| r[a] >= m - p.tie_tolerance)
                .collect()
        })
        .collect();
    let start = env.reset(rng);
    // With a start distribution of more than one state (Taxi, Blackjack), the values,
    // the exact evaluation and the rollouts are over the distribution: `q_start` is the
    // expectation of `Q(s, a)` over the starts (for the actions every start has).
    let starts = env.starts();
    let many = starts.len() > 1;
    let q_start = if many {
        let width = starts
            .iter()
            .map(|&(s, _)| model.actions(s))
            .min()
            .unwrap_or(1);
        (0..width)
            .map(|a| starts.iter().map(|&(s, p)| p * sol.q[s * na + a]).sum())
            .collect()
    } else {
        sol.q[start * na..start * na + model.actions(start)].to_vec()
    };
    let v_start = if many {
        starts
            .iter()
            .map(|&(s, p)| p * max_value(&sol.q[s * na..s * na + model.actions(s)]))
            .sum()
    } else {
        max_value(&q_start)
    };
    let exact = if many {
        greedy_eval::exact_over(&model, &greedy, &starts)
    } else {
        greedy_eval::exact(&model, &greedy, start)
    };
    let rollouts = greedy_eval::rollouts(
        env,
        &greedy,
        (!many).then_some(start),
        p.rollout_episodes,
        p.rollout_max_length,
        rng,
    );
    DpOutcome {
        n_actions: na,
        sweeps: sol.sweeps,
        final_delta: sol.final_delta,
        converged: sol.converged,
        snapshots,
        v_start,
        q_start,
        greedy,
        expected_return: exact.map(|e| e.0),
        expected_length: exact.map(|e| e.1),
        avg_reward_per_step: exact.and_then(|(r, l)| (l > 0.0).then_some(r / l)),
        q: sol.q,
        rollouts,
    }
}
