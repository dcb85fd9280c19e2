//! Q-value iteration (dynamic programming on the exact model), ASSIGNMENT.md §2. Full
//! sweeps over every state and action,
//!
//! `Q(s,a) <- sum_{s'} p(s'|s,a) * ( r(s,a,s') + gamma * max_{a'} Q(s',a') )`,
//!
//! until the largest absolute change of any `Q(s,a)` in a sweep is below `threshold`.
//! Sweeps update the table in place by default (state by state, action by action, like the
//! course's code); `in_place: false` gives synchronous sweeps from the previous table.
//!
//! Then, under the greedy policy (uniform over the actions within `tie_tolerance` of the
//! maximum), from the start state:
//! * exactly, from the model: the expected (undiscounted) return `R` and episode length
//!   `L`, solving `x = b + P_pi x` on the non-terminal states reachable from the start
//!   (dense Gaussian elimination with partial pivoting up to 1500 such states, iterative
//!   evaluation beyond); `R / L` is the optimal average reward per step. All three are
//!   `None` when some reachable state cannot reach a terminal state under the policy;
//! * by `rollout_episodes` greedy episodes in the environment (each cut after
//!   `rollout_max_length` steps): the ratio estimator `sum R_i / sum L_i` with a 95%
//!   delta-method confidence interval, `mean +- 1.96 * sqrt(s^2 / n) / mean(L)`, where
//!   `s^2` is the sample variance of `R_i - mean * L_i` over the `n` episodes (zero width
//!   when `n = 1` or the environment is deterministic).

use crate::run::env::{Environment, Model};
use crate::run::outcome::{DpOutcome, QSnapshot, RolloutEstimate};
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
    /// Unused: Q-value iteration has no step size (accepted for uniformity with the learners).
    #[serde(default = "crate::run::algo::defaults::learning_rate")]
    pub learning_rate: f64,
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
            learning_rate: crate::run::algo::defaults::learning_rate(),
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
        for a in 0..na {
            let src: &[f64] = if in_place { q } else { prev };
            let new: f64 = model
                .outcomes(s, a)
                .iter()
                .map(|t| {
                    t.prob * (t.reward + gamma * max_value(&src[t.next * na..(t.next + 1) * na]))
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
            let r = &sol.q[s * na..(s + 1) * na];
            let m = max_value(r);
            (0..na).filter(|&a| r[a] >= m - p.tie_tolerance).collect()
        })
        .collect();
    let start = env.reset(rng);
    let q_start = sol.q[start * na..(start + 1) * na].to_vec();
    let exact = evaluate(&model, &greedy, start);
    let rollouts = rollouts(env, &greedy, start, p, rng);
    DpOutcome {
        n_actions: na,
        sweeps: sol.sweeps,
        final_delta: sol.final_delta,
        converged: sol.converged,
        snapshots,
        v_start: max_value(&q_start),
        q_start,
        greedy,
        expected_return: exact.map(|e| e.0),
        expected_length: exact.map(|e| e.1),
        avg_reward_per_step: exact.and_then(|(r, l)| (l > 0.0).then_some(r / l)),
        q: sol.q,
        rollouts,
    }
}

/// Expected undiscounted return and episode length from `start` under the policy that is
/// uniform over `greedy[s]`; `None` when a terminal state is not reached with probability 1.
pub fn evaluate(model: &Model, greedy: &[Vec<usize>], start: usize) -> Option<(f64, f64)> {
    let ns = model.n_states();
    if model.is_terminal(start) {
        return Some((0.0, 0.0));
    }
    let succ = |s: usize| {
        greedy[s]
            .iter()
            .flat_map(move |&a| model.outcomes(s, a).iter().filter(|t| t.prob > 0.0))
    };
    // the non-terminal states reachable from the start, numbered 0..m
    let mut index = vec![usize::MAX; ns];
    let mut states = vec![start];
    index[start] = 0;
    let mut i = 0;
    while i < states.len() {
        for t in succ(states[i]) {
            if !model.is_terminal(t.next) && index[t.next] == usize::MAX {
                index[t.next] = states.len();
                states.push(t.next);
            }
        }
        i += 1;
    }
    let m = states.len();
    // every one of them must reach a terminal state: backward search from the exits
    let mut exits = vec![false; m];
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); m];
    for (j, &s) in states.iter().enumerate() {
        for t in succ(s) {
            if model.is_terminal(t.next) {
                exits[j] = true;
            } else {
                preds[index[t.next]].push(j);
            }
        }
    }
    let mut stack: Vec<usize> = (0..m).filter(|&j| exits[j]).collect();
    let mut reaches = exits.clone();
    while let Some(j) = stack.pop() {
        for &k in &preds[j] {
            if !reaches[k] {
                reaches[k] = true;
                stack.push(k);
            }
        }
    }
    if reaches.iter().any(|r| !r) {
        return None;
    }
    // x = b + P x  for  x = (return, length), b = (expected reward, 1)
    let mut p_rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m];
    let mut b = vec![(0.0, 1.0); m];
    for (j, &s) in states.iter().enumerate() {
        let w = 1.0 / greedy[s].len() as f64;
        for t in succ(s) {
            b[j].0 += w * t.prob * t.reward;
            if !model.is_terminal(t.next) {
                p_rows[j].push((index[t.next], w * t.prob));
            }
        }
    }
    let x = if m <= 1500 {
        gauss(&p_rows, &b)
    } else {
        iterate(&p_rows, &b)
    };
    Some(x[0])
}

