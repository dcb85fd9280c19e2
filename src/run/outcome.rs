//! What one repetition yields, in a compact form the cache can store.
//!
//! A learner reports each reward and each episode end to a [`Recorder`]; the rewards are
//! kept run-length encoded (a gridworld's rewards are long runs of the step reward), so a
//! 50 000-step curve takes a few kilobytes and every repetition of a suite fits in memory.

use crate::run::algo::Budget;
use crate::run::indicator::{Compiled, IndicatorSeries};
use serde::{Deserialize, Serialize};

/// The first capacity of a recorder's reward runs and episodes: a typical repetition's.
const FIRST_RUNS: usize = 4096;
const FIRST_EPISODES: usize = 2048;
/// The most entries a buffer is grown to at once, to what its budget allows (beyond,
/// it doubles as a `Vec` does).
const MOST_AT_ONCE: usize = 1 << 20;

/// One finished (or truncated) episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Environment steps taken in the repetition when the episode ended.
    pub end: u64,
    /// The episode's undiscounted return.
    pub ret: f64,
    /// Its length in steps.
    pub length: u64,
    /// `true` when it ended in a terminal state, `false` when truncated (max length or budget).
    pub terminated: bool,
}

/// The rewards of a repetition, run-length encoded: `(reward, count)` in time order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardRuns(pub Vec<(f64, u64)>);

impl RewardRuns {
    /// Total number of timesteps.
    pub fn len(&self) -> u64 {
        self.0.iter().map(|r| r.1).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Iterate the reward of every timestep in order.
    pub fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        self.0
            .iter()
            .flat_map(|&(r, n)| std::iter::repeat_n(r, n as usize))
    }

    /// Write every timestep's reward into `out` (which must have `len()` entries).
    pub fn decode_into(&self, out: &mut [f64]) {
        let mut t = 0usize;
        for &(r, n) in &self.0 {
            let n = n as usize;
            out[t..t + n].fill(r);
            t += n;
        }
    }
}

/// Collects the per-step rewards and episodes of one learning repetition.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    runs: Vec<(f64, u64)>,
    episodes: Vec<EpisodeRecord>,
    t: u64,
    ep_return: f64,
    ep_len: u64,
    /// Compiled indicators (usually none) and the table width they index with.
    indicators: Vec<Compiled>,
    n_actions: usize,
    /// Prediction learners: the RMS error after every episode.
    rms: Vec<f64>,
    /// Planning learners: their model-based updates.
    planning: Option<PlanningRecord>,
    /// The most reward runs and episodes the budget allows (0: unknown): what the
    /// buffers grow to once their first capacity is spent, so a repetition of many short
    /// episodes (Blackjack's 1.5 steps) grows each buffer once instead of copying it at
    /// every doubling.
    most_runs: usize,
    most_episodes: usize,
}

impl Recorder {
    /// A recorder with room for a typical repetition (a few thousand reward runs and
    /// episodes), so the step loop rarely has to grow its buffers.
    pub fn new() -> Self {
        Recorder {
            runs: Vec::with_capacity(FIRST_RUNS),
            episodes: Vec::with_capacity(FIRST_EPISODES),
            ..Self::default()
        }
    }

    /// This recorder, its buffers to grow at once to what `budget` allows: at most one
    /// reward run per step, and one episode per step and per episode of the budget.
    pub fn sized_for(mut self, budget: &Budget) -> Self {
        let steps = match (budget.timesteps, budget.episodes, budget.max_episode_length) {
            (Some(t), _, _) => Some(t),
            (None, Some(e), Some(l)) => e.checked_mul(l),
            _ => None,
        };
        let episodes = match (steps, budget.episodes) {
            (Some(t), Some(e)) => Some(t.min(e)),
            (t, e) => t.or(e),
        };
        let most = |n: Option<u64>| n.map_or(0, |n| n.min(MOST_AT_ONCE as u64) as usize);
        self.most_runs = most(steps);
        self.most_episodes = most(episodes);
        self
    }

    /// A recorder that also records `indicators`, compiled for an environment whose
    /// tables have `n_actions` columns.
    pub fn with_indicators(indicators: Vec<Compiled>, n_actions: usize) -> Self {
        Recorder {
            indicators,
            n_actions,
            ..Self::new()
        }
    }

