//! What a configuration's cache entries may hold ([`Limits`]): the bounds every entry
//! read from a cache is checked against, from the configuration's budget and environment
//! alone, before and after decoding.

use crate::exec::pack::MAX_ENTRY_BYTES;
use crate::run::algo::{AlgorithmSpec, Budget};
use crate::run::env::{EnvSpec, EnvVisitor, Environment};
use crate::run::indicator::{IndicatorSpec, Per};
use crate::run::outcome::Outcome;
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
}

impl Limits {
    pub fn for_config(c: &RunConfig) -> Self {
        let b = &c.budget;
        let by_episodes = match (b.episodes, b.max_episode_length) {
            (Some(e), Some(l)) => e.saturating_mul(l),
            _ => u64::MAX,
        };
        Limits {
            budget: *b,
            dp: matches!(c.algorithm, AlgorithmSpec::QValueIteration(_)),
            max_steps: b.timesteps.unwrap_or(u64::MAX).min(by_episodes),
            q_len: table_len(&c.environment),
            q_optional: c.algorithm.external().is_some(),
            indicators: Vec::new(),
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
            let per_step = 60u64.saturating_add(10u64.saturating_mul(self.indicators.len() as u64));
            self.max_steps
                .saturating_mul(per_step)
                .saturating_add(q.saturating_mul(9))
                .saturating_add(4096)
        };
        body.min(MAX_ENTRY_BYTES)
    }

    /// Why a decoded outcome does not fit the budget, if it does not.
    pub(crate) fn misfit(&self, o: &Outcome) -> Option<String> {
        match o {
            Outcome::Dp(d) if self.dp => (d.q.len() != self.q_len)
                .then(|| format!("a Q-table of {} values, expected {}", d.q.len(), self.q_len)),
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
                    None
                }
            }
            _ => Some("the entry is of another kind of algorithm".into()),
        }
    }
}

/// States x actions of an environment.
fn table_len(env: &EnvSpec) -> usize {
    struct Size;
    impl EnvVisitor for Size {
        type Output = usize;
        fn visit<E: Environment>(self, env: &E) -> usize {
            env.n_states().saturating_mul(env.n_actions())
        }
    }
    env.visit(Size)
}
