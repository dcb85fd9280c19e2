//! The k-armed bandit (Sutton & Barto, chapter 2) as a one-step episodic MDP: state 0
//! is the bandit, state 1 is terminal, action `a` pulls arm `a` and ends the episode with
//! a reward from the arm: normal `N(mean_a, reward_sd^2)` or Bernoulli `mean_a`.
//!
//! The arms' means are `means` when given, otherwise drawn from the generator seeded
//! with `seed` (`RunRng::seed_from_u64`), arm by arm: `mean_of_means + sd_of_means *
//! normal()` for normal rewards, `uniform()` for Bernoulli rewards. With
//! `per_repetition: true` every repetition draws its own problem from the seed
//! [`crate::run::env::instance_seed`]`(seed, repetition)`: the chapter's testbed of
//! 2000 bandits is 2000 repetitions.

use crate::run::env::Names;
use crate::run::env::table_env::TableEnv;
use crate::run::env::tables::{RewardDist, Tables};
use crate::run::rng::RunRng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The most arms.
pub const MAX_ARMS: usize = 100_000;

/// Parameters of bandit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BanditParams {
    /// Number of arms k (ignored when `means` is given).
    #[serde(default = "default_arms")]
    pub arms: usize,
    /// The arms' means; drawn from `seed` when absent.
    #[serde(default)]
    pub means: Option<Vec<f64>>,
    /// Reward distribution of an arm: `normal` or `bernoulli`.
    #[serde(default)]
    pub rewards: BanditRewards,
    /// Standard deviation of normal rewards around the arm's mean.
    #[serde(default = "one")]
    pub reward_sd: f64,
    /// Mean of the normal distribution the arms' means are drawn from.
    #[serde(default)]
    pub mean_of_means: f64,
    /// Standard deviation of the normal distribution the arms' means are drawn from.
    #[serde(default = "one")]
    pub sd_of_means: f64,
    /// Seed of the drawn means (the problem's own seed, independent of the suite seed).
    #[serde(default)]
    pub seed: u64,
    /// Each repetition draws its own problem from a seed derived from `seed` and the
    /// repetition index (a family of problems averaged over, as in Figure 2.2).
    #[serde(default)]
    pub per_repetition: bool,
}

/// Reward distribution of the arms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BanditRewards {
    /// `N(mean, reward_sd^2)`.
    #[default]
    Normal,
    /// 1 with probability `mean`, else 0.
    Bernoulli,
}

fn default_arms() -> usize {
    10
}
fn one() -> f64 {
    1.0
}

impl Default for BanditParams {
    fn default() -> Self {
        BanditParams {
            arms: default_arms(),
            means: None,
            rewards: BanditRewards::Normal,
            reward_sd: 1.0,
            mean_of_means: 0.0,
            sd_of_means: 1.0,
            seed: 0,
            per_repetition: false,
        }
    }
}

impl BanditParams {
    /// Semantic problems: `(path relative to the environment, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let finite = |x: f64| x.is_finite();
        match &self.means {
            Some(m) if m.is_empty() || m.len() > MAX_ARMS => out.push((
                "means".into(),
                format!("must list 1 ..= {MAX_ARMS} means, found {}", m.len()),
            )),
            Some(m) => {
                for (i, &v) in m.iter().enumerate() {
                    let ok = match self.rewards {
                        BanditRewards::Normal => finite(v),
                        BanditRewards::Bernoulli => (0.0..=1.0).contains(&v),
                    };
                    if !ok {
                        let want = match self.rewards {
                            BanditRewards::Normal => "a finite number",
                            BanditRewards::Bernoulli => {
                                "a probability in [0, 1] (Bernoulli rewards)"
                            }
                        };
                        out.push((format!("means[{i}]"), format!("must be {want}, found {v}")));
                    }
                }
            }
            None if self.arms == 0 || self.arms > MAX_ARMS => out.push((
                "arms".into(),
                format!("must be in 1 ..= {MAX_ARMS}, found {}", self.arms),
            )),
            None => {}
        }
        if !(finite(self.reward_sd) && self.reward_sd >= 0.0) {
            out.push((
                "reward_sd".into(),
                format!("must be a finite number >= 0, found {}", self.reward_sd),
            ));
        }
        if !finite(self.mean_of_means) {
            out.push((
                "mean_of_means".into(),
                format!("must be a finite number, found {}", self.mean_of_means),
            ));
        }
        if !(finite(self.sd_of_means) && self.sd_of_means >= 0.0) {
            out.push((
                "sd_of_means".into(),
                format!("must be a finite number >= 0, found {}", self.sd_of_means),
            ));
        }
        out
    }

    /// The arms' means: the given ones, or drawn from `seed`.
    pub fn arm_means(&self) -> Vec<f64> {
        if let Some(m) = &self.means {
            return m.clone();
        }
        let mut rng = RunRng::seed_from_u64(self.seed);
        (0..self.arms)
            .map(|_| match self.rewards {
                BanditRewards::Normal => self.mean_of_means + self.sd_of_means * rng.normal(),
                BanditRewards::Bernoulli => rng.uniform(),
            })
            .collect()
    }
}

/// The built bandit.
#[derive(Clone, Debug)]
pub struct Bandit {
    tables: Tables,
    means: Vec<f64>,
}

impl Bandit {
    /// Build from parameters free of problems.
    pub fn new(p: &BanditParams) -> Self {
        let means = p.arm_means();
        let k = means.len().max(1);
        let mut t = Tables::new(vec![k, 1], vec![false, true]);
        for &m in &means {
            let r = match p.rewards {
                BanditRewards::Normal => RewardDist::Normal(m, p.reward_sd),
                BanditRewards::Bernoulli => t.discrete([(1.0, m), (0.0, 1.0 - m)]),
            };
            t.push([(1, 1.0, r)]);
        }
        for _ in means.len()..k {
            t.push([]);
        }
        for _ in 0..k {
            t.push([]); // the terminal state's row
        }
        t.set_start(vec![(0, 1.0)]);
        Bandit { tables: t, means }
    }

    /// The arms' means.
    pub fn means(&self) -> &[f64] {
        &self.means
    }
}

impl TableEnv for Bandit {
    const ACTIONS: Option<usize> = None;
    #[inline(always)]
    fn tables(&self) -> &Tables {
        &self.tables
    }
    fn declared_names(&self) -> Names {
        Names {
            states: vec!["bandit".into(), "end".into()],
            actions: vec![
                (0..self.means.len()).map(|a| format!("arm{a}")).collect(),
                Vec::new(),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::Environment;

    #[test]
    fn drawn_means_follow_the_seed_and_bernoulli_arms_are_probabilities() {
        let p = BanditParams::default();
        let a = p.arm_means();
        assert_eq!(a.len(), 10);
        assert_eq!(a, BanditParams::default().arm_means());
        let q = BanditParams {
            seed: 1,
            ..BanditParams::default()
        };
        assert_ne!(a, q.arm_means());
        let b = BanditParams {
            rewards: BanditRewards::Bernoulli,
            ..BanditParams::default()
        };
        assert!(b.arm_means().iter().all(|m| (0.0..1.0).contains(m)));
        let env = Bandit::new(&b);
        let m = env.model();
        assert_eq!(m.outcomes(0, 3).len(), 2);
        assert_eq!(env.actions(1), 1);
        let bad = BanditParams {
            means: Some(vec![0.5, 1.5]),
            rewards: BanditRewards::Bernoulli,
            ..BanditParams::default()
        };
        assert_eq!(bad.problems()[0].0, "means[1]");
    }
}
