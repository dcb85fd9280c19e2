//! What a configuration's cache entries may hold ([`Limits`]): the bounds every entry
//! read from a cache is checked against, from the configuration's budget and environment
//! alone, before and after decoding.
//!
//! After decoding, an entry must be one the configuration can produce: its kind
//! (learning or Q-value iteration), the timesteps and episodes its budget implies, a
//! Q-table of the environment's shape, one value per step or episode of each indicator
//! series, finite rewards, and episodes that add up: each episode's length is the steps
//! since the one before (within `max_episode_length`), the last ends at the last step,
//! and its return is the sum of its rewards. Q-value iteration's entries: the sweeps
//! within `max_sweeps`, snapshots of the table's shape, one greedy list per state of
//! actions the environment has, and the start state's values a row of the table. These
//! catch entries of another configuration and careless forgeries; a forgery that fits
//! is caught only by recomputing (`--verify-sample`, `verify`).

use crate::exec::pack::MAX_ENTRY_BYTES;
use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::{EnvSpec, EnvVisitor, Environment};
use crate::run::indicator::{IndicatorSpec, Per};
use crate::run::outcome::{DpOutcome, LearningOutcome, Outcome};
use crate::run::policy::max_value;
use crate::suite::plan::RunConfig;

/// What a configuration's entries may hold, from its budget and environment.
#[derive(Clone, Debug)]
pub struct Limits {
    pub(crate) budget: Budget,
    pub(crate) dp: bool,
    /// The most timesteps a repetition can take.
    pub(crate) max_steps: u64,
    /// The Q-table's exact length (states x actions).
    pub(crate) q_len: usize,
    /// Whether the Q-table may be empty (an external agent need not report one).
    pub(crate) q_optional: bool,
    /// The experiment's indicators: how each series is counted.
    pub(crate) indicators: Vec<Per>,
    /// The environment's states and (largest) action count.
    pub(crate) n_states: usize,
    pub(crate) n_actions: usize,
    /// Q-value iteration's `max_sweeps`.
    pub(crate) max_sweeps: u32,
    /// A prediction learner: its table is `V` (one value per state) and it records one
    /// RMS error per episode.
    pub(crate) predicts: bool,
}

impl Limits {
    pub fn for_config(c: &RunConfig) -> Self {
        let b = &c.budget;
        let by_episodes = match (b.episodes, b.max_episode_length) {
            (Some(e), Some(l)) => e.saturating_mul(l),
            _ => u64::MAX,
        };
        let (n_states, n_actions) = table_shape(&c.environment);
        Limits {
            budget: *b,
            dp: matches!(c.algorithm, AlgorithmSpec::QValueIteration(_)),
            max_steps: b.timesteps.unwrap_or(u64::MAX).min(by_episodes),
            q_len: if c.algorithm.predicts() {
                n_states
            } else {
                n_states.saturating_mul(n_actions)
            },
            predicts: c.algorithm.predicts(),
            q_optional: c.algorithm.external().is_some(),
            indicators: Vec::new(),
            n_states,
            n_actions,
            max_sweeps: match &c.algorithm {
                AlgorithmSpec::QValueIteration(p) => p.max_sweeps,
                _ => u32::MAX,
            },
        }
    }

    /// The limits of a configuration of an experiment recording `indicators`.
    pub fn for_unit(c: &RunConfig, indicators: &[IndicatorSpec]) -> Self {
        Limits {
            indicators: indicators.iter().map(|i| i.per).collect(),
            ..Self::for_config(c)
        }
    }

    /// The largest payload an honest repetition of this configuration can produce.
    pub fn max_bytes(&self) -> u64 {
        let q = self.q_len as u64;
        let body = if self.dp {
            // JSON of a few Q-tables, greedy actions and scalars.
            (1u64 << 20).saturating_add(q.saturating_mul(1024))
        } else {
            // At most a run and an episode per step (about 60 bytes in the worst form),
            // and a run per step of each indicator (a varint each).
            // A prediction learner adds an RMS error (8 bytes) per episode.
            let per_step = 60u64
                .saturating_add(10u64.saturating_mul(self.indicators.len() as u64))
                .saturating_add(if self.predicts { 8 } else { 0 });
            self.max_steps
                .saturating_mul(per_step)
                .saturating_add(q.saturating_mul(9))
                .saturating_add(4096)
        };
        body.min(MAX_ENTRY_BYTES)
    }