    /// Record one environment step: action `a` taken in `s` gave `reward`.
    #[inline(always)]
    pub fn step(&mut self, s: usize, a: usize, reward: f64) {
        if !self.indicators.is_empty() {
            self.observe(s * self.n_actions + a);
        }
        self.t += 1;
        self.ep_len += 1;
        self.ep_return += reward;
        match self.runs.last_mut() {
            Some((r, n)) if r.to_bits() == reward.to_bits() => *n += 1,
            _ => {
                if self.runs.len() == self.runs.capacity() {
                    grow(&mut self.runs, self.most_runs);
                }
                self.runs.push((reward, 1))
            }
        }
    }

    #[cold]
    #[inline(never)]
    fn observe(&mut self, i: usize) {
        for ind in &mut self.indicators {
            ind.observe(i);
        }
    }

    /// Close the current episode; `terminated` is `false` for a truncated episode.
    /// An empty episode (no step since the last end) is not recorded.
    pub fn end_episode(&mut self, terminated: bool) {
        if self.ep_len == 0 {
            return;
        }
        if !self.indicators.is_empty() {
            self.end_indicators();
        }
        if self.episodes.len() == self.episodes.capacity() {
            grow(&mut self.episodes, self.most_episodes);
        }
        self.episodes.push(EpisodeRecord {
            end: self.t,
            ret: self.ep_return,
            length: self.ep_len,
            terminated,
        });
        self.ep_return = 0.0;
        self.ep_len = 0;
    }

    #[cold]
    #[inline(never)]
    fn end_indicators(&mut self) {
        for ind in &mut self.indicators {
            ind.end_episode();
        }
    }

    /// As [`Self::end_episode`] for a prediction learner: the episode's end and the RMS
    /// error of the estimates after it, recorded together (nothing for an empty episode).
    pub fn end_episode_rms(&mut self, terminated: bool, rms: f64) {
        let before = self.episodes.len();
        self.end_episode(terminated);
        if self.episodes.len() > before {
            self.rms.push(rms);
        }
    }

    /// Record the RMS error after the episode last closed (a prediction learner that
    /// closes its episodes itself, e.g. through `Episode::collect`).
    pub fn push_rms(&mut self, rms: f64) {
        if self.rms.len() < self.episodes.len() {
            self.rms.push(rms);
        }
    }

    /// Environment steps recorded so far.
    #[inline(always)]
    pub fn timesteps(&self) -> u64 {
        self.t
    }

    /// Episodes closed so far.
    pub fn episodes(&self) -> usize {
        self.episodes.len()
    }

    /// Record a planning learner's counts (kept until [`Self::finish`]).
    pub fn set_planning(&mut self, planning: PlanningRecord) {
        self.planning = Some(planning);
    }

    /// Finish: closes a trailing partial episode as truncated.
    pub fn finish(mut self, q: Vec<f64>) -> LearningOutcome {
        self.end_episode(false);
        // A buffer grown to the budget keeps its capacity: shrinking it would leave it a
        // small mapping of its own, and the next repetition's would be mapped afresh (its
        // pages faulted in again) instead of reusing the freed one.
        LearningOutcome {
            rewards: RewardRuns(self.runs),
            episodes: self.episodes,
            q,
            indicators: self.indicators.into_iter().map(Compiled::finish).collect(),
            rms: self.rms,
            planning: self.planning,
        }
    }

    /// Finish a prediction learner's repetition: the estimates `v` (one per state) and
    /// the RMS error `rms` they have now, recorded for a trailing partial episode.
    pub fn finish_prediction(mut self, v: Vec<f64>, rms: f64) -> LearningOutcome {
        self.end_episode_rms(false, rms);
        self.finish(v)
    }
}

/// Make room in the full `v`: up to `most` entries at once when that is more than it
/// holds, else double.
#[cold]
#[inline(never)]
fn grow<T>(v: &mut Vec<T>, most: usize) {
    let len = v.len();
    if most > len {
        v.reserve_exact(most - len);
    } else {
        v.reserve(len.max(1));
    }
}

/// What a learning repetition yields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningOutcome {
    /// The reward at every timestep (the course's metric).
    pub rewards: RewardRuns,
    /// Every episode, in order.
    pub episodes: Vec<EpisodeRecord>,
    /// The final Q-table, `q[s * n_actions + a]` (a prediction learner's: its state
    /// values, `v[s]`).
    pub q: Vec<f64>,
    /// The suite's indicators, in their order: per timestep or per episode.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub indicators: Vec<IndicatorSeries>,
    /// Prediction learners: the RMS error of the estimates against the true values
    /// after every episode (one per episode; empty for control learners).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rms: Vec<f64>,
    /// Planning learners (Dyna-Q, Dyna-Q+, prioritized sweeping): their model-based
    /// updates, counted apart from the environment steps of the budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planning: Option<PlanningRecord>,
}