/// Solve `(I - P) x = b` (two right-hand sides) by Gaussian elimination, partial pivoting.
fn gauss(p_rows: &[Vec<(usize, f64)>], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let m = b.len();
    let w = m + 2;
    let mut a = vec![0.0; m * w];
    for j in 0..m {
        a[j * w + j] += 1.0;
        for &(k, p) in &p_rows[j] {
            a[j * w + k] -= p;
        }
        a[j * w + m] = b[j].0;
        a[j * w + m + 1] = b[j].1;
    }
    for c in 0..m {
        let piv = (c..m)
            .max_by(|&i, &j| a[i * w + c].abs().total_cmp(&a[j * w + c].abs()))
            .unwrap();
        if piv != c {
            for k in 0..w {
                a.swap(c * w + k, piv * w + k);
            }
        }
        let d = a[c * w + c];
        for r in c + 1..m {
            let f = a[r * w + c] / d;
            if f != 0.0 {
                for k in c..w {
                    a[r * w + k] -= f * a[c * w + k];
                }
            }
        }
    }
    let mut x = vec![(0.0, 0.0); m];
    for r in (0..m).rev() {
        let (mut s0, mut s1) = (a[r * w + m], a[r * w + m + 1]);
        for k in r + 1..m {
            s0 -= a[r * w + k] * x[k].0;
            s1 -= a[r * w + k] * x[k].1;
        }
        x[r] = (s0 / a[r * w + r], s1 / a[r * w + r]);
    }
    x
}

/// Gauss-Seidel iteration of `x = b + P x` until the largest relative change is below 1e-13.
fn iterate(p_rows: &[Vec<(usize, f64)>], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut x = b.to_vec();
    for _ in 0..10_000_000 {
        let mut change: f64 = 0.0;
        for j in 0..b.len() {
            let (mut r, mut l) = b[j];
            for &(k, p) in &p_rows[j] {
                r += p * x[k].0;
                l += p * x[k].1;
            }
            change = change
                .max((r - x[j].0).abs() / (1.0 + r.abs()))
                .max((l - x[j].1).abs() / (1.0 + l));
            x[j] = (r, l);
        }
        if change < 1e-13 {
            break;
        }
    }
    x
}

/// Greedy episodes in the environment: the ratio estimate of the average reward per step.
fn rollouts<E: Environment>(
    env: &E,
    greedy: &[Vec<usize>],
    start: usize,
    p: &ValueIterationParams,
    rng: &mut RunRng,
) -> RolloutEstimate {
    let mut eps: Vec<(f64, f64)> = Vec::with_capacity(p.rollout_episodes as usize);
    for _ in 0..p.rollout_episodes {
        let (mut s, mut ret, mut len) = (start, 0.0, 0u64);
        while len < p.rollout_max_length && !env.is_terminal(s) {
            let g = &greedy[s];
            let st = env.step(s, g[rng.below(g.len())], rng);
            ret += st.reward;
            len += 1;
            s = st.next;
        }
        eps.push((ret, len as f64));
    }
    let n = eps.len() as f64;
    let (tot_r, tot_l) = eps.iter().fold((0.0, 0.0), |a, e| (a.0 + e.0, a.1 + e.1));
    let mean = tot_r / tot_l;
    let var = if eps.len() > 1 {
        eps.iter().map(|(r, l)| (r - mean * l).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let half = 1.96 * (var / n).sqrt() / (tot_l / n);
    RolloutEstimate {
        episodes: eps.len() as u64,
        steps: tot_l as u64,
        mean,
        ci_low: mean - half,
        ci_high: mean + half,
    }
}