    /// Why a decoded outcome does not fit the configuration, if it does not: its kind,
    /// budget and shapes, then whether its parts agree.
    pub(crate) fn misfit(&self, o: &Outcome) -> Option<String> {
        match o {
            Outcome::Dp(d) if self.dp => {
                if d.q.len() != self.q_len {
                    Some(format!(
                        "a Q-table of {} values, expected {}",
                        d.q.len(),
                        self.q_len
                    ))
                } else {
                    self.dp_misfit(d)
                }
            }
            Outcome::Learning(l) if !self.dp => {
                let (t, e) = (l.rewards.len(), l.episodes.len() as u64);
                let b = &self.budget;
                let ok = match (b.timesteps, b.episodes) {
                    (Some(bt), None) => t == bt,
                    (None, Some(be)) => e == be && t <= self.max_steps,
                    (Some(bt), Some(be)) => t <= bt && e <= be && (t == bt || e == be),
                    (None, None) => false,
                };
                if !ok {
                    Some(format!(
                        "{t} timesteps and {e} episodes do not fit the budget"
                    ))
                } else if l.q.len() != self.q_len && !(self.q_optional && l.q.is_empty()) {
                    Some(format!(
                        "a Q-table of {} values, expected {}",
                        l.q.len(),
                        self.q_len
                    ))
                } else if l.rms.len() as u64 != if self.predicts { e } else { 0 } {
                    Some(format!(
                        "{} RMS errors, expected {}",
                        l.rms.len(),
                        if self.predicts { e } else { 0 }
                    ))
                } else if l.indicators.len() != self.indicators.len() {
                    Some(format!(
                        "{} indicator series, expected {}",
                        l.indicators.len(),
                        self.indicators.len()
                    ))
                } else if let Some((i, s)) = l
                    .indicators
                    .iter()
                    .zip(&self.indicators)
                    .map(|(s, per)| (s.len(), if *per == Per::Step { t } else { e }))
                    .enumerate()
                    .find(|(_, (n, want))| n != want)
                {
                    Some(format!(
                        "indicator series {} has {} values, expected {}",
                        i + 1,
                        s.0,
                        s.1
                    ))
                } else {
                    self.episodes_misfit(l)
                }
            }
            _ => Some("the entry is of another kind of algorithm".into()),
        }
    }

    /// Whether a learning entry's episodes and rewards agree (see the module doc).
    fn episodes_misfit(&self, l: &LearningOutcome) -> Option<String> {
        let mut rewards = l.rewards.iter();
        let mut end = 0u64;
        for (i, e) in l.episodes.iter().enumerate() {
            let cap = self.budget.max_episode_length.unwrap_or(u64::MAX);
            if e.length == 0 || e.length > cap || e.end != end.saturating_add(e.length) {
                return Some(format!(
                    "episode {} has length {} ending at step {}, which the steps before it and the budget do not allow",
                    i + 1,
                    e.length,
                    e.end
                ));
            }
            end = e.end;
            let mut ret = 0.0f64;
            for _ in 0..e.length {
                match rewards.next() {
                    Some(r) if r.is_finite() => ret += r,
                    _ => {
                        return Some(format!(
                            "episode {} has rewards that are not finite or missing",
                            i + 1
                        ));
                    }
                }
            }
            if ret.to_bits() != e.ret.to_bits() {
                return Some(format!(
                    "episode {} has return {}, but its rewards add up to {ret}",
                    i + 1,
                    e.ret
                ));
            }
        }
        (end != l.rewards.len()).then(|| {
            format!(
                "episodes end at step {end}, the rewards at {}",
                l.rewards.len()
            )
        })
    }

    /// Whether a Q-value iteration entry fits the environment and its parameters.
    fn dp_misfit(&self, d: &DpOutcome) -> Option<String> {
        let na = self.n_actions;
        if d.n_actions != na || d.greedy.len() != self.n_states {
            return Some(format!(
                "{} actions and {} greedy lists, expected {na} and {}",
                d.n_actions,
                d.greedy.len(),
                self.n_states
            ));
        }
        if d.sweeps > self.max_sweeps {
            return Some(format!("{} sweeps, more than max_sweeps", d.sweeps));
        }
        if let Some(s) = d
            .snapshots
            .iter()
            .find(|s| s.q.len() != self.q_len || s.sweep > d.sweeps)
        {
            return Some(format!("a snapshot of sweep {} does not fit", s.sweep));
        }
        if d.greedy.iter().flatten().any(|&a| a >= na) {
            return Some("a greedy action the environment does not have".into());
        }
        let row = d.q_start.len();
        let is_row =
            row <= na && (0..self.n_states).any(|s| d.q[s * na..s * na + row] == d.q_start[..]);
        if !is_row || (row > 0 && max_value(&d.q_start).to_bits() != d.v_start.to_bits()) {
            return Some("the start state's values are not a row of the Q-table".into());
        }
        None
    }
}

/// States and actions of an environment.
fn table_shape(env: &EnvSpec) -> (usize, usize) {
    struct Size;
    impl EnvVisitor for Size {
        type Output = (usize, usize);
        fn visit<E: Environment>(self, env: &E) -> (usize, usize) {
            (env.n_states(), env.n_actions())
        }
    }
    env.visit(Size)
}