/// What a planning learner counts in one repetition (`docs/src/planning.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlanningRecord {
    /// Simulated (planning) updates of the Q-table from the learned model.
    pub updates: u64,
    /// Q-table updates (real and planning) made until the greedy path from the start
    /// first had the optimal length (within the learner's tolerance); `None` when it never
    /// did within the budget or the environment is not deterministic.
    pub updates_to_optimal: Option<u64>,
}

/// The Q-table at one sweep of value iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QSnapshot {
    /// The sweep after which the table was taken (1-based).
    pub sweep: u32,
    /// `q[s * n_actions + a]`.
    pub q: Vec<f64>,
}

/// Greedy rollouts' estimate of the average reward per timestep, with a 95% CI.
///
/// The ratio estimator over `n` independent episodes with returns `R_i` and lengths `L_i`:
/// `mean = sum R_i / sum L_i`, and the delta-method interval
/// `mean +- 1.96 * sqrt(s^2 / n) / mean(L)`, `s^2` the sample variance of
/// `R_i - mean * L_i` (zero width for one episode or a deterministic environment).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutEstimate {
    /// Greedy episodes run (each cut after the rollout length cap).
    pub episodes: u64,
    /// Their total number of steps.
    pub steps: u64,
    /// Total reward / total steps.
    pub mean: f64,
    /// Lower end of the 95% confidence interval.
    pub ci_low: f64,
    /// Upper end of the 95% confidence interval.
    pub ci_high: f64,
}

/// What Q-value iteration yields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DpOutcome {
    pub n_actions: usize,
    /// Sweeps performed.
    pub sweeps: u32,
    /// The largest absolute change in the last sweep.
    pub final_delta: f64,
    /// Whether `final_delta` fell below the threshold within the sweep cap.
    pub converged: bool,
    /// The Q-tables the suite asked to record.
    pub snapshots: Vec<QSnapshot>,
    /// The final Q-table.
    pub q: Vec<f64>,
    /// `V*(start) = max_a Q*(start, a)`.
    pub v_start: f64,
    /// `Q*(start, a)` for every action.
    pub q_start: Vec<f64>,
    /// The greedy action(s) of every state (all maximal actions).
    pub greedy: Vec<Vec<usize>>,
    /// Expected return from the start under the greedy policy (ties uniform), from the model.
    pub expected_return: Option<f64>,
    /// Expected episode length from the start under the greedy policy, from the model.
    pub expected_length: Option<f64>,
    /// `expected_return / expected_length`: the optimal average reward per timestep,
    /// exactly; `None` when the greedy policy does not reach a terminal state.
    pub avg_reward_per_step: Option<f64>,
    /// The same estimated by greedy episodes in the environment.
    pub rollouts: RolloutEstimate,
}

/// What one repetition of any algorithm yields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Outcome {
    Learning(LearningOutcome),
    Dp(DpOutcome),
    /// An external agent failed; the configuration is reported as failed.
    Failed(crate::run::agent::AgentFailure),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blackjack-like episodes: one or two steps each, rewards -1, 0 and 1.
    fn record(mut rec: Recorder, steps: u64) -> Recorder {
        for t in 0..steps {
            rec.step(0, 0, (t % 3) as f64 - 1.0);
            if t % 3 != 1 {
                rec.end_episode(true);
            }
        }
        rec
    }

    #[test]
    fn a_recorder_sized_for_its_budget_grows_once_and_records_the_same() {
        let budget = Budget::timesteps(30_000);
        let grown = record(Recorder::new().sized_for(&budget), 30_000);
        // Past the first capacity, each buffer went straight to the budget's bound.
        assert_eq!(grown.episodes.capacity(), 30_000);
        assert_eq!(grown.runs.capacity(), 30_000);
        let sized = grown.finish(Vec::new());
        let plain = record(Recorder::new(), 30_000).finish(Vec::new());
        assert_eq!(sized, plain);
        assert_eq!(sized.episodes.len(), 20_000);
        // An episode budget bounds the episodes; both bound the steps with a cap.
        let r = Recorder::new().sized_for(&Budget {
            timesteps: None,
            episodes: Some(5_000),
            max_episode_length: Some(3),
        });
        assert_eq!((r.most_runs, r.most_episodes), (15_000, 5_000));
        let r = Recorder::new().sized_for(&Budget::episodes(7));
        assert_eq!((r.most_runs, r.most_episodes), (0, 7));
    }
}
